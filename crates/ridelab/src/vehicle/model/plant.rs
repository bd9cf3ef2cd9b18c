//! `VehicleModel` as the `Plant` the Runner integrates.

use super::*;
use crate::sim::Plant;

impl Plant for VehicleModel {
    fn state_names(&self) -> &[String] {
        &self.state_names
    }
    fn command_names(&self) -> &[String] {
        &self.command_names
    }
    fn initial_state(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.lay.nx];
        for (i, c) in self.vehicle.corners.iter().enumerate() {
            if let Some(d) = &c.damper {
                let (off, n) = self.lay.elem[i];
                x[off..off + n].copy_from_slice(&d.initial_states()[..n]);
            }
        }
        x
    }
    fn rhs(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let mut ev = Eval::default();
        self.evaluate_at(t, x, u, &mut ev, Some(dx));
    }
    fn channels(&self) -> &[Channel] {
        &self.channels
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let mut road = [(0.0, 0.0); MAX_CORNERS];
        self.road_inputs(t, &mut road);
        self.outputs_explicit(
            x,
            u,
            &road[..self.vehicle.corners.len()],
            self.load_inputs(t),
            y,
        );
    }
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        let mut b = self.road.breakpoint_times(&self.wheels, t0, t1);
        for tab in [
            &self.loads.heave_force,
            &self.loads.pitch_moment,
            &self.loads.roll_moment,
        ]
        .into_iter()
        .flatten()
        {
            b.extend(tab.knots().iter().copied().filter(|&t| t > t0 && t < t1));
        }
        b.sort_by(f64::total_cmp);
        b.dedup();
        b
    }
    fn n_events(&self) -> usize {
        self.events.len()
    }
    fn events(&self, t: f64, x: &[f64], u: &[f64], g: &mut [f64]) {
        let mut ev = Eval::default();
        self.evaluate_at(t, x, u, &mut ev, None);
        for (k, &(i, lift)) in self.events.iter().enumerate() {
            g[k] = if lift {
                ev.corner[i].contact_unclipped
            } else {
                ev.corner[i].travel_vel
            };
        }
    }
}
