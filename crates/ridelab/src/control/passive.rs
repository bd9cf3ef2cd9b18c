//! The passive "controller": no commands, never sampled.

use super::{Controller, Measurement, Reads, Signature};
use crate::error::Result;

/// No control action: every command stays 0 (an ideal actuator then exerts no force).
#[derive(Debug, Clone, Default)]
pub struct Passive;

impl Controller for Passive {
    fn name(&self) -> &str {
        "passive"
    }
    fn sample_time(&self) -> Option<f64> {
        None
    }
    fn reads(&self) -> Option<Reads> {
        Some(Reads::default())
    }
    fn bind(&mut self, _sig: &Signature) -> Result<()> {
        Ok(())
    }
    fn update(&mut self, _m: &Measurement, commands: &mut [f64]) -> Result<()> {
        commands.iter_mut().for_each(|c| *c = 0.0);
        Ok(())
    }
}
