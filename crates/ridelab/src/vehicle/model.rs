//! The vehicle as a Plant: equations of motion, outputs, breakpoints and events.
//!
//! Equations (docs/models.md §2), all displacements from static equilibrium:
//! z_c,i = z + x_i θ + y_i φ, Δ_i = z_c,i − z_u,i, F_i = spring + damper + actuator + bar
//! (force on the body, up positive), F_t,i = k_t (z_r,i − z_u,i) + c_t (ż_r,i − ż_u,i)
//! (dynamic tyre force, compression positive; with lift-off F_t,i = max(0, W_i + F_t,i) − W_i);
//! m_s z̈ = Σ F_i + F_seat + F_z(t), I_yy θ̈ = Σ x_i F_i + x_s F_seat + M_θ(t),
//! I_xx φ̈ = Σ y_i F_i + y_s F_seat + M_φ(t), m_u,i z̈_u,i = −F_i + F_t,i.

use super::layout::Layout;
use super::statics::static_tire_loads;
use super::{Loads, McPherson, Vehicle};
use crate::element::{CommandUnit, ElementInput};
use crate::error::{Error, Result};
use crate::road::{Road, Side};
use crate::sim::Channel;
use flat::{flat_a, flat_corner, flat_q, flat_v, Cq, Out, FLAT, N_CQ};

mod channels;
mod flat;
mod mcpherson_eval;
mod plant;

/// Corners a model may have (the full car).
pub const MAX_CORNERS: usize = 4;
const MAX_Q: usize = 8;

/// Per-corner quantities at one instant (all SI, signs as in the module docs).
#[derive(Debug, Clone, Copy, Default)]
pub struct CornerEval {
    pub road: f64,
    pub road_rate: f64,
    pub body: f64,
    pub body_vel: f64,
    pub wheel: f64,
    pub wheel_vel: f64,
    pub travel: f64,
    pub travel_vel: f64,
    pub spring: f64,
    pub damper: f64,
    pub actuator: f64,
    pub bar: f64,
    /// Dynamic tyre force (N, compression positive, static load removed).
    pub tire: f64,
    /// Contact force before clipping, W + F_dyn (N); its zero is the lift-off event.
    pub contact_unclipped: f64,
    pub command: f64,
    /// McPherson corners: camber change (rad), strut length (m), track change (m) and
    /// the strut force (N, pushing body and arm apart).
    pub camber: f64,
    pub strut_length: f64,
    pub track_change: f64,
    pub strut_force: f64,
}

/// All quantities at one instant.
#[derive(Debug, Clone, Copy, Default)]
pub struct Eval {
    pub corner: [CornerEval; MAX_CORNERS],
    /// Generalised accelerations q̈.
    pub acc: [f64; MAX_Q],
    pub seat_force: f64,
}

/// A vehicle on a road with external loads: the Plant that the Runner integrates.
#[derive(Debug, Clone)]
pub struct VehicleModel {
    pub vehicle: Vehicle,
    pub road: Road,
    pub loads: Loads,
    lay: Layout,
    static_loads: Vec<f64>,
    /// Distance each wheel runs behind the front axle (m), and its track.
    wheels: Vec<(f64, Side)>,
    /// Command index per corner.
    cmd: Vec<Option<usize>>,
    /// `<corner>.command` for every commanded corner, in command order.
    command_names: Vec<String>,
    state_names: Vec<String>,
    channels: Vec<Channel>,
    outs: Vec<Out>,
    /// Event sources: (corner, is_lift_off) — lift-off contact force or damper switch.
    events: Vec<(usize, bool)>,
    /// 1/mass or 1/inertia per generalised coordinate.
    inv_m: [f64; MAX_Q],
    /// McPherson quarter car: geometry, static strut force F_s0 (N) and length s0 (m).
    mcp: Option<(McPherson, f64, f64)>,
}

impl VehicleModel {
    /// Assembles the model: layout, static loads, channels. Errors if a value is invalid
    /// (`Vehicle::validate`: a negative mass, a NaN stiffness, …) or the vehicle is
    /// inconsistent (e.g. more than one commanded element at a corner).
    pub fn new(vehicle: Vehicle, road: Road, loads: Loads) -> Result<Self> {
        vehicle.validate()?;
        if vehicle.corners.is_empty() || vehicle.corners.len() > MAX_CORNERS {
            return Err(Error::invalid(
                "vehicle.corners",
                format!(
                    "a model has 1 to {MAX_CORNERS} corners, got {}",
                    vehicle.corners.len()
                ),
            ));
        }
        let lay = Layout::new(&vehicle);
        let mcp = match vehicle.corners.iter().position(|c| c.mcpherson.is_some()) {
            None => None,
            Some(i) => {
                let c = &vehicle.corners[i];
                let at = format!("vehicle.corners.{}.mcpherson", c.id);
                if vehicle.topology != super::Topology::Quarter {
                    return Err(Error::invalid(at, "McPherson kinematics are available on the quarter car (topology = \"quarter\")"));
                }
                if c.actuator.is_some() {
                    return Err(Error::invalid(
                        at,
                        "a McPherson corner takes no actuator yet",
                    ));
                }
                let g = c.mcpherson.unwrap_or(McPherson {
                    alpha: 0.0,
                    l12: 1.0,
                    l23: 1.0,
                    l24: 1.0,
                });
                // Equilibrium at θ = 0: F_s0 s'(0) = −m_s g L24 (the strut carries the body).
                let fs0 = -vehicle.body.mass * vehicle.gravity * g.l24 / g.ds(0.0);
                Some((g, fs0, g.s(0.0)))
            }
        };
        let static_loads = if mcp.is_some() {
            vec![(vehicle.body.mass + vehicle.corners[0].unsprung_mass) * vehicle.gravity]
        } else {
            static_tire_loads(&vehicle, &lay)?
        };
        for (c, w) in vehicle.corners.iter().zip(&static_loads) {
            if c.tire.lift_off && *w <= 0.0 {
                return Err(Error::invalid(
                    format!("vehicle.corners.{}.tire.lift_off", c.id),
                    format!(
                        "the static tyre load is {w} N (must be > 0 for lift-off to be meaningful)"
                    ),
                ));
            }
        }
        let x_front = vehicle
            .corners
            .iter()
            .map(|c| c.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let wheels = vehicle
            .corners
            .iter()
            .map(|c| (x_front - c.x, c.side()))
            .collect();
        let mut cmd = Vec::new();
        let mut command_names = Vec::new();
        for c in &vehicle.corners {
            let damper_cmd = c.damper.as_ref().and_then(|d| d.command_unit()).is_some();
            if damper_cmd && c.actuator.is_some() {
                return Err(Error::invalid(
                    format!("vehicle.corners.{}", c.id),
                    "a corner takes one command: either a commanded damper or an actuator, not both",
                ));
            }
            if damper_cmd || c.actuator.is_some() {
                cmd.push(Some(command_names.len()));
                command_names.push(format!("{}.command", c.id));
            } else {
                cmd.push(None);
            }
        }
        let mut inv_m = [0.0; MAX_Q];
        inv_m[0] = 1.0 / vehicle.body.mass;
        if let Some(p) = lay.pitch {
            inv_m[p] = 1.0 / vehicle.body.pitch_inertia;
        }
        if let Some(r) = lay.roll {
            inv_m[r] = 1.0 / vehicle.body.roll_inertia;
        }
        if let (Some(s), Some(j)) = (&vehicle.seat, lay.seat) {
            inv_m[j] = 1.0 / s.mass;
        }
        for (i, c) in vehicle.corners.iter().enumerate() {
            inv_m[lay.wheel(i)] = 1.0 / c.unsprung_mass;
        }
        let mut m = Self {
            vehicle,
            road,
            loads,
            lay,
            static_loads,
            wheels,
            cmd,
            command_names,
            state_names: Vec::new(),
            channels: Vec::new(),
            outs: Vec::new(),
            events: Vec::new(),
            inv_m,
            mcp,
        };
        m.build_names();
        Ok(m)
    }

    /// Static tyre loads (N) per corner, in corner order.
    pub fn static_tire_loads(&self) -> &[f64] {
        &self.static_loads
    }

    /// Number of generalised coordinates.
    pub fn n_dof(&self) -> usize {
        self.lay.nq
    }

    /// Command index of each corner, if commanded.
    pub fn command_index(&self) -> &[Option<usize>] {
        &self.cmd
    }

    /// Road height (m) and rate (m/s) under each wheel at time t, in corner order.
    pub fn road_at(&self, t: f64) -> Vec<(f64, f64)> {
        let mut r = [(0.0, 0.0); MAX_CORNERS];
        self.road_inputs(t, &mut r);
        r[..self.vehicle.corners.len()].to_vec()
    }

    /// Road height and rate under each wheel at time t (corner order; entries past the
    /// vehicle's corners are left as they are). Allocates nothing.
    pub fn road_inputs(&self, t: f64, out: &mut [(f64, f64); MAX_CORNERS]) {
        let s = self.road.motion.distance(t);
        let v = self.road.motion.speed(t);
        for (k, (lag, side)) in self.wheels.iter().enumerate() {
            let p = match side {
                Side::Left => &self.road.left,
                Side::Right => &self.road.right,
            };
            let (h, dh) = p.height_slope(s - lag);
            out[k] = (h, v * dh);
        }
    }

    /// The external loads at time t: heave force (N), pitch moment and roll moment (N·m)
    /// from `[loads]` (zero where none is given).
    pub fn load_inputs(&self, t: f64) -> [f64; 3] {
        let f = |tab: &Option<crate::TimeTable>| tab.as_ref().map_or(0.0, |x| x.value(t));
        [
            f(&self.loads.heave_force),
            f(&self.loads.pitch_moment),
            f(&self.loads.roll_moment),
        ]
    }

    /// Evaluates every force and acceleration for explicit road and load inputs; writes
    /// ẋ into `dx` if given. This is the model; `rhs` and `outputs` only supply inputs.
    pub fn evaluate(
        &self,
        x: &[f64],
        u: &[f64],
        road: &[(f64, f64)],
        loads: [f64; 3],
        ev: &mut Eval,
        dx: Option<&mut [f64]>,
    ) {
        if let Some((g, fs0, s0)) = &self.mcp {
            self.evaluate_mcpherson(g, *fs0, *s0, x, u, road, loads, ev, dx);
            return;
        }
        let lay = &self.lay;
        let nq = lay.nq;
        let (q, v) = (&x[..nq], &x[nq..2 * nq]);
        let pitch = lay.pitch.map_or(0.0, |j| q[j]);
        let roll = lay.roll.map_or(0.0, |j| q[j]);
        let pitch_v = lay.pitch.map_or(0.0, |j| v[j]);
        let roll_v = lay.roll.map_or(0.0, |j| v[j]);
        let mut gen = [0.0; MAX_Q];
        gen[0] = loads[0];
        if let Some(j) = lay.pitch {
            gen[j] = loads[1];
        }
        if let Some(j) = lay.roll {
            gen[j] = loads[2];
        }
        let nc = self.vehicle.corners.len();
        for (i, c) in self.vehicle.corners.iter().enumerate() {
            let e = &mut ev.corner[i];
            let w = lay.wheel(i);
            [e.body, e.body_vel, e.wheel, e.wheel_vel] =
                corner_points(c, q, v, w, [pitch, roll, pitch_v, roll_v]);
            e.travel = e.body - e.wheel;
            e.travel_vel = e.body_vel - e.wheel_vel;
            e.road = road[i].0;
            e.road_rate = road[i].1;
            e.command = self.cmd[i].map_or(0.0, |k| u[k]);
            e.spring = c.spring.map_or(0.0, |s| s.force(e.travel));
            let (off, n) = lay.elem[i];
            let input = ElementInput {
                travel: e.travel,
                travel_vel: e.travel_vel,
                command: e.command,
            };
            e.damper = c
                .damper
                .as_ref()
                .map_or(0.0, |d| d.force(&input, &x[off..off + n]));
            e.actuator = match (c.actuator, lay.act[i]) {
                (Some(_), Some(k)) => x[k],
                (Some(a), None) => a.force(e.command),
                (None, _) => 0.0,
            };
            e.bar = 0.0;
            let dyn_tire = c.tire.stiffness * (e.road - e.wheel)
                + c.tire.damping * (e.road_rate - e.wheel_vel);
            e.contact_unclipped = self.static_loads[i] + dyn_tire;
            e.tire = if c.tire.lift_off && e.contact_unclipped < 0.0 {
                -self.static_loads[i]
            } else {
                dyn_tire
            };
        }
        for bar in &self.vehicle.anti_roll_bars {
            let f = -bar.stiffness * (ev.corner[bar.left].travel - ev.corner[bar.right].travel);
            ev.corner[bar.left].bar += f;
            ev.corner[bar.right].bar -= f;
        }
        for (i, c) in self.vehicle.corners.iter().enumerate() {
            let e = &ev.corner[i];
            let f = e.spring + e.damper + e.actuator + e.bar;
            gen[0] += f;
            if let Some(j) = lay.pitch {
                gen[j] += c.x * f;
            }
            if let Some(j) = lay.roll {
                gen[j] += c.y * f;
            }
            gen[lay.wheel(i)] += -f + e.tire;
        }
        ev.seat_force = 0.0;
        if let (Some(s), Some(js)) = (&self.vehicle.seat, lay.seat) {
            let zb = q[0] + s.x * pitch + s.y * roll;
            let vb = v[0] + s.x * pitch_v + s.y * roll_v;
            // Force on the seat mass, up positive; the body receives its opposite.
            let fs = -s.stiffness * (q[js] - zb) - s.damping * (v[js] - vb);
            ev.seat_force = fs;
            gen[js] += fs;
            gen[0] -= fs;
            if let Some(j) = lay.pitch {
                gen[j] -= s.x * fs;
            }
            if let Some(j) = lay.roll {
                gen[j] -= s.y * fs;
            }
        }
        for ((a, g), im) in ev.acc.iter_mut().zip(&gen).zip(&self.inv_m).take(nq) {
            *a = g * im;
        }
        if let Some(dx) = dx {
            dx[..nq].copy_from_slice(v);
            dx[nq..2 * nq].copy_from_slice(&ev.acc[..nq]);
            for (i, c) in self.vehicle.corners.iter().enumerate().take(nc) {
                if let (Some(a), Some(k)) = (c.actuator, lay.act[i]) {
                    dx[k] = a.force_rate(x[k], ev.corner[i].command);
                }
                if let Some(d) = &c.damper {
                    let (off, n) = lay.elem[i];
                    if n > 0 {
                        let e = &ev.corner[i];
                        let input = ElementInput {
                            travel: e.travel,
                            travel_vel: e.travel_vel,
                            command: e.command,
                        };
                        d.state_rates(&input, &x[off..off + n], &mut dx[off..off + n]);
                    }
                }
            }
        }
    }

    /// Suspension travel Δ = z_c − z_u (m) and its rate Δ̇ (m/s) of corner `i` at state
    /// `x`, the bits `evaluate` gives them, without evaluating anything else (what a T-S
    /// premise reads at every right-hand side). `None` on a McPherson corner, whose
    /// wheel point moves on the arm, and for an unknown corner.
    pub fn travel_at(&self, i: usize, x: &[f64]) -> Option<(f64, f64)> {
        if self.mcp.is_some() {
            return None;
        }
        let c = self.vehicle.corners.get(i)?;
        let lay = &self.lay;
        let nq = lay.nq;
        let (q, v) = (&x[..nq], &x[nq..2 * nq]);
        let at = |j: Option<usize>, s: &[f64]| j.map_or(0.0, |j| s[j]);
        let angles = [
            at(lay.pitch, q),
            at(lay.roll, q),
            at(lay.pitch, v),
            at(lay.roll, v),
        ];
        let [body, body_vel, wheel, wheel_vel] = corner_points(c, q, v, lay.wheel(i), angles);
        Some((body - wheel, body_vel - wheel_vel))
    }

    /// `evaluate` with the road and loads at time t (what integration sees).
    fn evaluate_at(&self, t: f64, x: &[f64], u: &[f64], ev: &mut Eval, dx: Option<&mut [f64]>) {
        let mut road = [(0.0, 0.0); MAX_CORNERS];
        self.road_inputs(t, &mut road);
        self.evaluate(
            x,
            u,
            &road[..self.vehicle.corners.len()],
            self.load_inputs(t),
            ev,
            dx,
        );
    }

    /// ẋ for explicit inputs (used by linearisation): `road` per corner (height, rate).
    pub fn rhs_explicit(
        &self,
        x: &[f64],
        u: &[f64],
        road: &[(f64, f64)],
        loads: [f64; 3],
        dx: &mut [f64],
    ) {
        let mut ev = Eval::default();
        self.evaluate(x, u, road, loads, &mut ev, Some(dx));
    }

    /// Event function values (`Plant::events`) for explicit road and load inputs.
    pub fn events_explicit(
        &self,
        x: &[f64],
        u: &[f64],
        road: &[(f64, f64)],
        loads: [f64; 3],
        g: &mut [f64],
    ) {
        let mut ev = Eval::default();
        self.evaluate(x, u, road, loads, &mut ev, None);
        for (k, &(i, lift)) in self.events.iter().enumerate() {
            g[k] = if lift {
                ev.corner[i].contact_unclipped
            } else {
                ev.corner[i].travel_vel
            };
        }
    }

    /// Breakpoints of the load tables in (t0, t1) (their knots), sorted.
    pub fn load_breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        let mut b = Vec::new();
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

    /// Channel values for explicit inputs.
    pub fn outputs_explicit(
        &self,
        x: &[f64],
        u: &[f64],
        road: &[(f64, f64)],
        loads: [f64; 3],
        y: &mut [f64],
    ) {
        let mut ev = Eval::default();
        self.evaluate(x, u, road, loads, &mut ev, None);
        let lay = &self.lay;
        let nq = lay.nq;
        let mut f = [0.0; FLAT];
        f[..nq].copy_from_slice(&x[..nq]);
        f[MAX_Q..MAX_Q + nq].copy_from_slice(&x[nq..2 * nq]);
        f[2 * MAX_Q..2 * MAX_Q + nq].copy_from_slice(&ev.acc[..nq]);
        for (i, c) in self.vehicle.corners.iter().enumerate() {
            let e = &ev.corner[i];
            let mut body_acc = ev.acc[0];
            if let Some(j) = lay.pitch {
                body_acc += c.x * ev.acc[j];
            }
            if let Some(j) = lay.roll {
                body_acc += c.y * ev.acc[j];
            }
            let base = flat_corner(i, Cq::Road);
            f[base..base + N_CQ].copy_from_slice(&[
                e.road,
                e.road_rate,
                e.wheel,
                e.wheel_vel,
                e.body,
                e.body_vel,
                body_acc,
                e.travel,
                e.travel_vel,
                e.spring,
                e.damper,
                e.tire,
                e.command,
                e.actuator,
                e.actuator * e.travel_vel,
                e.bar,
                e.camber,
                e.strut_length,
                e.track_change,
                e.strut_force,
            ]);
        }
        for (yk, o) in y.iter_mut().zip(&self.outs) {
            *yk = match *o {
                Out::Flat(j) => f[j],
                Out::State(j) => x[j],
            };
        }
    }

    /// Distance behind the front axle and track of each wheel.
    pub fn wheel_positions(&self) -> &[(f64, Side)] {
        &self.wheels
    }
}

/// Corner `c`'s body point and wheel, displacement and velocity, from the generalised
/// coordinates q, q̇ (wheel coordinate `w`) and the body's `[θ, φ, θ̇, φ̇]`:
/// z_c = z + x_c θ + y_c φ (small angles), ż_c likewise, z_u = q_w (docs/models.md §2).
fn corner_points(
    c: &super::Corner,
    q: &[f64],
    v: &[f64],
    w: usize,
    [pitch, roll, pitch_v, roll_v]: [f64; 4],
) -> [f64; 4] {
    [
        q[0] + c.x * pitch + c.y * roll,
        v[0] + c.x * pitch_v + c.y * roll_v,
        q[w],
        v[w],
    ]
}
