//! Linear state feedback u = −K x (LQR), sampled and held, bound to the plant by name.

use super::signature::gather;
use super::{Controller, Measurement, Reads, Signature};
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// u = −K x from the true state at each sample (a full-state design; an observer for
/// measured channels is separate). Saturation is the actuators' own.
///
/// K is m × n in the design's order: column j multiplies the state named `states[j]`, row
/// i drives the command named `commands[i]`. Binding resolves both by name, so a gain
/// designed on a model that orders its states differently applies unchanged, and a gain
/// designed on other states is refused ([`Error::Binding`]).
#[derive(Debug, Clone)]
pub struct StateFeedback {
    pub sample_time: f64,
    pub k: DMatrix<f64>,
    pub states: Vec<String>,
    pub commands: Vec<String>,
    state_index: Vec<usize>,
    command_index: Vec<usize>,
    x: Vec<f64>,
}

impl StateFeedback {
    /// A gain `k` (commands × states) with the names of its design's states and commands.
    pub fn new(
        sample_time: f64,
        k: DMatrix<f64>,
        states: Vec<String>,
        commands: Vec<String>,
    ) -> Result<Self> {
        crate::error::require_positive("control.sample_time", sample_time)?;
        if k.shape() != (commands.len(), states.len()) {
            return Err(Error::invalid(
                "control",
                format!(
                    "the gain is {}×{}, its design names {} commands and {} states",
                    k.nrows(),
                    k.ncols(),
                    commands.len(),
                    states.len()
                ),
            ));
        }
        if k.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid("control", "the gain has a non-finite entry"));
        }
        Ok(Self {
            sample_time,
            x: vec![0.0; states.len()],
            k,
            states,
            commands,
            state_index: Vec::new(),
            command_index: Vec::new(),
        })
    }

    /// The controller of an LQR design, u = −K x on the design's states and inputs.
    pub fn from_design(sample_time: f64, d: &crate::design::LqrDesign) -> Result<Self> {
        Self::new(
            sample_time,
            d.solution.k.clone(),
            d.states.clone(),
            d.inputs.clone(),
        )
    }
}

impl Controller for StateFeedback {
    fn name(&self) -> &str {
        "lqr"
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time)
    }
    fn reads(&self) -> Option<Reads> {
        Some(Reads::new(Vec::new(), self.state_index.clone()))
    }
    fn bind(&mut self, sig: &Signature) -> Result<()> {
        self.state_index = sig.states_named("lqr", &self.states)?;
        self.command_index = sig.commands_exactly("lqr", &self.commands)?;
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        gather(m.state, &self.state_index, &mut self.x);
        for (i, &c) in self.command_index.iter().enumerate() {
            commands[c] = -(0..self.k.ncols())
                .map(|j| self.k[(i, j)] * self.x[j])
                .sum::<f64>();
        }
        Ok(())
    }
}
