//! `ridelab.compare(path)`: configurations of one scenario side by side against a
//! baseline, as `ridelab compare` (comparison.csv) computes them.

use crate::errors::to_py;
use crate::result::RunResult;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ridelab::study::{ComparePlan, CompareSpec};
use std::path::PathBuf;

/// A finished comparison: `configs` in the study's order, the `baseline` name,
/// `columns()` = comparison.csv as arrays (`config` names, each metric, each
/// `<metric>.change_pct` = 100·(x − baseline)/baseline; NaN where undefined) and `runs`
/// (every configuration's `RunResult`).
#[pyclass(module = "ridelab", frozen)]
pub struct CompareResult {
    #[pyo3(get)]
    configs: Vec<String>,
    #[pyo3(get)]
    baseline: String,
    #[pyo3(get)]
    metrics: Vec<String>,
    values: Vec<Vec<f64>>,
    changes: Vec<Vec<f64>>,
    #[pyo3(get)]
    runs: Vec<Py<RunResult>>,
}

#[pymethods]
impl CompareResult {
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("config", self.configs.clone())?;
        for (m, v) in self.metrics.iter().zip(&self.values) {
            d.set_item(m, v.clone().into_pyarray(py))?;
        }
        for (m, v) in self.metrics.iter().zip(&self.changes) {
            d.set_item(format!("{m}.change_pct"), v.clone().into_pyarray(py))?;
        }
        Ok(d)
    }

    /// The table as a pandas DataFrame indexed by configuration.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("pandas")?
            .call_method1("DataFrame", (self.columns(py)?,))?
            .call_method1("set_index", ("config",))
    }

    fn __len__(&self) -> usize {
        self.configs.len()
    }
}

/// Runs the comparison study at `path` (docs/scenarios.md, "Comparison studies") in
/// parallel with the GIL released.
#[pyfunction]
pub fn compare(py: Python<'_>, path: PathBuf) -> PyResult<CompareResult> {
    let spec: CompareSpec = ridelab::study::load(&path).map_err(to_py)?;
    let plan = ComparePlan::new(spec, &path).map_err(to_py)?;
    let done = py.detach(|| plan.run(&|| {})).map_err(to_py)?;
    let configs: Vec<String> = done.plan.plans.iter().map(|p| p.label.clone()).collect();
    let n = configs.len();
    let per = |f: &dyn Fn(usize, &str) -> Option<f64>| -> Vec<Vec<f64>> {
        done.metrics
            .iter()
            .map(|m| (0..n).map(|k| f(k, m).unwrap_or(f64::NAN)).collect())
            .collect()
    };
    let values = per(&|k, m| done.value(k, m));
    let changes = per(&|k, m| done.change_pct(k, m));
    let baseline = configs[done.plan.baseline].clone();
    let metrics = done.metrics.clone();
    let runs = done
        .runs
        .into_iter()
        .map(|(s, r)| Py::new(py, RunResult::new(py, r, s.seed)?))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(CompareResult {
        configs,
        baseline,
        metrics,
        values,
        changes,
        runs,
    })
}
