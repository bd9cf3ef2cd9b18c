//! Semi-active control of commanded dampers: a desired-force law per corner and a law
//! that turns the desired force into the damper's command.

use super::corner_signals::{CornerChannels, CornerSignals};
use super::force_laws::ForceLaw;
use super::{Controller, Measurement, Reads, Signature};
use crate::element::{DamperElement, ElementInput};
use crate::error::{Error, Result};
use std::sync::Arc;

/// Something that proposes a desired damper force (N, c·Δ̇ sign) from a corner's signals.
pub trait DesiredForce: Send {
    fn desired(&mut self, s: &CornerSignals) -> f64;
}

impl DesiredForce for ForceLaw {
    fn desired(&mut self, s: &CornerSignals) -> f64 {
        ForceLaw::desired(self, s)
    }
}

/// How a desired force f_d becomes a command v in [v_min, v_max].
#[derive(Debug, Clone)]
pub enum CommandLaw {
    /// Clipped-optimal (Dyke, Spencer, Sain & Carlson 1996): v = v_max·H[(f_d − f)·f],
    /// with f the measured damper force: raise the command when the damper must push
    /// harder in the direction it already pushes, drop it otherwise (v_min instead of 0).
    ClippedOptimal,
    /// Two-state: v_max when the desired force is non-zero and dissipative (f_d·Δ̇ > 0),
    /// v_min otherwise (on-off skyhook, ADD).
    OnOff,
    /// Inverse damper model: the command whose steady force (coil settled, internal
    /// states as measured) equals f_d, found by bisection over the command range and
    /// clipped to it; v_min when f_d is not dissipative. Ignores the coil lag. One model
    /// per commanded corner, in the order of the controller's corners.
    InverseModel(Vec<Arc<dyn DamperElement>>),
}

/// A semi-active controller over every commanded damper of a vehicle.
pub struct SemiActive {
    name: String,
    sample_time: f64,
    /// One law per corner (so a stateful law, e.g. a fuzzy engine's buffers, is per corner).
    laws: Vec<Box<dyn DesiredForce>>,
    command: CommandLaw,
    /// Per commanded corner: its id, command index and range.
    corners: Vec<(String, usize, f64, f64)>,
    bound: Vec<CornerChannels>,
}

impl SemiActive {
    /// `corners`: (corner id, command index, v_min, v_max) of every commanded damper;
    /// `laws`: one desired-force law per entry of `corners`.
    pub fn new(
        name: impl Into<String>,
        sample_time: f64,
        laws: Vec<Box<dyn DesiredForce>>,
        command: CommandLaw,
        corners: Vec<(String, usize, f64, f64)>,
    ) -> Self {
        Self {
            name: name.into(),
            sample_time,
            laws,
            command,
            corners,
            bound: Vec::new(),
        }
    }

    fn to_command(&self, k: usize, s: &CornerSignals, f_d: f64, y: &[f64]) -> f64 {
        let (_, _, lo, hi) = self.corners[k];
        match &self.command {
            CommandLaw::ClippedOptimal => {
                if (f_d - s.damper_force) * s.damper_force > 0.0 {
                    hi
                } else {
                    lo
                }
            }
            CommandLaw::OnOff => {
                if f_d * s.travel_vel > 0.0 {
                    hi
                } else {
                    lo
                }
            }
            CommandLaw::InverseModel(models) => {
                let d = &models[k];
                if f_d * s.travel_vel <= 0.0 {
                    return lo;
                }
                let mut states: Vec<f64> =
                    self.bound[k].damper_states.iter().map(|&j| y[j]).collect();
                let coil = d.coil_state();
                let input = ElementInput {
                    travel: s.travel,
                    travel_vel: s.travel_vel,
                    command: 0.0,
                };
                let mut force_at = |u: f64| {
                    if let Some(c) = coil {
                        states[c] = u;
                    }
                    -d.force(&input, &states)
                };
                // |f| grows with the command in the direction of motion.
                let sign = s.travel_vel.signum();
                let target = f_d * sign;
                if force_at(hi) * sign <= target {
                    return hi;
                }
                if force_at(lo) * sign >= target {
                    return lo;
                }
                let (mut a, mut b) = (lo, hi);
                for _ in 0..40 {
                    let m = 0.5 * (a + b);
                    if force_at(m) * sign < target {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                0.5 * (a + b)
            }
        }
    }
}

impl Controller for SemiActive {
    fn name(&self) -> &str {
        &self.name
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time)
    }
    fn reads(&self) -> Option<Reads> {
        Some(Reads::new(
            self.bound
                .iter()
                .flat_map(|b| b.indices(matches!(self.command, CommandLaw::InverseModel(_))))
                .collect(),
            Vec::new(),
        ))
    }
    fn bind(&mut self, sig: &Signature) -> Result<()> {
        if self.laws.len() != self.corners.len() {
            return Err(Error::invalid(
                "control",
                format!(
                    "the {} controller has {} laws for {} dampers",
                    self.name,
                    self.laws.len(),
                    self.corners.len()
                ),
            ));
        }
        // Each corner's command is `<corner>.command`; its index is the plant's.
        let names: Vec<String> = self
            .corners
            .iter()
            .map(|(id, ..)| format!("{id}.command"))
            .collect();
        let index = sig.commands_exactly(&self.name, &names)?;
        for (c, k) in self.corners.iter_mut().zip(index) {
            c.1 = k;
        }
        self.bound = self
            .corners
            .iter()
            .map(|(id, ..)| CornerChannels::bind(sig.channels, id, &self.name))
            .collect::<Result<_>>()?;
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        for k in 0..self.corners.len() {
            let s = self.bound[k].read(m.channels);
            let f_d = self.laws[k].desired(&s);
            let v = self.to_command(k, &s, f_d, m.channels);
            commands[self.corners[k].1] = v;
        }
        Ok(())
    }
}

/// A fixed command per commanded element ("passive-off" at the lowest current,
/// "passive-on" at the highest, or any level in between).
#[derive(Debug, Clone)]
pub struct Constant {
    pub sample_time: f64,
    /// The commands and their names (`<corner>.command`), bound by name.
    pub commands: Vec<f64>,
    pub names: Vec<String>,
    index: Vec<usize>,
}

impl Constant {
    /// `commands[k]` is held on the command named `names[k]`.
    pub fn new(sample_time: f64, commands: Vec<f64>, names: Vec<String>) -> Result<Self> {
        if commands.len() != names.len() {
            return Err(Error::invalid(
                "control",
                format!(
                    "{} constant commands for {} command names",
                    commands.len(),
                    names.len()
                ),
            ));
        }
        Ok(Self {
            sample_time,
            commands,
            names,
            index: Vec::new(),
        })
    }
}

impl Controller for Constant {
    fn name(&self) -> &str {
        "constant"
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time)
    }
    fn reads(&self) -> Option<Reads> {
        Some(Reads::default())
    }
    fn bind(&mut self, sig: &Signature) -> Result<()> {
        self.index = sig.commands_exactly("constant", &self.names)?;
        Ok(())
    }
    fn update(&mut self, _m: &Measurement, commands: &mut [f64]) -> Result<()> {
        for (&k, &v) in self.index.iter().zip(&self.commands) {
            commands[k] = v;
        }
        Ok(())
    }
}
