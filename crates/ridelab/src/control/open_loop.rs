//! Open-loop commands from time tables, sampled and held.

use super::{Controller, Measurement};
use crate::error::{Error, Result};
use crate::sim::Channel;
use crate::TimeTable;

/// Each command k follows its own time table (piecewise linear, held at the ends),
/// sampled every `sample_time` s and held in between (ZOH), e.g. an actuator force in N.
#[derive(Debug, Clone)]
pub struct OpenLoopTable {
    sample_time: f64,
    /// One table per command, in command order (`None`: the command stays 0).
    tables: Vec<Option<TimeTable>>,
}

impl OpenLoopTable {
    pub fn new(sample_time: f64, tables: Vec<Option<TimeTable>>) -> Self {
        Self {
            sample_time,
            tables,
        }
    }
}

impl Controller for OpenLoopTable {
    fn name(&self) -> &str {
        "open-loop"
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time)
    }
    fn bind(&mut self, _channels: &[Channel], n_commands: usize) -> Result<()> {
        if self.tables.len() != n_commands {
            return Err(Error::invalid(
                "control",
                format!(
                    "the open-loop controller has {} command tables but the vehicle has {} commanded elements",
                    self.tables.len(),
                    n_commands
                ),
            ));
        }
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        for (c, table) in commands.iter_mut().zip(&self.tables) {
            *c = table.as_ref().map_or(0.0, |tab| tab.value(m.t));
        }
        Ok(())
    }
}
