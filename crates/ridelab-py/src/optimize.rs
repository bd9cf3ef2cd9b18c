//! `ridelab.optimize(path)`: the optimiser of `ridelab optimize` (CMA-ES, Nelder–Mead,
//! NSGA-II), each generation evaluated on the library's thread pool or, with
//! `evaluate`, by a Python callable (the Ray backend's population evaluations).

use crate::batch::BatchResult;
use crate::errors::to_py;
use crate::scenario::Scenario;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use ridelab::study::batch::{chunk, BatchPlan, RunOutcome};
use ridelab::study::optimize::{
    optimize as run_optimize, OptimizeOptions, OptimizePlan, OptimizeResult as Inner, OptimizeSpec,
};
use std::path::PathBuf;
use std::sync::OnceLock;
use std::time::Duration;

/// A finished optimisation: `best` (the best evaluation, a dict of its evaluation
/// index, parameters, objectives, violation, feasibility and metrics), `baseline` (the
/// base scenario's own design, same form), `front` (the non-dominated feasible
/// evaluations, by the first objective), `evaluations` (a BatchResult, one row per
/// evaluation), `objectives` (array, one row per evaluation) and `violation`,
/// `termination`, `generations`; `best_scenario()` the best design as a Scenario.
#[pyclass(module = "ridelab", frozen)]
pub struct OptimizeResult {
    plan: OptimizePlan,
    inner: Inner,
}

impl OptimizeResult {
    fn evaluation<'py>(&self, py: Python<'py>, row: usize) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.inner;
        let rec = &r.evaluations.rows[row];
        let f = &r.fitness[row];
        let d = PyDict::new(py);
        d.set_item("evaluation", rec.run)?;
        let p = PyDict::new(py);
        for (spec, v) in self.plan.spec.parameter.iter().zip(&rec.params) {
            p.set_item(&spec.path, v)?;
        }
        d.set_item("parameters", p)?;
        d.set_item("objectives", f.objectives.clone())?;
        d.set_item("violation", f.violation)?;
        d.set_item("feasible", f.feasible())?;
        d.set_item("error", rec.error.clone())?;
        d.set_item("metrics", r.metrics_of(row))?;
        Ok(d)
    }
}

#[pymethods]
impl OptimizeResult {
    #[getter]
    fn best<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.inner.best.map(|b| self.evaluation(py, b)).transpose()
    }
    #[getter]
    fn baseline<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.inner
            .baseline
            .map(|b| self.evaluation(py, b))
            .transpose()
    }
    #[getter]
    fn front<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items = self
            .inner
            .front
            .iter()
            .map(|&k| self.evaluation(py, k))
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, items)
    }
    /// The objective expressions, in order.
    #[getter]
    fn objective_names(&self) -> Vec<String> {
        self.plan
            .objectives
            .iter()
            .map(|(t, _)| t.clone())
            .collect()
    }
    /// Every evaluation as a batch row (run = evaluation index; the baseline last).
    #[getter]
    fn evaluations(&self) -> BatchResult {
        BatchResult::new(self.inner.evaluations.clone(), &self.plan.batch)
    }
    /// Objective values, one row per evaluation (inf for a failed run).
    #[getter]
    fn objectives<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self
            .inner
            .fitness
            .iter()
            .map(|f| f.objectives.clone())
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
    /// Total relative constraint violation per evaluation (0 = feasible).
    #[getter]
    fn violation<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        self.inner
            .fitness
            .iter()
            .map(|f| f.violation)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }
    #[getter]
    fn termination(&self) -> String {
        self.inner.termination.clone()
    }
    #[getter]
    fn generations(&self) -> u64 {
        self.inner.generations
    }
    /// The best design as a Scenario (the base scenario with the best parameters), ready
    /// to `run()`; None when every evaluation failed.
    fn best_scenario(&self) -> PyResult<Option<Scenario>> {
        let Some(b) = self.inner.best else {
            return Ok(None);
        };
        let values = &self.inner.evaluations.rows[b].params;
        let tree = self.plan.batch.tree_with(values).map_err(to_py)?;
        let file = &self.plan.batch.scenario_file;
        let base = file.parent().map(PathBuf::from).unwrap_or_default();
        let stem = file
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        ridelab::scenario::Scenario::from_tree(tree, &base, &stem, &[], 0)
            .map(|inner| Some(Scenario { inner }))
            .map_err(to_py)
    }
    fn __repr__(&self) -> String {
        format!(
            "OptimizeResult({} evaluations, {} on the front, {})",
            self.inner.evaluations.rows.len(),
            self.inner.front.len(),
            self.inner.termination
        )
    }
}

/// Runs the optimisation file at `path` (docs/scenarios.md, "Optimisation"). With
/// `journal`, evaluations are recorded and a later call continues by replay. `threads`
/// sets the local worker count; `evaluate(payload, asks) -> [bytes]`, when given,
/// evaluates each generation instead (asks are (evaluation, [values]) pairs; the bytes
/// are `run_chunk_at` tables). The GIL is released while evaluations run here; Ctrl-C
/// stops after the generation under way and raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (path, journal=None, threads=None, evaluate=None))]
pub fn optimize(
    py: Python<'_>,
    path: PathBuf,
    journal: Option<PathBuf>,
    threads: Option<usize>,
    evaluate: Option<Py<PyAny>>,
) -> PyResult<OptimizeResult> {
    let spec: OptimizeSpec = ridelab::study::load(&path).map_err(to_py)?;
    let plan = OptimizePlan::new(spec, &path).map_err(to_py)?;
    let pool = crate::interrupt::pool(threads)?;
    let payload: OnceLock<Result<String, String>> = OnceLock::new();
    let remote =
        |batch: &BatchPlan, asks: &[(u64, Vec<f64>)]| -> ridelab::error::Result<Vec<RunOutcome>> {
            let fail = |m: String| ridelab::Error::invalid("evaluate", m);
            let text = payload
                .get_or_init(|| batch.to_payload().map_err(|e| e.to_string()))
                .clone()
                .map_err(fail)?;
            let tables: Vec<Vec<u8>> = Python::attach(|py| -> PyResult<Vec<Vec<u8>>> {
                let f = evaluate
                    .as_ref()
                    .ok_or_else(|| PyRuntimeError::new_err("no evaluator"))?;
                let out = f.call1(py, (text, asks.to_vec()))?;
                out.bind(py)
                    .try_iter()?
                    .map(|b| Ok(b?.cast::<PyBytes>()?.as_bytes().to_vec()))
                    .collect()
            })
            .map_err(|e| fail(format!("the evaluator raised {e}")))?;
            let mut outcomes = Vec::new();
            for t in tables {
                outcomes.extend(chunk::decode(batch, &t)?);
            }
            Ok(outcomes)
        };
    let inner = crate::interrupt::run_interruptibly(
        py,
        &pool,
        Duration::from_millis(20),
        "optimisation",
        |stop| {
            run_optimize(
                &plan,
                &OptimizeOptions {
                    journal: journal.as_deref(),
                    stop,
                    on_progress: &|_, _, _, _| {},
                    evaluate: if evaluate.is_some() {
                        Some(&remote)
                    } else {
                        None
                    },
                },
            )
        },
    )?;
    Ok(OptimizeResult { plan, inner })
}
