//! A plant unit and a controller unit connected by name, and the Gauss–Seidel exchange
//! of one communication step: what a co-simulation master does between two FMUs of the
//! same scenario (docs/fmi.md, "The controller FMU").

use super::unit::Unit;
use super::variables::{Causality, ValueType};
use crate::error::{Error, Result};

/// Value-reference pairs: each controller input fed from the plant output of the same
/// name, each controller command driving the plant input `input.<name>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    /// (plant output, controller input).
    pub measurements: Vec<(u32, u32)>,
    /// (controller output, plant input).
    pub commands: Vec<(u32, u32)>,
}

impl Connection {
    /// Connects every controller input and output by name; a name the plant lacks is an
    /// error naming it (the two units come from different scenarios).
    pub fn by_name(plant: &Unit, controller: &Unit) -> Result<Self> {
        let find = |name: &str| {
            plant.interface.find(name).map(|(vr, _)| vr).ok_or_else(|| {
                Error::invalid(
                    name,
                    "the controller unit has this variable and the plant unit has no counterpart: are they from the same scenario?",
                )
            })
        };
        let mut measurements = Vec::new();
        let mut commands = Vec::new();
        for (k, v) in controller.interface.variables.iter().enumerate() {
            match v.causality {
                Causality::Input => measurements.push((find(&v.name)?, k as u32)),
                Causality::Output => commands.push((k as u32, find(&format!("input.{}", v.name))?)),
                Causality::Parameter => {}
            }
        }
        Ok(Self {
            measurements,
            commands,
        })
    }

    /// The exchange at communication point `t` before the plant's step: the plant's
    /// outputs to the controller, the controller's step over [t, t + h], its commands to
    /// the plant. The master then steps the plant over the same interval (and may read
    /// the plant's outputs at t first, as a native run records them).
    pub fn exchange(&self, plant: &mut Unit, controller: &mut Unit, t: f64, h: f64) -> Result<()> {
        for &(p, c) in &self.measurements {
            let y = plant.get(p, ValueType::Real)?;
            controller.set(c, ValueType::Real, y)?;
        }
        controller.do_step(t, h)?;
        for &(c, p) in &self.commands {
            let u = controller.get(c, ValueType::Real)?;
            plant.set(p, ValueType::Real, u)?;
        }
        Ok(())
    }
}
