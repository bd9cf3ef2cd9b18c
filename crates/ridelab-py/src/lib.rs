//! `ridelab._ridelab`: the Python extension over the ridelab library (not over the
//! binary). The pure-Python package `ridelab` (python/ridelab/__init__.py) re-exports it.
//!
//! - [`scenario`]: `Scenario.from_file / from_dict`, `run()`, `linear()`;
//! - [`result`]: a run's channels as NumPy arrays (each recorded channel moved into its
//!   array, no copy), metrics, units and solver statistics, `to_pandas()`, `to_polars()`;
//! - [`linear`]: A, B, C, D with their names and modes, `to_control()`;
//! - [`batch`]: `ridelab.batch(...)` on the library's batch engine and thread pool,
//!   resumable through its journal, interruptible with Ctrl-C;
//! - [`distributed`]: `BatchSession` and `run_chunk`, a batch's runs done elsewhere (the
//!   Ray backend, python/ridelab/_ray.py) and placed by the driver;
//! - [`design`]: `ridelab.design.lqr(...)`, the LQR gain with its verification;
//! - [`optimize`]: `ridelab.optimize(...)`, the optimiser of `ridelab optimize`, its
//!   generations evaluated here or by a Python callable (Ray);
//! - [`ts`]: `ridelab.ts.build / validate / synthesize` (the last with the `lmi`
//!   feature);
//! - [`compare`]: `ridelab.compare(...)`, comparison.csv as arrays and every run;
//! - [`sweep`]: `ridelab.sweep(...)`, results.csv as arrays and every run's recording;
//! - [`errors`]: library errors as `ridelab.ScenarioError` (bad input, with `.file`,
//!   `.path` and `.allowed`) and `ridelab.SimulationError`.
//!
//! Every run releases the GIL (`Python::detach`), so other Python threads go on.

mod batch;
mod compare;
mod design;
mod distributed;
mod errors;
mod interrupt;
mod linear;
mod optimize;
mod result;
mod scenario;
mod sweep;
mod ts;

use pyo3::prelude::*;

#[pymodule]
fn _ridelab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("Error", py.get_type::<errors::Error>())?;
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<result::RunResult>()?;
    m.add_class::<linear::LinearModel>()?;
    m.add_class::<batch::BatchResult>()?;
    m.add_function(wrap_pyfunction!(batch::batch, m)?)?;
    m.add_class::<design::LqrDesign>()?;
    m.add_function(wrap_pyfunction!(design::design_lqr, m)?)?;
    m.add_class::<distributed::BatchSession>()?;
    m.add_function(wrap_pyfunction!(distributed::run_chunk, m)?)?;
    m.add_function(wrap_pyfunction!(distributed::run_chunk_at, m)?)?;
    m.add_class::<optimize::OptimizeResult>()?;
    m.add_function(wrap_pyfunction!(optimize::optimize, m)?)?;
    m.add_class::<ts::TsModel>()?;
    m.add_function(wrap_pyfunction!(ts::ts_build, m)?)?;
    m.add_function(wrap_pyfunction!(ts::ts_validate, m)?)?;
    m.add_function(wrap_pyfunction!(ts::ts_synthesize, m)?)?;
    m.add("HAS_LMI", cfg!(feature = "lmi"))?;
    m.add_class::<sweep::SweepResult>()?;
    m.add_class::<compare::CompareResult>()?;
    m.add_function(wrap_pyfunction!(compare::compare, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    Ok(())
}
