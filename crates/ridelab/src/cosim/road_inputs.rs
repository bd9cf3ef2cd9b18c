//! The vehicle driven by road inputs from outside (a co-simulation master) instead of
//! its own road.
//!
//! Between communication points t_c and t_c + H the master's inputs are held, the height
//! consistently with the rate: with τ = t − t_c, height z_r and rate r given at t_c, and
//! the rate's derivative a (`fmi2SetRealInputDerivatives`, default 0),
//!
//!   ż_r(t) = r + a τ,   z_r(t) = z_r(t_c) + r τ + a τ²/2,
//!
//! or z_r(t) = z_r(t_c) + d τ when the master gives the height's own derivative d. A master
//! that gives heights only gets a zero-order hold of the height (error O(H)); with the
//! rate a first-order hold (O(H²)); with the rate's derivative a second-order hold. The
//! external loads (`[loads]`) are still the scenario's.

use crate::sim::{Channel, Plant};
use crate::vehicle::model::MAX_CORNERS;
use crate::vehicle::VehicleModel;

/// A [`VehicleModel`] whose road under each wheel is held from the inputs at `t_c`.
pub struct RoadInputs<'m> {
    pub model: &'m VehicleModel,
    /// The communication time the inputs were given at (s).
    pub t_c: f64,
    /// Per corner (corner order): road height (m) and rate (m/s) at `t_c`.
    pub road: [(f64, f64); MAX_CORNERS],
    /// Per corner: the height's derivative (m/s) if the master gave one, and the rate's
    /// derivative (m/s²; 0 if not given).
    pub slopes: [(Option<f64>, f64); MAX_CORNERS],
}

impl RoadInputs<'_> {
    /// Road height and rate under each wheel at t.
    pub fn road_at(&self, t: f64) -> [(f64, f64); MAX_CORNERS] {
        let tau = t - self.t_c;
        let mut r = self.road;
        for ((h, rate), (dh, a)) in r.iter_mut().zip(&self.slopes) {
            *h += match dh {
                Some(d) => d * tau,
                None => *rate * tau + 0.5 * a * tau * tau,
            };
            *rate += a * tau;
        }
        r
    }

    fn corners(&self) -> usize {
        self.model.vehicle.corners.len()
    }
}

impl Plant for RoadInputs<'_> {
    fn state_names(&self) -> &[String] {
        self.model.state_names()
    }
    fn command_names(&self) -> &[String] {
        self.model.command_names()
    }
    fn initial_state(&self) -> Vec<f64> {
        self.model.initial_state()
    }
    fn rhs(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let road = self.road_at(t);
        self.model
            .rhs_explicit(x, u, &road[..self.corners()], self.model.load_inputs(t), dx);
    }
    fn channels(&self) -> &[Channel] {
        self.model.channels()
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let road = self.road_at(t);
        self.model
            .outputs_explicit(x, u, &road[..self.corners()], self.model.load_inputs(t), y);
    }
    /// Only the load tables' knots: the held road is smooth within a step.
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        self.model.load_breakpoints(t0, t1)
    }
    fn n_events(&self) -> usize {
        self.model.n_events()
    }
    fn events(&self, t: f64, x: &[f64], u: &[f64], g: &mut [f64]) {
        let road = self.road_at(t);
        self.model
            .events_explicit(x, u, &road[..self.corners()], self.model.load_inputs(t), g);
    }
}
