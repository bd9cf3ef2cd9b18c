//! `VehicleModel` as the `Plant` the Runner integrates.

use super::*;
use crate::sim::Plant;

/// Wheel crossings closer than this after the first form one instant (the Runner's
/// `same` tolerance).
fn jump_window(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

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
    /// The channels that are a state itself: the displacements q and velocities q̇ of
    /// the body coordinates (flat slots 0..nq and MAX_Q..MAX_Q + nq, which
    /// `outputs_explicit` copies from x), the element states, and each wheel's
    /// `<c>.wheel` / `<c>.wheel_vel` (its q and q̇, `evaluate`) except on a McPherson
    /// corner, whose wheel point moves on the arm.
    fn channel_state(&self, k: usize) -> Option<usize> {
        let nq = self.lay.nq;
        let j = match *self.outs.get(k)? {
            Out::State(j) => return Some(j),
            Out::Flat(j) => j,
        };
        if j < nq {
            return Some(j);
        }
        if (MAX_Q..MAX_Q + nq).contains(&j) {
            return Some(nq + j - MAX_Q);
        }
        if self.mcp.is_some() {
            return None;
        }
        (0..self.vehicle.corners.len()).find_map(|i| {
            let w = self.lay.wheel(i);
            if j == flat_corner(i, Cq::Wheel) {
                Some(w)
            } else if j == flat_corner(i, Cq::WheelVel) {
                Some(nq + w)
            } else {
                None
            }
        })
    }
    /// The instants at which some wheel crosses an abrupt edge. Crossings closer than
    /// the Runner's "same instant" (1e-9 s, relative above 1 s) form one instant, named by
    /// its first time: [`Plant::apply_jump`] at that time applies all of them, once.
    fn jumps(&self, t0: f64, t1: f64) -> Vec<f64> {
        let mut out: Vec<f64> = Vec::new();
        for (t, _, _) in self.road.jump_times(&self.wheels, t0, t1) {
            match out.last() {
                Some(&first) if t - first <= jump_window(first) => {}
                _ => out.push(t),
            }
        }
        out
    }
    /// An abrupt road edge of height Δh under a tyre with damping c_t: the road rate is
    /// Δh·δ(t − t_e), so the tyre damper's force c_t ż_r is an impulse c_t Δh on the
    /// unsprung mass, whose velocity jumps by c_t Δh / m_u (momentum over the instant; the
    /// body, the spring and every other force are finite and do not change then). The
    /// tyre spring's step k_t Δh is an ordinary jump of the force, not of the state. With
    /// lift-off the contact force is max(0, …): in the Dirac limit an upward edge pushes
    /// (c_t Δh, in contact or not) and a downward edge cannot pull (no impulse). The
    /// McPherson corner takes none (its wheel moves on the arm; not modelled).
    fn apply_jump(&self, t: f64, x: &mut [f64]) {
        if self.mcp.is_some() {
            return;
        }
        let window = jump_window(t);
        for (tj, k, dh) in self
            .road
            .jump_times(&self.wheels, t.next_down(), t + 2.0 * window)
        {
            if tj < t || tj - t > window {
                continue;
            }
            let c = &self.vehicle.corners[k];
            let dh = if c.tire.lift_off { dh.max(0.0) } else { dh };
            if c.tire.damping == 0.0 || dh == 0.0 {
                continue;
            }
            let q = self.lay.wheel(k);
            x[self.lay.nq + q] += c.tire.damping * dh / c.unsprung_mass;
        }
    }
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        let mut b = self.road.breakpoint_times(&self.wheels, t0, t1);
        b.extend(self.load_breakpoints(t0, t1));
        b.sort_by(f64::total_cmp);
        b.dedup();
        b
    }
    fn n_events(&self) -> usize {
        self.events.len()
    }
    fn events(&self, t: f64, x: &[f64], u: &[f64], g: &mut [f64]) {
        let mut road = [(0.0, 0.0); MAX_CORNERS];
        self.road_inputs(t, &mut road);
        self.events_explicit(
            x,
            u,
            &road[..self.vehicle.corners.len()],
            self.load_inputs(t),
            g,
        );
    }
}
