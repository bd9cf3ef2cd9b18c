//! A vehicle's T-S model as a `Plant`: the T-S states (absolute, as the simulator names
//! them), commands, road and breakpoints of the vehicle, with
//! ẋ = Σ_i h_i(θ) (A_i (x − x*) + B_i (u − u*) + E_i w), so that the Runner drives it
//! with the same road and controllers as the nonlinear vehicle and the two recordings
//! compare sample by sample, by name.

use super::VehicleTs;
use crate::fuzzy::takagi_sugeno::{TsModel, TsSystem, MAX_PREMISES};
use crate::fuzzy::ts_blend::VertexBlend;
use crate::sim::{Channel, Plant};
use crate::ts::from_vehicle::MAX_STATES;
use crate::vehicle::model::MAX_CORNERS;

pub struct TsPlant<'a> {
    model: &'a VehicleTs,
    system: &'a TsSystem,
    /// Σ h_i [A_i | B_i | E_i] as a sparse multilinear polynomial (`fuzzy::ts_blend`).
    blend: VertexBlend,
    states: Vec<String>,
    /// x* over the T-S states.
    x_star: Vec<f64>,
    channels: Vec<Channel>,
    /// State index of each `<q>_vel` whose derivative is recorded as `<q>_acc`.
    acc: Vec<usize>,
    /// The linear outputs recorded (`VehicleTs::linear_outputs`): y = y* + c x̃ + f w.
    linear: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

impl<'a> TsPlant<'a> {
    /// The T-S model `system` (built from `model`) as a plant. Its channels are the T-S
    /// states, `<q>_acc` for every state `<q>_vel` (as the vehicle names
    /// `body.heave_acc`), the vehicle's channels that are linear outputs of the model
    /// (e.g. `front.travel`, `front.tire_force`), then `premise.<name>` for every premise.
    pub fn new(model: &'a VehicleTs, system: &'a TsSystem) -> Self {
        let states = model.states();
        let mut channels: Vec<Channel> = states
            .iter()
            .map(|s| Channel::new(s.clone(), "", "state"))
            .collect();
        let mut acc = Vec::new();
        for (k, s) in states.iter().enumerate() {
            if let Some(q) = s.strip_suffix("_vel") {
                channels.push(Channel::new(
                    format!("{q}_acc"),
                    "",
                    "derivative of a state",
                ));
                acc.push(k);
            }
        }
        let mut linear = Vec::new();
        for (name, row, base) in model.linear_outputs() {
            if channels.iter().any(|c| c.name == name) {
                continue;
            }
            channels.push(Channel::new(name, "", "linear output of the T-S model"));
            linear.push((base, row.x.clone(), row.w.clone()));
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
            blend: VertexBlend::of_system(system),
            x_star: model.state_operating_point(),
            states,
            channels,
            acc,
            linear,
        }
    }

    /// The road inputs (heights, then rates where the tyres are damped) at t into `w`;
    /// returns how many.
    fn disturbance(&self, t: f64, w: &mut [f64; 2 * MAX_CORNERS]) -> usize {
        let mut road = [(0.0, 0.0); MAX_CORNERS];
        self.model.vehicle().road_inputs(t, &mut road);
        let nc = self.model.vehicle().vehicle.corners.len();
        for (k, r) in road[..nc].iter().enumerate() {
            w[k] = r.0;
            if self.model.has_road_rate() {
                w[nc + k] = r.1;
            }
        }
        if self.model.has_road_rate() {
            2 * nc
        } else {
            nc
        }
    }

    /// x̃ = x − x* into `xt`.
    fn offsets_into(&self, x: &[f64], xt: &mut [f64]) {
        for ((o, a), b) in xt.iter_mut().zip(x).zip(&self.x_star) {
            *o = a - b;
        }
    }

    fn offsets(&self, x: &[f64]) -> Vec<f64> {
        x.iter().zip(&self.x_star).map(|(a, b)| a - b).collect()
    }
}

impl Plant for TsPlant<'_> {
    fn state_names(&self) -> &[String] {
        &self.states
    }
    fn command_names(&self) -> &[String] {
        self.model.vehicle().command_names()
    }
    fn initial_state(&self) -> Vec<f64> {
        let x0 = self.model.vehicle().initial_state();
        self.model.state_indices().iter().map(|&k| x0[k]).collect()
    }
    /// ẋ = Σ h_i(θ) (A_i x̃ + B_i ũ + E_i w), in stack buffers (no allocation: the
    /// vehicle's T-S model has at most `MAX_STATES` states, and one command per corner).
    fn rhs(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let (_, us) = self.model.operating_point();
        let (mut xt, mut ut) = ([0.0; MAX_STATES], [0.0; MAX_CORNERS]);
        let (xt, ut) = (&mut xt[..x.len()], &mut ut[..u.len()]);
        self.offsets_into(x, xt);
        for ((o, a), b) in ut.iter_mut().zip(u).zip(us) {
            *o = a - b;
        }
        let mut theta = [0.0; MAX_PREMISES];
        let theta = &mut theta[..self.system.premises.len()];
        self.model.premise_values_into(xt, ut, theta);
        let mut w = [0.0; 2 * MAX_CORNERS];
        let nw = self.disturbance(t, &mut w);
        self.blend.apply(theta, &[xt, ut, &w[..nw]], dx);
    }
    fn channels(&self) -> &[Channel] {
        &self.channels
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let n = x.len();
        y[..n].copy_from_slice(x);
        let mut dx = [0.0; MAX_STATES];
        let dx = &mut dx[..n];
        self.rhs(t, x, u, dx);
        for (j, &k) in self.acc.iter().enumerate() {
            y[n + j] = dx[k];
        }
        let mut m = n + self.acc.len();
        let mut xt = [0.0; MAX_STATES];
        let xt = &mut xt[..n];
        self.offsets_into(x, xt);
        let mut w = [0.0; 2 * MAX_CORNERS];
        let nw = self.disturbance(t, &mut w);
        let w = &w[..nw];
        for (base, c, f) in &self.linear {
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
            y[m] = base + dot(c, xt) + dot(f, w);
            m += 1;
        }
        let np = self.system.premises.len();
        self.model.premise_values_into(xt, &[], &mut y[m..m + np]);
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
        let mut full = self.model.vehicle_state(&self.offsets(x));
        self.model.vehicle().apply_jump(t, &mut full);
        for (v, &k) in x.iter_mut().zip(self.model.state_indices()) {
            *v = full[k];
        }
    }
}
