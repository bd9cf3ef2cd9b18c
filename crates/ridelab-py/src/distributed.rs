//! The pieces a distributed driver needs (the Ray backend in python/ridelab/_ray.py,
//! or any other scheduler): a `BatchSession` on the driver, which owns the journal and
//! places rows, and `run_chunk`, which a worker calls to run some of the batch's runs
//! from the session's self-contained `payload` and returns them as an Arrow table (IPC
//! stream bytes). Both are the library's own `Session`, `chunk` and `payload`, so rows
//! from workers are placed, journaled and sorted exactly as a local batch's.

use crate::batch::BatchResult;
use crate::errors::to_py;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use ridelab::study::batch::{chunk, BatchPlan, BatchSpec, Session};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// A batch being collected on the driver: `pending()` are the runs without a row,
/// `payload` is what a worker needs to run any of them (`run_chunk(payload, runs)`),
/// `add(table)` places a worker's rows (journaled at once when a journal is given; a row
/// placed twice is kept once), `finish()` gives the `BatchResult`.
#[pyclass(module = "ridelab")]
pub struct BatchSession {
    plan: BatchPlan,
    payload: String,
    session: Option<Session>,
}

impl BatchSession {
    fn session(&mut self) -> PyResult<&mut Session> {
        self.session
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("this BatchSession is finished"))
    }
}

#[pymethods]
impl BatchSession {
    /// Plans the batch file at `path` and opens its journal (created, or resumed when it
    /// holds rows of this batch; a journal of another batch is refused).
    #[new]
    #[pyo3(signature = (path, journal=None))]
    fn new(path: PathBuf, journal: Option<PathBuf>) -> PyResult<Self> {
        let spec: BatchSpec = ridelab::study::load(&path).map_err(to_py)?;
        let plan = BatchPlan::new(spec, &path).map_err(to_py)?;
        let payload = plan.to_payload().map_err(to_py)?;
        let session = Session::open(&plan, journal.as_deref()).map_err(to_py)?;
        Ok(Self {
            plan,
            payload,
            session: Some(session),
        })
    }

    /// The plan as one JSON text (batch spec and base scenario; no file needed on the
    /// worker). Send it to the workers once (e.g. `ray.put`).
    #[getter]
    fn payload(&self) -> &str {
        &self.payload
    }

    /// The batch's run count.
    #[getter]
    fn total(&self) -> u64 {
        self.plan.runs()
    }

    /// Runs with a row so far (resumed ones included).
    #[getter]
    fn finished(&mut self) -> PyResult<u64> {
        Ok(self.session()?.finished())
    }

    /// Rows read back from the journal when the session opened.
    #[getter]
    fn resumed(&mut self) -> PyResult<u64> {
        Ok(self.session()?.resumed())
    }

    /// The runs without a row, in index order (uint64 array).
    fn pending<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let p: Vec<u64> = self.session()?.pending().collect();
        Ok(p.into_pyarray(py).into_any())
    }

    /// Places the rows of a chunk table (the bytes `run_chunk` returned); returns how
    /// many were new. A table of another batch is refused (ScenarioError).
    fn add(&mut self, py: Python<'_>, table: &[u8]) -> PyResult<usize> {
        let outcomes = py
            .detach(|| chunk::decode(&self.plan, table))
            .map_err(to_py)?;
        let plan = &self.plan;
        let session = self
            .session
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("this BatchSession is finished"))?;
        let mut placed = 0;
        for o in outcomes {
            if session.add(plan, o).map_err(to_py)? {
                placed += 1;
            }
        }
        Ok(placed)
    }

    /// Flushes the journal to disk.
    fn sync(&mut self) -> PyResult<()> {
        self.session()?.sync().map_err(to_py)
    }

    /// The result (rows sorted by run; `complete` says whether every run has one). The
    /// session is closed afterwards.
    fn finish(&mut self) -> PyResult<BatchResult> {
        let s = self
            .session
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("this BatchSession is finished"))?;
        Ok(BatchResult::new(s.finish().map_err(to_py)?, &self.plan))
    }

    fn __repr__(&self) -> String {
        match &self.session {
            Some(s) => format!(
                "BatchSession({}, {} of {} runs done)",
                self.plan.file.display(),
                s.finished(),
                s.total()
            ),
            None => format!("BatchSession({}, finished)", self.plan.file.display()),
        }
    }
}

/// The last payload's plan, per worker process: a task after the first skips parsing
/// and checking it again. Keyed by the payload text itself.
static PLAN: Mutex<Option<(String, Arc<BatchPlan>)>> = Mutex::new(None);
/// One thread pool per thread count, built once per process.
static POOLS: Mutex<Option<HashMap<usize, Arc<rayon::ThreadPool>>>> = Mutex::new(None);

fn plan_of(payload: &str) -> ridelab::error::Result<Arc<BatchPlan>> {
    let mut cached = PLAN.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((text, plan)) = cached.as_ref() {
        if text == payload {
            return Ok(plan.clone());
        }
    }
    let plan = Arc::new(BatchPlan::from_payload(payload)?);
    *cached = Some((payload.to_string(), plan.clone()));
    Ok(plan)
}

fn pool(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    let pools = pools.get_or_insert_with(HashMap::new);
    if let Some(p) = pools.get(&threads) {
        return Ok(p.clone());
    }
    let p = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
    );
    pools.insert(threads, p.clone());
    Ok(p)
}

/// Runs `work` on a payload's plan on `threads` threads with the GIL released, and
/// returns its outcomes as Arrow IPC stream bytes.
fn chunk_bytes<'py>(
    py: Python<'py>,
    payload: &str,
    threads: usize,
    work: impl FnOnce(&BatchPlan) -> ridelab::error::Result<Vec<ridelab::study::batch::RunOutcome>>
        + Send,
) -> PyResult<Bound<'py, PyBytes>> {
    if threads == 0 {
        return Err(PyValueError::new_err("threads: allowed: 1 or more"));
    }
    let pool = pool(threads)?;
    let bytes = py
        .detach(|| {
            let plan = plan_of(payload)?;
            let outcomes = pool.install(|| work(&plan))?;
            chunk::encode(&plan, &outcomes)
        })
        .map_err(to_py)?;
    Ok(PyBytes::new(py, &bytes))
}

/// Runs the given runs of a batch (a `BatchSession.payload`) on `threads` threads, the
/// GIL released, and returns their rows as an Arrow table in IPC stream bytes
/// (`pyarrow.ipc.open_stream(b).read_all()` reads it; `BatchSession.add(b)` places it).
/// A run that fails is a row with its error; a payload from another ridelab version is
/// refused (ScenarioError).
#[pyfunction]
#[pyo3(signature = (payload, runs, threads=1))]
pub fn run_chunk<'py>(
    py: Python<'py>,
    payload: &str,
    runs: Vec<u64>,
    threads: usize,
) -> PyResult<Bound<'py, PyBytes>> {
    chunk_bytes(py, payload, threads, |plan| chunk::run_chunk(plan, &runs))
}

/// Runs the given (run, [values]) pairs of a batch payload (an optimiser's points rather
/// than draws) on `threads` threads, the GIL released; their rows as an Arrow IPC stream,
/// as `run_chunk`.
#[pyfunction]
#[pyo3(signature = (payload, asks, threads=1))]
pub fn run_chunk_at<'py>(
    py: Python<'py>,
    payload: &str,
    asks: Vec<(u64, Vec<f64>)>,
    threads: usize,
) -> PyResult<Bound<'py, PyBytes>> {
    chunk_bytes(py, payload, threads, |plan| {
        chunk::run_chunk_with(plan, &asks)
    })
}
