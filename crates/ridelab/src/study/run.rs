//! One run of a scenario with its metrics and timing.

use crate::error::Result;
use crate::metrics::Metrics;
use crate::metrics::OnlineMetrics;
use crate::scenario::Scenario;
use crate::sim::{Fanout, Recording, SampleSink, SolverStats};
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

/// Each corner's id and static tyre load (N), in corner order: what tyre metrics are
/// relative to.
pub fn static_loads(s: &Scenario) -> Vec<(String, f64)> {
    s.model
        .vehicle
        .corners
        .iter()
        .zip(s.model.static_tire_loads())
        .map(|(c, w)| (c.id.clone(), *w))
        .collect()
}

/// Runs a built scenario once and computes its metrics (tyre metrics relative to each
/// corner's static load).
pub fn execute(s: &Scenario) -> Result<RunResult> {
    let start = Instant::now();
    let (recording, controller) = s.run_with_report()?;
    let wall_time_s = start.elapsed().as_secs_f64();
    let metrics = crate::metrics::summary::summarize_columns(
        &recording,
        s.metric_channels(),
        &static_loads(s),
    )?;
    Ok(RunResult {
        recording,
        controller,
        metrics,
        wall_time_s,
    })
}

/// A run whose samples were streamed ([`execute_into`]): everything of a [`RunResult`]
/// but the recording.
#[derive(Debug, Clone)]
pub struct StreamedRun {
    pub stats: SolverStats,
    /// Simulated duration (s).
    pub duration: f64,
    /// What the controller reported about the run.
    pub controller: Vec<(String, f64)>,
    /// Every metric (of the selected channels with `output.metrics = "selected"`),
    /// computed online from every output sample (the same bits as [`execute`]'s).
    pub metrics: Metrics,
    /// Wall time of the simulation and its online metrics (s): what the real-time factor
    /// is of, comparable with [`RunResult::wall_time_s`].
    pub wall_time_s: f64,
    /// Wall time spent in the caller's sink (writing files), not in `wall_time_s` (s).
    pub sink_time_s: f64,
}

impl StreamedRun {
    /// Simulated time over wall time.
    pub fn real_time_factor(&self) -> f64 {
        self.duration / self.wall_time_s.max(1e-12)
    }
}

/// Runs a built scenario once, handing every output sample to `sink` (file writers, a
/// plot buffer) and to the online metrics as it is produced: memory does not grow with
/// the duration. When `sink` and the metrics read only channels that equal a state
/// ([`SampleSink::reads`], `output.metrics = "selected"`), no output sample evaluates
/// the model.
pub fn execute_into(s: &Scenario, sink: &mut dyn SampleSink) -> Result<StreamedRun> {
    let start = Instant::now();
    let dt = 1.0 / s.settings.output_rate;
    let channels = crate::sim::Plant::channels(&s.model);
    let all: Vec<usize> = (0..channels.len()).collect();
    let columns = s.metric_channels().unwrap_or(&all);
    let mut metrics =
        OnlineMetrics::over(channels, columns, &static_loads(s), dt, s.settings.duration)?;
    let mut timed = Timed {
        inner: sink,
        seconds: 0.0,
    };
    let (stats, controller) = {
        let mut both = Fanout(vec![&mut metrics, &mut timed]);
        s.run_into(&mut both)?
    };
    let metrics = metrics.finish()?;
    let sink_time_s = timed.seconds;
    Ok(StreamedRun {
        stats,
        duration: s.settings.duration,
        controller,
        metrics,
        wall_time_s: (start.elapsed().as_secs_f64() - sink_time_s).max(0.0),
        sink_time_s,
    })
}

/// A sink that adds up the wall time spent in another.
struct Timed<'a> {
    inner: &'a mut dyn SampleSink,
    seconds: f64,
}

impl SampleSink for Timed<'_> {
    fn sample(&mut self, t: f64, y: &[f64]) -> Result<()> {
        let start = Instant::now();
        let r = self.inner.sample(t, y);
        self.seconds += start.elapsed().as_secs_f64();
        r
    }
    fn reads(&self) -> Option<Vec<usize>> {
        self.inner.reads()
    }
}
