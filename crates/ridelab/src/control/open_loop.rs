//! Open-loop commands from time tables, sampled and held.

use super::{Controller, Measurement, Reads, Signature};
use crate::error::{Error, Result};
use crate::TimeTable;

/// Each command k follows its own time table (piecewise linear, held at the ends),
/// sampled every `sample_time` s and held in between (ZOH), e.g. an actuator force in N.
#[derive(Debug, Clone)]
pub struct OpenLoopTable {
    sample_time: f64,
    /// One table per command (`None`: the command stays 0), and the command names
    /// (`<corner>.command`) they drive, bound by name.
    tables: Vec<Option<TimeTable>>,
    names: Vec<String>,
    index: Vec<usize>,
}

impl OpenLoopTable {
    /// `tables[k]` drives the command named `names[k]`.
    pub fn new(
        sample_time: f64,
        tables: Vec<Option<TimeTable>>,
        names: Vec<String>,
    ) -> Result<Self> {
        if tables.len() != names.len() {
            return Err(Error::invalid(
                "control",
                format!(
                    "the open-loop controller has {} command tables for {} command names",
                    tables.len(),
                    names.len()
                ),
            ));
        }
        Ok(Self {
            sample_time,
            tables,
            names,
            index: Vec::new(),
        })
    }
}

impl Controller for OpenLoopTable {
    fn name(&self) -> &str {
        "open-loop"
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time)
    }
    fn reads(&self) -> Option<Reads> {
        Some(Reads::default())
    }
    fn bind(&mut self, sig: &Signature) -> Result<()> {
        self.index = sig.commands_exactly("open-loop", &self.names)?;
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        for (&k, table) in self.index.iter().zip(&self.tables) {
            commands[k] = table.as_ref().map_or(0.0, |tab| tab.value(m.t));
        }
        Ok(())
    }
}
