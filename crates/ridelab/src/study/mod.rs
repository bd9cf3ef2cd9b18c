//! Studies: many runs of one trip, as library functions that the CLI (and the Python
//! package and FMUs to come) call. A study takes its spec (the schema of its study
//! file), builds every scenario first so that bad input fails before any simulation,
//! runs them in parallel on rayon's pool, and returns every run's recording and metrics;
//! writing files is the caller's business.
//!
//! - [`run`]: one scenario run with its metrics and timing ([`RunResult`]);
//! - [`plan`]: a list of runs ([`RunPlan`]) executed in parallel ([`run_all`]);
//! - [`batch`]: many runs with drawn parameters (Monte Carlo), each on its own random
//!   stream, journaled so that an interrupted batch resumes, tabulated as CSV and Parquet;
//! - [`compare`]: configurations side by side against a baseline;
//! - [`covariance`]: the stationary r.m.s. of a linear car on its random road, by the
//!   Lyapunov equation instead of simulation;
//! - [`sweep`]: parameter variations on a grid or one at a time;
//! - [`ts_synthesize`]: a PDC design by LMIs on a vehicle's T-S model, with its closed
//!   loops on the vehicle and on the T-S model.

pub mod batch;
pub mod compare;
pub mod covariance;
pub mod optimize;
pub mod plan;
pub mod run;
pub mod sweep;
pub mod ts;
pub mod ts_synthesize;

pub use compare::{ComparePlan, CompareSpec, Comparison};
pub use plan::{run_all, RunPlan};
pub use run::{execute, execute_into, static_loads, RunResult, StreamedRun};
pub use sweep::{Sweep, SweepPlan, SweepSpec};

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Reads a study file and deserialises it; errors name the file and the key path, with
/// serde's "expected one of" said as "allowed:".
pub fn load<T: serde::de::DeserializeOwned>(file: &Path) -> Result<T> {
    let f = file.display().to_string();
    let tree = crate::scenario::read_tree(file).map_err(|e| e.in_file(&f))?;
    serde_path_to_error::deserialize::<_, T>(tree).map_err(|e| {
        let mut path = e.path().to_string();
        if path == "." {
            path.clear();
        }
        let msg = e.into_inner().to_string();
        // toml adds "in `key`" on a second line; the path already says where.
        let msg = msg.lines().next().unwrap_or_default().trim_end();
        // serde's "missing field `runs`" at the top reads better as `runs: missing`.
        if let Some(key) = msg
            .strip_prefix("missing field `")
            .and_then(|r| r.strip_suffix('`'))
        {
            let at = if path.is_empty() {
                key.to_string()
            } else {
                format!("{path}.{key}")
            };
            return Error::invalid(at, "missing (a required key)").in_file(&f);
        }
        Error::invalid(path, msg.replace(", expected one of", "; allowed:")).in_file(&f)
    })
}

/// Resolves `rel` against the directory of `file` (study files name their scenarios
/// relative to themselves).
pub fn beside(file: &Path, rel: &str) -> PathBuf {
    file.parent().unwrap_or(Path::new(".")).join(rel)
}

/// A number as study tables and labels write it ([`crate::number::format`]).
pub fn format_number(v: f64) -> String {
    crate::number::format(v)
}
