//! The McPherson quarter car's equations of motion (vehicle/mcpherson.rs gives the
//! kinematics), as a second evaluation path of the same `VehicleModel`.

use super::*;

impl VehicleModel {
    /// The planar McPherson quarter car (vehicle/mcpherson.rs), q = (z, θ): Lagrange's
    /// equations with T = ½ m_s ż² + ½ m_u |Ṗ4|², the wheel point on the arm
    /// (z_u = z + L24 sin θ, lateral L24 cos θ), gravity, the strut force F_s along the
    /// strut (virtual work F_s δs, s = s(θ)) and the tyre's vertical contact force:
    /// (m_s + m_u) z̈ + m_u L24 (cos θ θ̈ − sin θ θ̇²) = −(m_s + m_u) g + F_c + F_z(t),
    /// m_u L24 cos θ z̈ + m_u L24² θ̈ = −m_u g L24 cos θ + F_s s'(θ) + F_c L24 cos θ,
    /// F_s = F_s0 − k (s − s0) + damper(s − s0, ṡ), F_c = W + k_t (z_r − z_u) + c_t (ż_r − ż_u).
    /// Displacements are from static equilibrium (θ = 0, where F_s0 s'(0) = −m_s g L24).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn evaluate_mcpherson(
        &self,
        g: &McPherson,
        fs0: f64,
        s0: f64,
        x: &[f64],
        u: &[f64],
        road: &[(f64, f64)],
        loads: [f64; 3],
        ev: &mut Eval,
        dx: Option<&mut [f64]>,
    ) {
        let c = &self.vehicle.corners[0];
        let (ms, mu, grav) = (
            self.vehicle.body.mass,
            c.unsprung_mass,
            self.vehicle.gravity,
        );
        let (z, th, zd, thd) = (x[0], x[1], x[2], x[3]);
        let (sn, cs) = th.sin_cos();
        let l = g.l24;
        let e = &mut ev.corner[0];
        e.body = z;
        e.body_vel = zd;
        e.wheel = z + l * sn;
        e.wheel_vel = zd + l * cs * thd;
        e.travel = e.body - e.wheel;
        e.travel_vel = e.body_vel - e.wheel_vel;
        e.road = road[0].0;
        e.road_rate = road[0].1;
        e.command = self.cmd[0].map_or(0.0, |k| u[k]);
        let s = g.s(th);
        let ds = g.ds(th);
        let sd = ds * thd;
        let (off, n) = self.lay.elem[0];
        let input = ElementInput {
            travel: s - s0,
            travel_vel: sd,
            command: e.command,
        };
        e.spring = c.spring.map_or(0.0, |sp| sp.force(s - s0));
        e.damper = c
            .damper
            .as_ref()
            .map_or(0.0, |d| d.force(&input, &x[off..off + n]));
        e.actuator = 0.0;
        e.bar = 0.0;
        e.strut_force = fs0 + e.spring + e.damper;
        e.strut_length = s;
        e.camber = g.camber(th);
        e.track_change = g.track_change(th);
        let w = self.static_loads[0];
        let dyn_tire =
            c.tire.stiffness * (e.road - e.wheel) + c.tire.damping * (e.road_rate - e.wheel_vel);
        e.contact_unclipped = w + dyn_tire;
        let contact = if c.tire.lift_off {
            e.contact_unclipped.max(0.0)
        } else {
            e.contact_unclipped
        };
        e.tire = contact - w;
        let qz = -(ms + mu) * grav + contact + loads[0];
        let qt = -mu * grav * l * cs + e.strut_force * ds + contact * l * cs;
        let (m11, m12, m22) = (ms + mu, mu * l * cs, mu * l * l);
        let r1 = qz + mu * l * sn * thd * thd;
        let det = m11 * m22 - m12 * m12;
        ev.acc[0] = (r1 * m22 - m12 * qt) / det;
        ev.acc[1] = (m11 * qt - m12 * r1) / det;
        ev.seat_force = 0.0;
        if let Some(dx) = dx {
            dx[0] = zd;
            dx[1] = thd;
            dx[2] = ev.acc[0];
            dx[3] = ev.acc[1];
            if let Some(d) = &c.damper {
                if n > 0 {
                    d.state_rates(&input, &x[off..off + n], &mut dx[off..off + n]);
                }
            }
        }
    }

    /// McPherson geometry, static strut force (N) and strut length (m), if this is a
    /// McPherson quarter car.
    pub fn mcpherson(&self) -> Option<(McPherson, f64, f64)> {
        self.mcp
    }
}
