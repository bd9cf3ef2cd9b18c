//! The result of a run: named channels sampled at a fixed rate.

use super::{Channel, SolverStats};

/// Channels sampled at t_k = k / output_rate, k = 0..=N, stored column-wise.
#[derive(Debug, Clone)]
pub struct Recording {
    pub channels: Vec<Channel>,
    /// Sample times in s.
    pub t: Vec<f64>,
    /// `data[j][k]` is channel j at t[k].
    pub data: Vec<Vec<f64>>,
    pub stats: SolverStats,
    /// Simulated duration in s.
    pub duration: f64,
}

impl Recording {
    /// The samples of channel `name`, if recorded.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.channels
            .iter()
            .position(|c| c.name == name)
            .map(|j| self.data[j].as_slice())
    }
}
