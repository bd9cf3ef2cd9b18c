//! A vehicle's T-S model as a `Plant`: the same states (absolute, as the simulator names
//! them), commands, road and breakpoints as the vehicle, with
//! ẋ = Σ_i h_i(θ) (A_i (x − x*) + B_i (u − u*) + E_i w), so that the Runner drives it
//! with the same road and controllers as the nonlinear vehicle and the two recordings
//! compare sample by sample.

use super::VehicleTs;
use crate::fuzzy::takagi_sugeno::{TsModel, TsSystem};
use crate::sim::{Channel, Plant};

pub struct TsPlant<'a> {
    model: &'a VehicleTs,
    system: &'a TsSystem,
    channels: Vec<Channel>,
    /// State index of each `<q>_vel` whose derivative is recorded as `<q>_acc`.
    acc: Vec<usize>,
}

impl<'a> TsPlant<'a> {
    /// The T-S model `system` (built from `model`) as a plant. Its channels are the
    /// vehicle's states, `<q>_acc` for every state `<q>_vel` (as the vehicle names
    /// `body.heave_acc`), then `premise.<name>` for every premise.
    pub fn new(model: &'a VehicleTs, system: &'a TsSystem) -> Self {
        let v = model.vehicle();
        let mut channels: Vec<Channel> = v
            .state_names()
            .iter()
            .map(|s| Channel::new(s.clone(), "", "state"))
            .collect();
        let mut acc = Vec::new();
        for (k, s) in v.state_names().iter().enumerate() {
            if let Some(q) = s.strip_suffix("_vel") {
                channels.push(Channel::new(
                    format!("{q}_acc"),
                    "",
                    "derivative of a state",
                ));
                acc.push(k);
            }
        }
        channels.extend(
            system
                .premises
                .iter()
                .map(|p| Channel::new(format!("premise.{}", p.name), "", "premise variable")),
        );
        Self {
            model,
            system,
            channels,
            acc,
        }
    }

    /// The road inputs (heights, then rates where the tyres are damped) at t.
    fn disturbance(&self, t: f64) -> Vec<f64> {
        let road = self.model.vehicle().road_at(t);
        let mut w: Vec<f64> = road.iter().map(|r| r.0).collect();
        if self.model.has_road_rate() {
            w.extend(road.iter().map(|r| r.1));
        }
        w
    }
}

impl Plant for TsPlant<'_> {
    fn state_names(&self) -> &[String] {
        self.model.vehicle().state_names()
    }
    fn command_names(&self) -> &[String] {
        self.model.vehicle().command_names()
    }
    fn initial_state(&self) -> Vec<f64> {
        self.model.vehicle().initial_state()
    }
    fn rhs(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let (xs, us) = self.model.operating_point();
        let xt: Vec<f64> = x.iter().zip(xs).map(|(a, b)| a - b).collect();
        let ut: Vec<f64> = u.iter().zip(us).map(|(a, b)| a - b).collect();
        let theta = self.model.premise_values(&xt, &ut);
        let f = self.system.rhs(&theta, &xt, &ut, &self.disturbance(t));
        dx.copy_from_slice(&f);
    }
    fn channels(&self) -> &[Channel] {
        &self.channels
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let n = x.len();
        y[..n].copy_from_slice(x);
        let mut dx = vec![0.0; n];
        self.rhs(t, x, u, &mut dx);
        for (j, &k) in self.acc.iter().enumerate() {
            y[n + j] = dx[k];
        }
        let m = n + self.acc.len();
        let theta = self.model.premises_at(x);
        y[m..m + theta.len()].copy_from_slice(&theta);
    }
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        self.model.vehicle().breakpoints(t0, t1)
    }
    /// The vehicle's abrupt edges: the T-S model's road-rate column E carries the same
    /// c_t/m_u as the vehicle, so the same impulse is its Dirac response.
    fn jumps(&self, t0: f64, t1: f64) -> Vec<f64> {
        self.model.vehicle().jumps(t0, t1)
    }
    fn apply_jump(&self, t: f64, x: &mut [f64]) {
        self.model.vehicle().apply_jump(t, x);
    }
}
