//! `ridelab.LinearModel`: ẋ = A x + B u, y = C x + D u about static equilibrium, from the
//! library's linearisation of the same model the simulator integrates.

use crate::errors::to_py;
use nalgebra::DMatrix;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The model linearised about static equilibrium (`ridelab linear`): `A`, `B`, `C`, `D`
/// as 2-D NumPy arrays; `states`, `inputs` (`<c>.road`, `<c>.road_rate` where the tyre
/// has damping, then commands) and `outputs` (the recorded channels) name their rows and
/// columns; `modes` lists one dict per mode (`frequency_hz`, `damping_ratio`,
/// `eigenvalue` as a complex), sorted by frequency.
#[pyclass(module = "ridelab", frozen)]
pub struct LinearModel {
    #[pyo3(get)]
    states: Vec<String>,
    #[pyo3(get)]
    inputs: Vec<String>,
    #[pyo3(get)]
    pub(crate) outputs: Vec<String>,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    modes: Vec<ridelab::analysis::linear::Mode>,
    lin: ridelab::analysis::linear::LinearModel,
}

/// A matrix as a C-ordered NumPy array.
pub fn array<'py>(py: Python<'py>, m: &DMatrix<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<Vec<f64>> = (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect();
    if m.nrows() == 0 || m.ncols() == 0 {
        return Ok(numpy::PyArray2::zeros(py, [m.nrows(), m.ncols()], false));
    }
    PyArray2::from_vec2(py, &rows)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
}

impl LinearModel {
    pub fn new(s: &ridelab::scenario::Scenario) -> PyResult<Self> {
        use ridelab::analysis::linear::{linearize, modes};
        let lin = linearize(&s.model).map_err(to_py)?;
        let ms = modes(&lin.a).map_err(to_py)?;
        Ok(Self {
            states: lin.states.clone(),
            inputs: lin.inputs.clone(),
            outputs: lin.outputs.clone(),
            a: lin.a.clone(),
            b: lin.b.clone(),
            c: lin.c.clone(),
            d: lin.d.clone(),
            modes: ms,
            lin,
        })
    }
}

#[pymethods]
impl LinearModel {
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array(py, &self.a)
    }
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array(py, &self.b)
    }
    #[getter(C)]
    fn c<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array(py, &self.c)
    }
    #[getter(D)]
    fn d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array(py, &self.d)
    }

    /// One dict per mode: `frequency_hz` (|λ|/2π), `damping_ratio` (−Re λ/|λ|) and
    /// `eigenvalue` (complex, Im ≥ 0).
    #[getter]
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.modes
            .iter()
            .map(|m| {
                let d = PyDict::new(py);
                d.set_item("frequency_hz", m.frequency_hz)?;
                d.set_item("damping_ratio", m.damping_ratio)?;
                d.set_item(
                    "eigenvalue",
                    pyo3::types::PyComplex::from_doubles(py, m.eigenvalue.re, m.eigenvalue.im),
                )?;
                Ok(d)
            })
            .collect()
    }

    /// A python-control `StateSpace(A, B, C, D)` with the state, input and output names
    /// (needs the `control` package). python-control refuses `.` in signal names, so
    /// `fl.road` is named `fl_road` there; the order is that of `states`, `inputs` and
    /// `outputs`.
    fn to_control<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let ct = py.import("control")?;
        let kw = PyDict::new(py);
        let names = |v: &[String]| v.iter().map(|n| n.replace('.', "_")).collect::<Vec<_>>();
        kw.set_item("states", names(&self.states))?;
        kw.set_item("inputs", names(&self.inputs))?;
        kw.set_item("outputs", names(&self.outputs))?;
        ct.call_method(
            "ss",
            (self.a(py)?, self.b(py)?, self.c(py)?, self.d(py)?),
            Some(&kw),
        )
    }

    /// Frequency response to the road height under one wheel: an array H of shape
    /// (len(f_hz), len(outputs)), complex, H[i, o] = output o per metre of road at
    /// f_hz[i] Hz, the road's rate taken as jω times it (C (jωI − A)⁻¹ (B_z + jω B_ż)
    /// + D_z + jω D_ż; `ridelab freq` writes its magnitude and phase). `corner` is a
    /// corner id (`wheel`, `fl`, `front`, …).
    pub(crate) fn road_response<'py>(
        &self,
        py: Python<'py>,
        f_hz: Vec<f64>,
        corner: &str,
    ) -> PyResult<Bound<'py, PyArray2<numpy::Complex64>>> {
        let ids: Vec<&str> = self
            .lin
            .road_columns
            .iter()
            .map(|(id, _, _)| id.as_str())
            .collect();
        let k = ids.iter().position(|c| *c == corner).ok_or_else(|| {
            pyo3::exceptions::PyKeyError::new_err(format!(
                "no corner `{corner}`; this model has: {}",
                ids.join(", ")
            ))
        })?;
        if let Some(f) = f_hz
            .iter()
            .find(|f| !(f.is_finite() && **f > 0.0 && **f <= 1e9))
        {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "f_hz: {f} Hz; allowed: finite frequencies in (0, 1e9] Hz"
            )));
        }
        let lin = &self.lin;
        let rows = py
            .detach(|| {
                f_hz.iter()
                    .map(|f| lin.road_response(k, *f))
                    .collect::<ridelab::error::Result<Vec<_>>>()
            })
            .map_err(to_py)?;
        if rows.is_empty() {
            return Ok(PyArray2::zeros(py, [0, self.outputs.len()], false));
        }
        PyArray2::from_vec2(py, &rows)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
    }

    /// The corner ids whose road inputs the model has, in input order.
    #[getter]
    pub(crate) fn corners(&self) -> Vec<String> {
        self.lin
            .road_columns
            .iter()
            .map(|(id, _, _)| id.clone())
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "LinearModel({} states, {} inputs, {} outputs)",
            self.states.len(),
            self.inputs.len(),
            self.outputs.len()
        )
    }
}
