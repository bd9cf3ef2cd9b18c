//! Desired-force laws of semi-active suspension control. Each returns the damper force a
//! corner should produce, with the sign of a passive damper's c·Δ̇ (see `CornerSignals`).
//! Sources: Karnopp, Crosby & Harwood 1974 (skyhook); Valášek et al. 1997 (groundhook);
//! Ahmadian & Pare 2000 (hybrid); Savaresi, Silani & Bittanti 2005 (acceleration-driven
//! damper, ADD).

use super::corner_signals::CornerSignals;

/// A law mapping one corner's signals to a desired damper force (N).
#[derive(Debug, Clone, PartialEq)]
pub enum ForceLaw {
    /// Skyhook: the force of a damper c_sky between the body and an inertial "sky":
    /// f = c_sky·ż_b when ż_b·Δ̇ > 0 (a passive damper can produce it), else 0.
    Skyhook { c_sky: f64 },
    /// Groundhook: a damper c_gnd between the wheel and the ground: f = −c_gnd·ż_u when
    /// −ż_u·Δ̇ > 0, else 0 (favours tyre load over comfort).
    Groundhook { c_gnd: f64 },
    /// Hybrid: f = α·f_sky + (1 − α)·f_gnd, α in [0, 1].
    Hybrid { c_sky: f64, c_gnd: f64, alpha: f64 },
    /// Acceleration-driven damper: f = c_max·Δ̇ when z̈_b·Δ̇ > 0, else c_min·Δ̇
    /// (Savaresi 2005, the comfort-optimal two-state law).
    Add { c_min: f64, c_max: f64 },
}

impl ForceLaw {
    pub fn desired(&self, s: &CornerSignals) -> f64 {
        let sky = |c: f64| {
            if s.body_vel * s.travel_vel > 0.0 {
                c * s.body_vel
            } else {
                0.0
            }
        };
        let gnd = |c: f64| {
            if -s.wheel_vel * s.travel_vel > 0.0 {
                -c * s.wheel_vel
            } else {
                0.0
            }
        };
        match *self {
            ForceLaw::Skyhook { c_sky } => sky(c_sky),
            ForceLaw::Groundhook { c_gnd } => gnd(c_gnd),
            ForceLaw::Hybrid {
                c_sky,
                c_gnd,
                alpha,
            } => alpha * sky(c_sky) + (1.0 - alpha) * gnd(c_gnd),
            ForceLaw::Add { c_min, c_max } => {
                if s.body_acc * s.travel_vel > 0.0 {
                    c_max * s.travel_vel
                } else {
                    c_min * s.travel_vel
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sig(body_vel: f64, wheel_vel: f64, body_acc: f64) -> CornerSignals {
        CornerSignals {
            travel_vel: body_vel - wheel_vel,
            body_vel,
            wheel_vel,
            body_acc,
            ..Default::default()
        }
    }

    #[test]
    fn laws_request_only_dissipative_forces() {
        let laws = [
            ForceLaw::Skyhook { c_sky: 3000.0 },
            ForceLaw::Groundhook { c_gnd: 2000.0 },
            ForceLaw::Hybrid {
                c_sky: 3000.0,
                c_gnd: 2000.0,
                alpha: 0.6,
            },
            ForceLaw::Add {
                c_min: 500.0,
                c_max: 4000.0,
            },
        ];
        for law in &laws {
            for (b, w, a) in [
                (0.3, -0.1, 1.0),
                (-0.3, 0.2, -2.0),
                (0.1, 0.4, 3.0),
                (-0.2, -0.5, -1.0),
                (0.0, 0.0, 0.0),
            ] {
                let s = sig(b, w, a);
                let f = law.desired(&s);
                assert!(f * s.travel_vel >= 0.0, "{law:?} at {s:?}: f = {f}");
            }
        }
        // Skyhook reproduces c_sky·ż_b when it can.
        let s = sig(0.3, -0.1, 0.0);
        assert_eq!(ForceLaw::Skyhook { c_sky: 3000.0 }.desired(&s), 900.0);
        assert_eq!(
            ForceLaw::Skyhook { c_sky: 3000.0 }.desired(&sig(0.3, 0.5, 0.0)),
            0.0
        );
        assert_eq!(
            ForceLaw::Groundhook { c_gnd: 2000.0 }.desired(&sig(0.1, -0.2, 0.0)),
            400.0
        );
        assert_eq!(
            ForceLaw::Add {
                c_min: 500.0,
                c_max: 4000.0
            }
            .desired(&sig(0.2, 0.0, 1.0)),
            800.0
        );
        assert_eq!(
            ForceLaw::Add {
                c_min: 500.0,
                c_max: 4000.0
            }
            .desired(&sig(0.2, 0.0, -1.0)),
            100.0
        );
    }
}
