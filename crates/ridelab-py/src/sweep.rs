//! `ridelab.sweep(path)`: a sweep file (grid or one-at-a-time) run by the library, the
//! table of results.csv plus every run's recording.

use crate::errors::to_py;
use crate::result::RunResult;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ridelab::study::{SweepPlan, SweepSpec};
use std::path::PathBuf;

/// A finished sweep: `columns()` is results.csv as arrays (`run`, each parameter path with
/// its value in that run, each metric with NaN where a run lacks it), `runs` the
/// `RunResult` of every run in row order.
#[pyclass(module = "ridelab", frozen)]
pub struct SweepResult {
    #[pyo3(get)]
    parameters: Vec<String>,
    #[pyo3(get)]
    metrics: Vec<String>,
    values: Vec<Vec<f64>>,
    table: Vec<Vec<f64>>,
    #[pyo3(get)]
    runs: Vec<Py<RunResult>>,
}

#[pymethods]
impl SweepResult {
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item(
            "run",
            (0..self.runs.len() as u64)
                .collect::<Vec<u64>>()
                .into_pyarray(py),
        )?;
        for (p, v) in self.parameters.iter().zip(&self.values) {
            d.set_item(p, v.clone().into_pyarray(py))?;
        }
        for (m, v) in self.metrics.iter().zip(&self.table) {
            d.set_item(m, v.clone().into_pyarray(py))?;
        }
        Ok(d)
    }

    /// The table as a pandas DataFrame.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("pandas")?
            .call_method1("DataFrame", (self.columns(py)?,))
    }

    fn __len__(&self) -> usize {
        self.runs.len()
    }
}

/// Runs the sweep file at `path` (docs/scenarios.md, "Sweeps") in parallel with the GIL
/// released; every run on random stream 0 (common random numbers), as `ridelab sweep`.
#[pyfunction]
pub fn sweep(py: Python<'_>, path: PathBuf) -> PyResult<SweepResult> {
    let spec: SweepSpec = ridelab::study::load(&path).map_err(to_py)?;
    let plan = SweepPlan::new(spec, &path).map_err(to_py)?;
    let done = py.detach(|| plan.run(&|| {})).map_err(to_py)?;
    let n = done.runs.len();
    let parameters: Vec<String> = done.plan.axes.iter().map(|a| a.path.clone()).collect();
    let values = (0..parameters.len())
        .map(|k| {
            (0..n)
                .map(|i| done.plan.value(i, k).unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let table = done
        .metrics
        .iter()
        .map(|m| {
            done.runs
                .iter()
                .map(|(_, r)| r.metrics.get(m).unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let metrics = done.metrics.clone();
    let runs = done
        .runs
        .into_iter()
        .map(|(s, r)| Py::new(py, RunResult::new(py, r, s.seed)?))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(SweepResult {
        parameters,
        metrics,
        values,
        table,
        runs,
    })
}
