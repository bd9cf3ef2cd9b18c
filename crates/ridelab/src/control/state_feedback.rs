//! Linear state feedback u = −K x (LQR), sampled and held.

use super::{Controller, Measurement};
use crate::error::{Error, Result};
use crate::sim::Channel;
use nalgebra::DMatrix;

/// u = −K x from the true state at each sample (a full-state design; an observer for
/// measured channels is separate). Saturation is the actuators' own.
#[derive(Debug, Clone)]
pub struct StateFeedback {
    pub sample_time: f64,
    pub k: DMatrix<f64>,
}

impl Controller for StateFeedback {
    fn name(&self) -> &str {
        "lqr"
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time)
    }
    fn bind(&mut self, _channels: &[Channel], n_commands: usize) -> Result<()> {
        if self.k.nrows() != n_commands {
            return Err(Error::invalid(
                "control",
                format!(
                    "the gain has {} rows for {n_commands} commands",
                    self.k.nrows()
                ),
            ));
        }
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        if m.state.len() != self.k.ncols() {
            return Err(Error::invalid(
                "control",
                format!(
                    "the gain has {} columns for {} states",
                    self.k.ncols(),
                    m.state.len()
                ),
            ));
        }
        for (i, c) in commands.iter_mut().enumerate() {
            *c = -(0..self.k.ncols())
                .map(|j| self.k[(i, j)] * m.state[j])
                .sum::<f64>();
        }
        Ok(())
    }
}
