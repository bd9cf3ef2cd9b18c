//! Long library work from Python: on a rayon pool of its own, on a worker thread, while
//! the calling thread keeps the GIL only to look for Ctrl-C. A Ctrl-C sets the stop flag
//! the work watches (it stops cleanly, journaling what finished) and is raised once the
//! work has returned.

use crate::errors::to_py;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// A pool of `threads` workers (default one per core); 0 is refused.
pub fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err(PyValueError::new_err("threads: allowed: 1 or more"));
        }
        builder = builder.num_threads(n);
    }
    builder
        .build()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Runs `work(stop)` on `pool` in a worker thread, checking for signals every `poll`.
/// A panic of the worker is reported as `"the {what} thread panicked"`; a library error
/// as its Python exception; a Ctrl-C as KeyboardInterrupt after the work has stopped.
pub fn run_interruptibly<T: Send>(
    py: Python<'_>,
    pool: &rayon::ThreadPool,
    poll: Duration,
    what: &str,
    work: impl FnOnce(&AtomicBool) -> ridelab::error::Result<T> + Send,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let mut interrupted = None;
    let result = std::thread::scope(|scope| {
        let worker = scope.spawn(|| pool.install(|| work(&stop)));
        // Until the worker ends, however it ends (a panic too: a flag set after the
        // work would never be set).
        while !worker.is_finished() {
            if let Err(e) = py.check_signals() {
                stop.store(true, Ordering::Relaxed);
                interrupted.get_or_insert(e);
            }
            py.detach(|| std::thread::sleep(poll));
        }
        worker.join()
    });
    let value = result
        .map_err(|_| PyRuntimeError::new_err(format!("the {what} thread panicked")))?
        .map_err(to_py)?;
    match interrupted {
        Some(e) => Err(e),
        None => Ok(value),
    }
}
