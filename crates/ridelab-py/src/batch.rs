//! `ridelab.batch(path)`: a batch file run by the library's batch engine (the one behind
//! `ridelab batch`): run i on streams i of the master seed, failed runs as rows, resumable
//! through a journal, the rows in run order whatever the thread count.

use crate::errors::to_py;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ridelab::study::batch as engine;
use ridelab::study::batch::statistics;
use ridelab::study::batch::{BatchOptions, BatchPlan, BatchSpec};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A finished batch: `columns()` gives the table of batch.csv as NumPy arrays (`run`,
/// each parameter path, each kept metric with NaN where a run failed) plus `status` and
/// `error` as lists; `to_pandas()` the same as a DataFrame.
#[pyclass(module = "ridelab", frozen)]
pub struct BatchResult {
    inner: engine::BatchResult,
    /// batch.parquet's key-value metadata (version, name, seed, fingerprint).
    meta: Vec<(String, String)>,
}

impl BatchResult {
    pub fn new(inner: engine::BatchResult, plan: &BatchPlan) -> Self {
        Self {
            inner,
            meta: engine::table::parquet_metadata(plan),
        }
    }
}

/// Writes `bytes` to `path` completely or not at all: a temporary file beside it, synced,
/// then renamed over it.
fn write_whole(path: &Path, bytes: &[u8]) -> PyResult<()> {
    use std::io::Write as _;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .ok_or_else(|| PyValueError::new_err(format!("{}: not a file path", path.display())))?;
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let io = |e: std::io::Error| PyOSError::new_err(format!("{}: {e}", path.display()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

#[pymethods]
impl BatchResult {
    /// Parameter paths, in file order.
    #[getter]
    fn parameters(&self) -> Vec<String> {
        self.inner.parameters.clone()
    }
    /// Kept metric names (sorted).
    #[getter]
    fn metrics(&self) -> Vec<String> {
        self.inner.metrics.iter().map(|(n, _)| n.clone()).collect()
    }
    /// Metric name → SI unit.
    #[getter]
    fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, u) in &self.inner.metrics {
            d.set_item(n, u)?;
        }
        Ok(d)
    }
    /// Every run of the batch has a row (false after an interruption).
    #[getter]
    fn complete(&self) -> bool {
        self.inner.complete
    }
    /// Number of failed runs.
    #[getter]
    fn failed(&self) -> usize {
        self.inner.failed()
    }
    /// Rows read back from the journal rather than run by this call.
    #[getter]
    fn resumed(&self) -> u64 {
        self.inner.resumed
    }
    /// Simulated time over wall time of the runs done by this call.
    #[getter]
    fn real_time_factor(&self) -> f64 {
        self.inner.real_time_factor()
    }

    /// The table: {"run": int array, <parameter>: float array, "status": [str],
    /// <metric>: float array (NaN where missing), "steps", "rejected_steps" (int arrays,
    /// 0 for a failed run), "error": [str or None]}.
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = &self.inner.rows;
        let d = PyDict::new(py);
        d.set_item(
            "run",
            rows.iter()
                .map(|r| r.run)
                .collect::<Vec<u64>>()
                .into_pyarray(py),
        )?;
        for (k, p) in self.inner.parameters.iter().enumerate() {
            d.set_item(
                p,
                rows.iter()
                    .map(|r| r.params[k])
                    .collect::<Vec<f64>>()
                    .into_pyarray(py),
            )?;
        }
        d.set_item(
            "status",
            rows.iter()
                .map(|r| if r.error.is_some() { "failed" } else { "ok" })
                .collect::<Vec<_>>(),
        )?;
        for (k, (name, _)) in self.inner.metrics.iter().enumerate() {
            let col: Vec<f64> = rows
                .iter()
                .map(|r| r.metrics.as_ref().and_then(|m| m[k]).unwrap_or(f64::NAN))
                .collect();
            d.set_item(name, col.into_pyarray(py))?;
        }
        d.set_item(
            "steps",
            rows.iter()
                .map(|r| r.steps)
                .collect::<Vec<u64>>()
                .into_pyarray(py),
        )?;
        d.set_item(
            "rejected_steps",
            rows.iter()
                .map(|r| r.rejected_steps)
                .collect::<Vec<u64>>()
                .into_pyarray(py),
        )?;
        d.set_item(
            "error",
            rows.iter().map(|r| r.error.clone()).collect::<Vec<_>>(),
        )?;
        Ok(d)
    }

    /// The table as a pandas DataFrame (units in `df.attrs["units"]`).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let df = py
            .import("pandas")?
            .call_method1("DataFrame", (self.columns(py)?,))?;
        df.getattr("attrs")?.set_item("units", self.units(py)?)?;
        Ok(df)
    }

    /// Monte Carlo statistics of every kept metric over the successful runs, as
    /// `ridelab montecarlo` writes them in montecarlo.json: {metric: {"unit", "n",
    /// "mean", "std", "sem", "mean_ci95": (low, high) (Student t), "min", "max",
    /// "percentiles": {"p1": .., "p5": .., ..., "p99": ..} (NumPy's default method)}}.
    /// A metric no run has is left out.
    fn statistics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, (name, unit)) in self.inner.metrics.iter().enumerate() {
            let Some(s) = statistics::summarize(&self.inner.metric_values(k)) else {
                continue;
            };
            let m = PyDict::new(py);
            m.set_item("unit", unit)?;
            m.set_item("n", s.n)?;
            m.set_item("mean", s.mean)?;
            m.set_item("std", s.std)?;
            m.set_item("sem", s.sem)?;
            m.set_item("mean_ci95", (s.mean_ci95[0], s.mean_ci95[1]))?;
            m.set_item("min", s.min)?;
            m.set_item("max", s.max)?;
            let p = PyDict::new(py);
            for (level, value) in &s.percentiles {
                p.set_item(format!("p{}", ridelab::study::format_number(*level)), value)?;
            }
            m.set_item("percentiles", p)?;
            d.set_item(name, m)?;
        }
        Ok(d)
    }

    /// Writes the table as `ridelab batch` writes batch.parquet (the same bytes), whole
    /// or not at all.
    fn to_parquet(&self, path: PathBuf) -> PyResult<()> {
        let bytes = engine::table::to_parquet(&self.inner, &self.meta).map_err(to_py)?;
        write_whole(&path, &bytes)
    }

    /// Writes the table as `ridelab batch` writes batch.csv (the same bytes), whole or
    /// not at all.
    fn to_csv(&self, path: PathBuf) -> PyResult<()> {
        write_whole(&path, engine::table::to_csv(&self.inner).as_bytes())
    }

    fn __len__(&self) -> usize {
        self.inner.rows.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "BatchResult({} runs, {} failed, {} parameters, {} metrics)",
            self.inner.rows.len(),
            self.inner.failed(),
            self.inner.parameters.len(),
            self.inner.metrics.len()
        )
    }
}

/// Runs the batch file at `path` (docs/scenarios.md, "Batches and Monte Carlo") and
/// returns its `BatchResult`. With `journal`, finished runs are recorded there and a later
/// call with the same file continues from it. `threads` sets the worker count (default
/// one per core; the result does not depend on it). The GIL is released while the runs
/// go on; Ctrl-C stops starting new runs, lets the ones under way finish (and journal
/// them), and raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (path, journal=None, threads=None))]
pub fn batch(
    py: Python<'_>,
    path: PathBuf,
    journal: Option<PathBuf>,
    threads: Option<usize>,
) -> PyResult<BatchResult> {
    let spec: BatchSpec = ridelab::study::load(&path).map_err(to_py)?;
    let plan = BatchPlan::new(spec, &path).map_err(to_py)?;
    let pool = crate::interrupt::pool(threads)?;
    // This thread keeps the GIL only to look for Ctrl-C every 50 ms.
    let result = crate::interrupt::run_interruptibly(
        py,
        &pool,
        Duration::from_millis(50),
        "batch worker",
        |stop| {
            engine::run(
                &plan,
                &BatchOptions {
                    journal: journal.as_deref(),
                    stop,
                    on_done: &|_, _| {},
                },
            )
        },
    )?;
    Ok(BatchResult::new(result, &plan))
}
