//! `ridelab.ts.build(path)` and `ridelab.ts.validate(path)`: the Takagi–Sugeno model of a
//! study file (a scenario's vehicle, or a model written in TOML) and its validation
//! against the nonlinear model, as `ridelab ts build | validate` compute them
//! (docs/takagi-sugeno.md). `ridelab.ts.synthesize` needs the `lmi` feature (an SDP
//! solver on OpenBLAS), which this wheel is built without unless stated.

use crate::errors::to_py;
use crate::linear::array;
use crate::scenario::to_toml;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use ridelab::fuzzy::takagi_sugeno::TsSystem;
use ridelab::study::ts::{ChannelError, TsStudy};
use std::path::PathBuf;

fn overrides(d: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, toml::Value)>> {
    let mut v = Vec::new();
    if let Some(d) = d {
        for (k, val) in d.iter() {
            let key: String = k.extract()?;
            v.push((key.clone(), to_toml(&val, &key)?));
        }
    }
    Ok(v)
}

/// A T-S model: `states`, `inputs`, `disturbances`, `premises` ([{"name", "min",
/// "max"}]), and `rules`, each {"vertex": [0/1 per premise], "A", "B", "E"} with NumPy
/// matrices (ẋ = Σ h_i(θ) (A_i x + B_i u + E_i w)); `to_json()` is ts_model.json.
#[pyclass(module = "ridelab", frozen)]
pub struct TsModel {
    system: TsSystem,
}

#[pymethods]
impl TsModel {
    #[getter]
    fn states(&self) -> Vec<String> {
        self.system.states.clone()
    }
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.system.inputs.clone()
    }
    #[getter]
    fn disturbances(&self) -> Vec<String> {
        self.system.disturbances.clone()
    }
    #[getter]
    fn premises<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items = self
            .system
            .premises
            .iter()
            .map(|p| {
                let d = PyDict::new(py);
                d.set_item("name", &p.name)?;
                d.set_item("min", p.min)?;
                d.set_item("max", p.max)?;
                Ok(d)
            })
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, items)
    }
    #[getter]
    fn rules<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items = self
            .system
            .rules
            .iter()
            .map(|r| {
                let d = PyDict::new(py);
                d.set_item("vertex", r.vertex.clone())?;
                d.set_item("A", array(py, &r.a)?)?;
                d.set_item("B", array(py, &r.b)?)?;
                d.set_item("E", array(py, &r.e)?)?;
                Ok(d)
            })
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, items)
    }
    /// The ts_model.json document of `ridelab ts build`, as Python objects.
    fn to_json<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.system.to_json())
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (text,))
    }
    fn __repr__(&self) -> String {
        format!(
            "TsModel({} states, {} premises, {} rules)",
            self.system.states.len(),
            self.system.premises.len(),
            self.system.rules.len()
        )
    }
}

/// Builds the T-S model of the study file at `path` (`overrides`: parameter paths of the
/// file, as `--set`).
#[pyfunction]
#[pyo3(signature = (path, overrides=None))]
pub fn ts_build(
    py: Python<'_>,
    path: PathBuf,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<TsModel> {
    let o = self::overrides(overrides)?;
    let study = py.detach(|| TsStudy::load(&path, &o)).map_err(to_py)?;
    Ok(TsModel {
        system: study.system().clone(),
    })
}

/// Validates the study file's T-S model against its nonlinear model on every test (the
/// runs of `ridelab ts validate`). Returns {case: {"t": array, "names": [...],
/// "nonlinear": 2-D array (channel × sample), "ts": 2-D array, "errors": {name: {"peak",
/// "max_abs_error", "rms_abs_error", "max_rel_error", "rms_rel_error"}} (validation.json),
/// "premises": {name: array}, "sector_exits": [{"premise", "first_exit_t",
/// "largest_value", "largest_distance"}]}}.
#[pyfunction]
#[pyo3(signature = (path, overrides=None))]
pub fn ts_validate<'py>(
    py: Python<'py>,
    path: PathBuf,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let o = self::overrides(overrides)?;
    let runs = py
        .detach(|| TsStudy::load(&path, &o).and_then(|s| s.validate()))
        .map_err(to_py)?;
    let out = PyDict::new(py);
    for (case, run) in runs {
        let d = PyDict::new(py);
        let errors = PyDict::new(py);
        for (k, n) in run.names.iter().enumerate() {
            let e = ChannelError::of(&run.nonlinear[k], &run.ts[k]);
            let m = PyDict::new(py);
            m.set_item("peak", e.peak)?;
            m.set_item("max_abs_error", e.max_abs_error)?;
            m.set_item("rms_abs_error", e.rms_abs_error)?;
            m.set_item("max_rel_error", e.max_rel_error)?;
            m.set_item("rms_rel_error", e.rms_rel_error)?;
            errors.set_item(n, m)?;
        }
        let premises = PyDict::new(py);
        for (n, v) in run.premise_names.iter().zip(&run.premises) {
            premises.set_item(n, v.clone().into_pyarray(py))?;
        }
        let exits = PyList::empty(py);
        for (t, e) in &run.exits {
            let x = PyDict::new(py);
            x.set_item("premise", &e.premise)?;
            x.set_item("first_exit_t", t)?;
            x.set_item("largest_value", e.value)?;
            x.set_item("largest_distance", e.by)?;
            exits.append(x)?;
        }
        d.set_item("names", run.names.clone())?;
        d.set_item("errors", errors)?;
        d.set_item("premises", premises)?;
        d.set_item("sector_exits", exits)?;
        d.set_item(
            "nonlinear",
            PyArray2::from_vec2(py, &run.nonlinear)
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?,
        )?;
        d.set_item(
            "ts",
            PyArray2::from_vec2(py, &run.ts)
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?,
        )?;
        d.set_item("t", run.t.into_pyarray(py))?;
        out.set_item(case, d)?;
    }
    Ok(out)
}

/// Synthesises the PDC controller of a vehicle study's `[synthesis]` table by LMIs (as
/// `ridelab ts synthesize`): {"status", "gamma", "gamma_lower", "gains": [K_j arrays in
/// rule order], "P", "X", "state_scale", "sample_time", "iterations", "solve_time_s"}.
/// Needs the wheel built with the `lmi` feature (docs/python.md).
#[pyfunction]
#[pyo3(signature = (path, overrides=None))]
pub fn ts_synthesize<'py>(
    py: Python<'py>,
    path: PathBuf,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let o = self::overrides(overrides)?;
    synthesize_impl(py, path, o)
}

#[cfg(feature = "lmi")]
fn synthesize_impl<'py>(
    py: Python<'py>,
    path: PathBuf,
    o: Vec<(String, toml::Value)>,
) -> PyResult<Bound<'py, PyDict>> {
    let f = path.display().to_string();
    let s = py
        .detach(|| {
            let study = TsStudy::load(&path, &o)?;
            match study {
                TsStudy::Vehicle(v) => ridelab::study::ts_synthesize::synthesize(&v),
                TsStudy::Affine { .. } => Err(ridelab::Error::Unsupported(
                    "ridelab.ts.synthesize takes a study on a scenario's vehicle ([model] type = \"vehicle\"); for a model written in TOML use `ridelab ts synthesize`".into(),
                )),
            }
        })
        .map_err(|e| to_py(e.in_file(&f)))?;
    let d = PyDict::new(py);
    let des = &s.design;
    d.set_item("status", format!("{:?}", des.status))?;
    d.set_item("gamma", des.gamma)?;
    d.set_item("gamma_lower", des.gamma_lower)?;
    d.set_item(
        "gains",
        des.gains
            .iter()
            .map(|k| array(py, k))
            .collect::<PyResult<Vec<_>>>()?,
    )?;
    d.set_item("P", des.p.as_ref().map(|m| array(py, m)).transpose()?)?;
    d.set_item("X", des.x.as_ref().map(|m| array(py, m)).transpose()?)?;
    d.set_item("state_scale", s.state_scale.clone())?;
    d.set_item("sample_time", s.sample_time)?;
    d.set_item("iterations", des.iterations)?;
    d.set_item("solve_time_s", des.solve_time)?;
    Ok(d)
}

#[cfg(not(feature = "lmi"))]
fn synthesize_impl<'py>(
    _py: Python<'py>,
    _path: PathBuf,
    _o: Vec<(String, toml::Value)>,
) -> PyResult<Bound<'py, PyDict>> {
    Err(crate::errors::unsupported(
        "ridelab.ts.synthesize needs the LMI solver: build the wheel with the `lmi` feature (Debian libopenblas-dev and libgfortran-12-dev installed): cd crates/ridelab-py && maturin build --release --features lmi && pip install target/wheels/ridelab-*.whl",
    ))
}
