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
    fn jumps(&self, t0: f64, t1: f64) -> Vec<f64> {
        let mut j: Vec<f64> = self
            .road
            .jump_times(&self.wheels, t0, t1)
            .into_iter()
            .map(|j| j.0)
            .collect();
        j.dedup();
        j
    }
    /// An abrupt road edge of height Δh under a tyre with damping c_t: the road rate is
    /// Δh·δ(t − t_e), so the tyre damper's force c_t ż_r is an impulse c_t Δh on the
    /// unsprung mass, whose velocity jumps by c_t Δh / m_u (momentum over the instant; the
    /// body, the spring and every other force are finite and do not change then). The
    /// tyre spring's step k_t Δh is an ordinary jump of the force, not of the state. A
    /// tyre that has lifted off (contact force ≤ 0 just before) takes no impulse. The
    /// McPherson corner takes none (its wheel moves on the arm; not modelled).
    fn apply_jump(&self, t: f64, x: &mut [f64]) {
        if self.mcp.is_some() {
            return;
        }
        let tol = 1e-9 * t.abs().max(1.0);
        for (_, k, dh) in self.road.jump_times(&self.wheels, t - tol, t + tol) {
            let c = &self.vehicle.corners[k];
            if c.tire.damping == 0.0 {
                continue;
            }
            let q = self.lay.wheel(k);
            let (lag, side) = self.wheels[k];
            let before = self.road.input(t.next_down(), lag, side).0;
            let contact = self.static_loads[k] + c.tire.stiffness * (before - x[q]);
            if c.tire.lift_off && contact <= 0.0 {
                continue;
            }
            x[self.lay.nq + q] += c.tire.damping * dh / c.unsprung_mass;
        }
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
