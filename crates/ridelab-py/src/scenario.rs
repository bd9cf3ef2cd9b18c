//! `ridelab.Scenario`: a validated scenario, built by the library's own reader so that the
//! schema, the presets, the parameter paths and the located errors are the CLI's.

use crate::errors::to_py;
use crate::linear::LinearModel;
use crate::result::RunResult;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;

/// A Python value as a TOML value; `at` names it in a TypeError.
pub fn to_toml(v: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("{at}: keys must be strings")))?;
            let inner = if at.is_empty() {
                k.clone()
            } else {
                format!("{at}.{k}")
            };
            t.insert(k, to_toml(&x, &inner)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .enumerate()
            .map(|(i, x)| to_toml(x, &format!("{at}[{i}]")))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    // NumPy scalars and other numbers: anything float() accepts.
    if let Ok(f) = v.call_method0("__float__").and_then(|f| f.extract::<f64>()) {
        return Ok(toml::Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "{at}: cannot be written in a scenario (a {}); allowed: bool, int, float, str, list, dict",
        v.get_type().name()?
    )))
}

/// `{path: value}` overrides, in the order given.
fn overrides(d: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, toml::Value)>> {
    let Some(d) = d else { return Ok(Vec::new()) };
    d.iter()
        .map(|(k, v)| {
            let k: String = k.extract()?;
            let value = to_toml(&v, &k)?;
            Ok((k, value))
        })
        .collect()
}

/// A scenario: vehicle, road, controller and run settings, validated.
///
/// Build one with `Scenario.from_file(path, overrides={"vehicle.body.mass": 350.0})` or
/// `Scenario.from_dict({...})` (the schema of docs/scenarios.md); bad input raises
/// `ridelab.ScenarioError` naming the file, the key path and what is allowed.
#[pyclass(module = "ridelab", frozen)]
pub struct Scenario {
    pub inner: ridelab::scenario::Scenario,
}

#[pymethods]
impl Scenario {
    /// Reads a scenario file; `overrides` maps parameter paths to values, applied after
    /// the preset as `ridelab run --set` does.
    #[staticmethod]
    #[pyo3(signature = (path, overrides=None))]
    fn from_file(path: PathBuf, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let o = self::overrides(overrides)?;
        let f = path.display().to_string();
        ridelab::scenario::Scenario::from_file(&path, &o)
            .map(|inner| Self { inner })
            .map_err(|e| to_py(e.in_file(&f)))
    }

    /// Builds a scenario from a dict of the scenario schema; relative file names (CSV
    /// roads) resolve against `base_dir` (default: the working directory).
    #[staticmethod]
    #[pyo3(signature = (d, base_dir=None, name="scenario", overrides=None))]
    fn from_dict(
        d: &Bound<'_, PyDict>,
        base_dir: Option<PathBuf>,
        name: &str,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let tree = to_toml(d.as_any(), "")?;
        let o = self::overrides(overrides)?;
        ridelab::scenario::Scenario::from_tree(tree, &base_dir.unwrap_or_default(), name, &o, 0)
            .map(|inner| Self { inner })
            .map_err(|e| to_py(e.in_file("<dict>")))
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The seed of its random road (the file's, or 0).
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    /// The scenario as run (presets expanded, overrides applied), as TOML text.
    fn to_toml(&self) -> String {
        toml::to_string(&self.inner.tree).unwrap_or_default()
    }

    /// Runs the scenario (the GIL is released meanwhile) and returns its `RunResult`:
    /// every channel as a NumPy array, the metrics of docs/outputs.md, the solver
    /// statistics and the real-time factor.
    fn run(&self, py: Python<'_>) -> PyResult<RunResult> {
        let s = &self.inner;
        let r = py.detach(|| ridelab::study::execute(s)).map_err(to_py)?;
        RunResult::new(py, r, s.seed)
    }

    /// The model linearised about static equilibrium: A, B, C, D with the names of the
    /// states, inputs and outputs, and the modes (`ridelab linear`).
    fn linear(&self) -> PyResult<LinearModel> {
        LinearModel::new(&self.inner)
    }

    /// The frequency response of `ridelab freq` on its grid: `points` log-spaced
    /// frequencies from `from_hz` to `to_hz` (the CLI's defaults), and for every corner
    /// with a road input the complex response H (frequency × output) per metre of road
    /// height under that wheel (`LinearModel.road_response`). Returns {"f_hz": array,
    /// "outputs": [names], "<corner>": H, ...}.
    #[pyo3(signature = (from_hz=0.1, to_hz=50.0, points=200))]
    fn freq<'py>(
        &self,
        py: Python<'py>,
        from_hz: f64,
        to_hz: f64,
        points: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        use pyo3::exceptions::PyValueError;
        if !(from_hz.is_finite()
            && from_hz > 0.0
            && to_hz.is_finite()
            && to_hz > from_hz
            && to_hz <= 1e9)
        {
            return Err(PyValueError::new_err(format!(
                "from_hz, to_hz: need 0 < from_hz < to_hz <= 1e9 Hz, got {from_hz} and {to_hz}"
            )));
        }
        if points < 2 {
            return Err(PyValueError::new_err(format!(
                "points: need at least 2, got {points}"
            )));
        }
        // The grid of `ridelab freq`, to the bit.
        let f: Vec<f64> = (0..points)
            .map(|k| from_hz * (to_hz / from_hz).powf(k as f64 / (points - 1) as f64))
            .collect();
        let lin = LinearModel::new(&self.inner)?;
        let d = PyDict::new(py);
        for c in lin.corners() {
            d.set_item(&c, lin.road_response(py, f.clone(), &c)?)?;
        }
        d.set_item("outputs", lin.outputs.clone())?;
        d.set_item("f_hz", numpy::IntoPyArray::into_pyarray(f, py))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, seed={})",
            self.inner.name, self.inner.seed
        )
    }
}
