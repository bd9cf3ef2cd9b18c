//! The controller unit's run: the scenario's sampled controller fed from inputs.
//!
//! `doStep(t, h)` takes every sample k·T_s due in [t, t + h) with the inputs as set at
//! t, and its outputs are then the commands to hold. A master that reads the
//! controller's outputs after its step and before the plant's (Gauss–Seidel order) and
//! steps both at h = T_s reproduces the native closed loop: u(t_k) = f(y(t_k)) held over
//! [t_k, t_k + T_s]. With h > T_s the samples inside a step see the inputs of its start.

use super::variables::{Interface, Role};
use crate::control::{Controller, Measurement, Signature};
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::sim::Plant;

pub(super) struct ControllerRun {
    controller: Box<dyn Controller>,
    /// The plant's channel and state vectors as the controller sees them: what it reads
    /// from the inputs, zero elsewhere.
    channels: Vec<f64>,
    states: Vec<f64>,
    commands: Vec<f64>,
    /// (value reference, role) of every channel or state input.
    inputs: Vec<(usize, Role)>,
    sample_time: Option<f64>,
    next_sample: u64,
    pub t: f64,
}

impl ControllerRun {
    pub fn new(scenario: Scenario, iface: &Interface, t0: f64) -> Result<Self> {
        let mut controller = scenario.controller()?;
        controller.bind(&Signature::of(&scenario.model))?;
        let sample_time = controller.sample_time();
        let inputs = iface
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| matches!(v.role, Role::Channel(_) | Role::State(_)))
            .map(|(k, v)| (k, v.role.clone()))
            .collect();
        let m = &scenario.model;
        // The first sample at or after the start time.
        let next_sample = sample_time.map_or(0, |ts| (t0 / ts - 1e-9).ceil().max(0.0) as u64);
        Ok(Self {
            controller,
            channels: vec![0.0; m.channels().len()],
            states: vec![0.0; m.state_names().len()],
            commands: vec![0.0; m.n_commands()],
            inputs,
            sample_time,
            next_sample,
            t: t0,
        })
    }

    pub fn output(&self, role: &Role) -> Result<f64> {
        match role {
            Role::Command(k) => Ok(self.commands[*k]),
            _ => Err(Error::invalid("value reference", "not an output")),
        }
    }

    pub fn step(&mut self, values: &[f64], t: f64, h: f64) -> Result<()> {
        self.t = t;
        for (vr, role) in &self.inputs {
            match role {
                Role::Channel(j) => self.channels[*j] = values[*vr],
                Role::State(j) => self.states[*j] = values[*vr],
                _ => {}
            }
        }
        let end = self.t + h;
        if let Some(ts) = self.sample_time {
            loop {
                let tk = self.next_sample as f64 * ts;
                if tk >= end - 1e-9 * end.abs().max(1.0) {
                    break;
                }
                let m = Measurement {
                    t: tk,
                    channels: &self.channels,
                    state: &self.states,
                };
                // Into a copy: a failed sample leaves the outputs at the last good commands.
                let mut next = self.commands.clone();
                self.controller.update(&m, &mut next)?;
                if let Some((k, v)) = next.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(Error::Diverged {
                        t: tk,
                        state: format!("command {k}"),
                        value: *v,
                    });
                }
                self.commands = next;
                self.next_sample += 1;
            }
        }
        self.t = end;
        Ok(())
    }
}
