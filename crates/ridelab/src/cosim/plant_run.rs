//! The plant unit's run: the vehicle integrated from one communication point to the
//! next by the scenario's own integrator (DOPRI5 by default), landing exactly on each.

use super::road_inputs::RoadInputs;
use super::variables::{Interface, Role};
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::sim::runner::stepper_for;
use crate::sim::stepper::Stepper;
use crate::sim::{Plant, Runner, SolverStats};
use crate::vehicle::model::MAX_CORNERS;

pub(super) struct PlantRun {
    scenario: Scenario,
    embedded: bool,
    pub t: f64,
    x: Vec<f64>,
    /// Value references of the command inputs (command order) and of each corner's road
    /// height and rate inputs.
    command_vr: Vec<usize>,
    road_vr: Vec<(usize, usize)>,
    /// Channel values at `t` for the current inputs (computed when first read).
    y: Option<Vec<f64>>,
    /// The integrator, kept from step to step (its step-size memory).
    stepper: Option<Box<dyn Stepper>>,
    pub stats: SolverStats,
}

impl PlantRun {
    pub fn new(scenario: Scenario, iface: &Interface, embedded: bool, t0: f64) -> Result<Self> {
        let find = |want: Role| {
            iface
                .variables
                .iter()
                .position(|v| v.role == want)
                .ok_or_else(|| Error::invalid("interface", format!("no variable for {want:?}")))
        };
        let nc = scenario.model.vehicle.corners.len();
        let command_vr = (0..scenario.model.n_commands())
            .map(|k| find(Role::Command(k)))
            .collect::<Result<_>>()?;
        let road_vr = (0..nc)
            .map(|i| Ok((find(Role::RoadHeight(i))?, find(Role::RoadRate(i))?)))
            .collect::<Result<_>>()?;
        let x = scenario.model.initial_state();
        Ok(Self {
            scenario,
            embedded,
            t: t0,
            x,
            command_vr,
            road_vr,
            y: None,
            stepper: None,
            stats: SolverStats::default(),
        })
    }

    pub fn inputs_changed(&mut self) {
        self.y = None;
    }

    fn commands(&self, values: &[f64]) -> Vec<f64> {
        self.command_vr.iter().map(|&k| values[k]).collect()
    }

    /// The road inputs as held from `t`; `derivs` holds the inputs' first derivatives
    /// where the master gave them.
    fn road_inputs(&self, values: &[f64], derivs: &[Option<f64>]) -> RoadInputs<'_> {
        let mut road = [(0.0, 0.0); MAX_CORNERS];
        let mut slopes = [(None, 0.0); MAX_CORNERS];
        for ((r, s), &(h, dh)) in road.iter_mut().zip(slopes.iter_mut()).zip(&self.road_vr) {
            *r = (values[h], values[dh]);
            *s = (derivs[h], derivs[dh].unwrap_or(0.0));
        }
        RoadInputs {
            model: &self.scenario.model,
            t_c: self.t,
            road,
            slopes,
        }
    }

    /// The value of an output variable at the current time and inputs.
    pub fn output(&mut self, role: &Role, values: &[f64], derivs: &[Option<f64>]) -> Result<f64> {
        if self.y.is_none() {
            let u = self.commands(values);
            let mut y = vec![0.0; self.scenario.model.channels().len()];
            if self.embedded {
                self.scenario.model.outputs(self.t, &self.x, &u, &mut y);
            } else {
                self.road_inputs(values, derivs)
                    .outputs(self.t, &self.x, &u, &mut y);
            }
            self.y = Some(y);
        }
        match (role, &self.y) {
            (Role::Channel(j), Some(y)) => Ok(y[*j]),
            (Role::State(j), _) => Ok(self.x[*j]),
            _ => Err(Error::invalid("value reference", "not an output")),
        }
    }

    /// Integrates over [t, t + h] with the inputs held, and leaves each road input at its
    /// held value at t + h (so that outputs read before the master sets new inputs, and
    /// inputs it does not set again, continue the hold instead of jumping back).
    pub fn step(
        &mut self,
        values: &mut [f64],
        derivs: &[Option<f64>],
        t: f64,
        h: f64,
        stop: Option<f64>,
    ) -> Result<()> {
        self.t = t;
        let until = t + h;
        if self.embedded {
            let end = self.scenario.settings.duration;
            // The road extends 1 m past `end`: a last step within the runner's "same
            // instant" of it is the step that lands there.
            if until > end + 1e-9 * end.abs().max(1.0) {
                return Err(Error::invalid(
                    "road.embedded",
                    format!(
                        "the scenario's own road is built to t = {end} s (the experiment's stop time{}); a step to {until} s is beyond it",
                        if stop.is_some() { "" } else { ", or simulation.duration without one" }
                    ),
                ));
            }
        }
        let u = self.commands(values);
        let n = self.x.len();
        let method = self.scenario.settings.method;
        let stepper = self
            .stepper
            .take()
            .unwrap_or_else(|| stepper_for(method, n));
        // A failed step leaves the state where it was (the master may only reset then).
        let x = self.x.clone();
        let (x, stepper, stats) = if self.embedded {
            let mut r = Runner::continue_with(&self.scenario.model, stepper, self.t, x, u, until)?;
            r.advance(until)?;
            let stats = r.stats();
            let (x, stepper) = r.into_parts();
            (x, stepper, stats)
        } else {
            let plant = self.road_inputs(values, derivs);
            let mut r = Runner::continue_with(&plant, stepper, self.t, x, u, until)?;
            r.advance(until)?;
            let stats = r.stats();
            let held = plant.road_at(until);
            for (&(h, dh), &(z, rate)) in self.road_vr.iter().zip(&held) {
                values[h] = z;
                values[dh] = rate;
            }
            let (x, stepper) = r.into_parts();
            (x, stepper, stats)
        };
        self.x = x;
        self.stepper = Some(stepper);
        self.stats.steps += stats.steps;
        self.stats.rejected_steps += stats.rejected_steps;
        self.stats.rhs_evals += stats.rhs_evals;
        self.stats.events += stats.events;
        self.t = until;
        self.y = None;
        Ok(())
    }
}
