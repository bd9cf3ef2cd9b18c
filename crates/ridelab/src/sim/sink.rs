//! Where a run's output samples go as they are produced: into a [`super::Recording`] in
//! memory, or through running metrics and file writers that never hold more than a
//! chunk (docs/outputs.md, "Long runs").

use crate::error::Result;

/// Receives the output samples of a run in time order: at t_k = k / output_rate, one
/// value per channel in the plant's channel order, every value finite (the runner
/// refuses a non-finite output before it reaches a sink).
pub trait SampleSink {
    /// One output sample: time t (s) and the channel values `y` (channel units).
    fn sample(&mut self, t: f64, y: &[f64]) -> Result<()>;

    /// The channels this sink reads, as indices in the plant's channel order, or `None`
    /// for every channel (the default). When the sinks of a run read only channels that
    /// equal a state ([`super::Plant::channel_state`]), the runner fills those from the
    /// state and evaluates nothing else; the entries of `y` that no sink reads are then
    /// unspecified (finite).
    fn reads(&self) -> Option<Vec<usize>> {
        None
    }
}

/// Several sinks fed the same samples, in order (metrics, files, a plot buffer).
pub struct Fanout<'a>(pub Vec<&'a mut dyn SampleSink>);

impl SampleSink for Fanout<'_> {
    fn sample(&mut self, t: f64, y: &[f64]) -> Result<()> {
        for s in &mut self.0 {
            s.sample(t, y)?;
        }
        Ok(())
    }
    /// The union of what the sinks read, sorted (`None` if any reads every channel).
    fn reads(&self) -> Option<Vec<usize>> {
        let mut all = Vec::new();
        for s in &self.0 {
            all.extend(s.reads()?);
        }
        all.sort_unstable();
        all.dedup();
        Some(all)
    }
}

/// The in-memory recording's columns, each allocated once at its final length.
pub(crate) struct Columns {
    pub t: Vec<f64>,
    pub columns: Vec<Vec<f64>>,
}

impl Columns {
    pub fn with_capacity(channels: usize, samples: usize) -> Self {
        Columns {
            t: Vec::with_capacity(samples),
            columns: (0..channels).map(|_| Vec::with_capacity(samples)).collect(),
        }
    }
}

impl SampleSink for Columns {
    fn sample(&mut self, t: f64, y: &[f64]) -> Result<()> {
        for (c, v) in self.columns.iter_mut().zip(y) {
            c.push(*v);
        }
        self.t.push(t);
        Ok(())
    }
}
