//! The CLI side of studies: loading study files with located errors, a progress bar for
//! `ridelab::study`'s parallel runs, and the timing summary. The pipelines themselves
//! (compare, sweep) are library functions in `ridelab::study`.

use crate::error::{CliError, CliResult};
use indicatif::{ProgressBar, ProgressStyle};
use ridelab::scenario::Scenario;
use ridelab::study::RunResult;
use std::path::Path;

pub use ridelab::study::beside;

/// Deserialises a study file with located errors.
pub fn load<T: serde::de::DeserializeOwned>(file: &Path) -> CliResult<T> {
    ridelab::study::load(file).map_err(CliError::from)
}

/// A progress bar over `n` runs with their rate and ETA (indicatif hides it when stderr is
/// not a terminal).
pub fn progress(n: usize) -> ProgressBar {
    let pb = ProgressBar::new(n as u64);
    if let Ok(style) = ProgressStyle::with_template(
        "{bar:40} {pos}/{len} runs, {per_sec}, {elapsed_precise} (eta {eta})",
    ) {
        pb.set_style(style);
    }
    pb
}

/// Real-time factor summary of a set of runs.
pub fn timing_line(results: &[(Scenario, RunResult)], wall: f64) -> String {
    let sim: f64 = results.iter().map(|(_, r)| r.recording.duration).sum();
    format!(
        "{} runs, {:.1} s simulated in {:.3} s wall (aggregate real-time factor {:.0} on {} threads)",
        results.len(),
        sim,
        wall,
        sim / wall.max(1e-12),
        rayon::current_num_threads()
    )
}
