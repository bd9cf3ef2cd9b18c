//! One run of a scenario with its metrics and timing.

use crate::error::Result;
use crate::metrics::Metrics;
use crate::scenario::Scenario;
use crate::sim::Recording;
use std::time::Instant;

/// A finished run: the recording, what the controller reported, the metrics of
/// docs/outputs.md and the wall time.
pub struct RunResult {
    pub recording: Recording,
    /// What the controller reported about the run (e.g. MPC solve times and slack).
    pub controller: Vec<(String, f64)>,
    /// Every metric with its unit (docs/outputs.md, metrics.json).
    pub metrics: Metrics,
    pub wall_time_s: f64,
}

impl RunResult {
    /// Simulated time over wall time (above 1 is faster than real time).
    pub fn real_time_factor(&self) -> f64 {
        self.recording.duration / self.wall_time_s.max(1e-12)
    }
}

/// Runs a built scenario once and computes its metrics (tyre metrics relative to each
/// corner's static load).
pub fn execute(s: &Scenario) -> Result<RunResult> {
    let start = Instant::now();
    let (recording, controller) = s.run_with_report()?;
    let wall_time_s = start.elapsed().as_secs_f64();
    let loads: Vec<(String, f64)> = s
        .model
        .vehicle
        .corners
        .iter()
        .zip(s.model.static_tire_loads())
        .map(|(c, w)| (c.id.clone(), *w))
        .collect();
    let metrics = crate::metrics::summary::summarize(&recording, &loads)?;
    Ok(RunResult {
        recording,
        controller,
        metrics,
        wall_time_s,
    })
}
