//! `ridelab.design.lqr(scenario, ...)`: the LQR gain of `ridelab design lqr` for a
//! scenario's model, u = −K x, with its verification (P, the Riccati residual, the
//! closed-loop eigenvalues), as python-control's `lqr` returns K, S and E.

use crate::errors::to_py;
use crate::linear::array;
use crate::scenario::Scenario;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ridelab::scenario::schema::LqrSpec;
use std::collections::BTreeMap;

/// An LQR design for J = ∫ (Σ w_o y_o² + Σ w_s x_s² + ρ Σ u²) dt on the model
/// linearised about static equilibrium: `K` (u = −K x, N per state unit), `P` (the
/// stabilising solution of the Riccati equation), the weights `Q`, `R`, `N` they came
/// from, the design model `A`, `B`, the `states` and `inputs` (actuator commands, N)
/// names, `closed_loop_eigenvalues` (of A − B K, 1/s), `riccati_residual` (relative)
/// and `newton_kleinman_steps`.
#[pyclass(module = "ridelab", frozen)]
pub struct LqrDesign {
    inner: ridelab::design::LqrDesign,
}

#[pymethods]
impl LqrDesign {
    #[getter]
    fn states(&self) -> Vec<String> {
        self.inner.states.clone()
    }
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.inner.inputs.clone()
    }
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array(py, &self.inner.solution.k)
    }
    #[getter(P)]
    fn p<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array(py, &self.inner.solution.p)
    }
    #[getter(Q)]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array(py, &self.inner.q)
    }
    #[getter(R)]
    fn r<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array(py, &self.inner.r)
    }
    #[getter(N)]
    fn n<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array(py, &self.inner.n)
    }
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array(py, &self.inner.a)
    }
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array(py, &self.inner.b)
    }
    /// Eigenvalues of A − B K (1/s), as Python complex numbers.
    #[getter]
    fn closed_loop_eigenvalues(&self) -> Vec<num_complex::Complex64> {
        self.inner.solution.closed_loop_eigenvalues.clone()
    }
    /// ‖residual‖_F / max(1, ‖Q‖_F, ‖Aᵀ P‖_F) of the Riccati equation at P.
    #[getter]
    fn riccati_residual(&self) -> f64 {
        self.inner.solution.residual
    }
    #[getter]
    fn newton_kleinman_steps(&self) -> usize {
        self.inner.solution.refinements
    }
    fn __repr__(&self) -> String {
        format!(
            "LqrDesign({} states, {} inputs, residual {:.1e})",
            self.inner.states.len(),
            self.inner.inputs.len(),
            self.inner.solution.residual
        )
    }
}

fn weights(d: Option<&Bound<'_, PyDict>>, at: &str) -> PyResult<Option<BTreeMap<String, f64>>> {
    let Some(d) = d else { return Ok(None) };
    let mut m = BTreeMap::new();
    for (k, v) in d.iter() {
        let name: String = k.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!("{at}: keys must be names (str)"))
        })?;
        let w: f64 = v.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!("{at}.{name}: must be a number"))
        })?;
        m.insert(name, w);
    }
    Ok(Some(m))
}

/// The LQR design of `scenario`'s model (it needs actuators). The weights default to the
/// scenario's `[design.lqr]` table; `outputs` ({channel: weight in 1/unit²}), `states`
/// ({state: weight}) and `input_weight` (ρ, N⁻²) replace its parts. Bad weights raise
/// ScenarioError naming `design.lqr.<key>`.
#[pyfunction]
#[pyo3(signature = (scenario, outputs=None, states=None, input_weight=None))]
pub fn design_lqr(
    py: Python<'_>,
    scenario: &Scenario,
    outputs: Option<&Bound<'_, PyDict>>,
    states: Option<&Bound<'_, PyDict>>,
    input_weight: Option<f64>,
) -> PyResult<LqrDesign> {
    let s = &scenario.inner;
    let mut w: LqrSpec = s
        .spec
        .design
        .as_ref()
        .and_then(|d| d.lqr.clone())
        .unwrap_or_default();
    if let Some(o) = weights(outputs, "outputs")? {
        w.outputs = o;
    }
    if let Some(st) = weights(states, "states")? {
        w.states = st;
    }
    if let Some(r) = input_weight {
        w.input_weight = r;
    }
    let inner = py
        .detach(|| ridelab::scenario::lqr_design(&s.model, &w))
        .map_err(to_py)?;
    Ok(LqrDesign { inner })
}
