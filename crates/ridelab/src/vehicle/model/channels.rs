//! The channel table of a vehicle model: state names and every output channel with its
//! unit and description (docs/outputs.md), generated from the model's layout.

use super::*;

impl VehicleModel {
    fn q_names(&self) -> Vec<(String, &'static str, String)> {
        let mut v = vec![(
            "body.heave".to_string(),
            "m",
            "body heave at the CG, up positive".to_string(),
        )];
        if self.lay.pitch.is_some() {
            v.push((
                "body.pitch".into(),
                "rad",
                "body pitch, nose up positive".into(),
            ));
        }
        if self.lay.roll.is_some() {
            v.push((
                "body.roll".into(),
                "rad",
                "body roll, left side up positive".into(),
            ));
        }
        if self.lay.seat.is_some() {
            v.push((
                "seat.heave".into(),
                "m",
                "seat (driver) heave, up positive".into(),
            ));
        }
        for c in &self.vehicle.corners {
            if self.mcp.is_some() {
                v.push((
                    format!("{}.arm_angle", c.id),
                    "rad",
                    format!("{} control-arm angle from static equilibrium", c.id),
                ));
            } else {
                v.push((
                    format!("{}.wheel", c.id),
                    "m",
                    format!("{} unsprung mass displacement, up positive", c.id),
                ));
            }
        }
        v
    }

    pub(super) fn build_names(&mut self) {
        let q = self.q_names();
        let nq = q.len();
        let rate_unit = |u: &str| if u == "rad" { "rad/s" } else { "m/s" };
        let acc_unit = |u: &str| if u == "rad" { "rad/s^2" } else { "m/s^2" };
        self.state_names = q.iter().map(|(n, _, _)| n.clone()).collect();
        self.state_names
            .extend(q.iter().map(|(n, _, _)| format!("{n}_vel")));
        // Element states in layout order: every damper's, then every lagged actuator's.
        for c in &self.vehicle.corners {
            if let Some(d) = &c.damper {
                for s in d.state_names() {
                    self.state_names.push(format!("{}.damper.{s}", c.id));
                }
            }
        }
        for (i, c) in self.vehicle.corners.iter().enumerate() {
            if self.lay.act[i].is_some() {
                self.state_names.push(format!("{}.actuator.force", c.id));
            }
        }
        let mut ch = Vec::new();
        let mut outs = Vec::new();
        // Body (and seat) motion: displacement, velocity, acceleration.
        for (j, (n, u, d)) in q.iter().enumerate().take(self.lay.wheel0) {
            ch.push(Channel::new(n.clone(), u, d.clone()));
            outs.push(Out::Flat(flat_q(j)));
            ch.push(Channel::new(
                format!("{n}_vel"),
                rate_unit(u),
                format!("rate of {n}"),
            ));
            outs.push(Out::Flat(flat_v(j)));
            ch.push(Channel::new(
                format!("{n}_acc"),
                acc_unit(u),
                format!("acceleration of {n}"),
            ));
            outs.push(Out::Flat(flat_a(j)));
        }
        let _ = nq;
        for (i, c) in self.vehicle.corners.iter().enumerate() {
            let id = &c.id;
            let mut add = |name: &str, unit: &str, desc: String, q: Cq| {
                ch.push(Channel::new(format!("{id}.{name}"), unit, desc));
                outs.push(Out::Flat(flat_corner(i, q)));
            };
            add("road", "m", "road height under the tyre".into(), Cq::Road);
            add(
                "road_rate",
                "m/s",
                "road height rate under the tyre".into(),
                Cq::RoadRate,
            );
            add(
                "wheel",
                "m",
                "unsprung mass displacement, up positive".into(),
                Cq::Wheel,
            );
            add(
                "wheel_vel",
                "m/s",
                "unsprung mass velocity".into(),
                Cq::WheelVel,
            );
            add(
                "body",
                "m",
                "body displacement at the suspension mount".into(),
                Cq::Body,
            );
            add(
                "body_vel",
                "m/s",
                "body velocity at the suspension mount".into(),
                Cq::BodyVel,
            );
            add(
                "body_acc",
                "m/s^2",
                "body acceleration at the suspension mount".into(),
                Cq::BodyAcc,
            );
            add(
                "travel",
                "m",
                "suspension deflection body - wheel, negative in compression".into(),
                Cq::Travel,
            );
            add(
                "travel_vel",
                "m/s",
                "suspension deflection rate".into(),
                Cq::TravelVel,
            );
            if c.spring.is_some() {
                add(
                    "spring_force",
                    "N",
                    "dynamic spring force on the body, up positive".into(),
                    Cq::Spring,
                );
            }
            if c.damper.is_some() {
                add(
                    "damper_force",
                    "N",
                    "damper force on the body, up positive".into(),
                    Cq::Damper,
                );
            }
            add(
                "tire_force",
                "N",
                "dynamic tyre force, compression positive, static load removed".into(),
                Cq::Tire,
            );
            if let Some(k) = self.cmd[i] {
                let unit = if c.actuator.is_some() {
                    CommandUnit::Newton
                } else {
                    c.damper
                        .as_ref()
                        .and_then(|d| d.command_unit())
                        .unwrap_or(CommandUnit::Newton)
                };
                add(
                    "command",
                    unit.symbol(),
                    format!("controller output (command {k})"),
                    Cq::Command,
                );
            }
            if c.actuator.is_some() {
                add(
                    "actuator_force",
                    "N",
                    "actuator force on the body, up positive".into(),
                    Cq::ActuatorForce,
                );
                add(
                    "actuator_power",
                    "W",
                    "mechanical power delivered by the actuator".into(),
                    Cq::ActuatorPower,
                );
            }
            if self.mcp.is_some() {
                add(
                    "camber",
                    "rad",
                    "camber change, the knuckle turning with the strut".into(),
                    Cq::Camber,
                );
                add(
                    "strut_length",
                    "m",
                    "McPherson strut length".into(),
                    Cq::StrutLength,
                );
                add(
                    "track_change",
                    "m",
                    "lateral movement of the wheel point".into(),
                    Cq::TrackChange,
                );
                add(
                    "strut_force",
                    "N",
                    "strut force pushing body and arm apart (static part included)".into(),
                    Cq::StrutForce,
                );
            }
            if self
                .vehicle
                .anti_roll_bars
                .iter()
                .any(|b| b.left == i || b.right == i)
            {
                add(
                    "arb_force",
                    "N",
                    "anti-roll bar force on the body, up positive".into(),
                    Cq::Bar,
                );
            }
            if let Some(d) = &c.damper {
                let (_, n) = self.lay.elem[i];
                let units = d.state_units();
                if let Some(k) = d.coil_state() {
                    let unit = d.command_unit().map_or("", |u| u.symbol());
                    ch.push(Channel::new(
                        format!("{id}.current"),
                        unit,
                        "damper coil state (filtered command the damper parameters depend on)",
                    ));
                    outs.push(Out::State(self.lay.elem[i].0 + k));
                }
                for (k, s) in d.state_names().into_iter().enumerate().take(n) {
                    ch.push(Channel::new(
                        format!("{id}.damper.{s}"),
                        units.get(k).copied().unwrap_or(""),
                        format!("{} damper internal state {s}", d.model_name()),
                    ));
                    outs.push(Out::State(self.lay.elem[i].0 + k));
                }
            }
        }
        let mut events = Vec::new();
        for (i, c) in self.vehicle.corners.iter().enumerate() {
            if c.tire.lift_off {
                events.push((i, true));
            }
            if c.damper
                .as_ref()
                .is_some_and(|d| d.switches_at_zero_velocity())
            {
                events.push((i, false));
            }
        }
        self.channels = ch;
        self.outs = outs;
        self.events = events;
    }
}
