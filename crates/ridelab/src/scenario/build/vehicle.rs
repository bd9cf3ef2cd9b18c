//! The vehicle from its schema: body, corners (their elements through `damper`), seat,
//! anti-roll bars, gravity; every range check names its key path.

use super::*;
use crate::element::{Actuator, LinearSpring};
use crate::error::{require_finite, require_non_negative, require_positive, Error, Result};
use crate::scenario::schema::*;
use crate::vehicle::{AntiRollBar, Body, Corner, Seat, Tire, Topology, Vehicle, STANDARD_GRAVITY};

fn positive_opt(path: &str, v: Option<f64>, what: &str) -> Result<f64> {
    match v {
        Some(x) => require_positive(path, x),
        None => Err(Error::invalid(path, format!("missing: {what}"))),
    }
}

/// The largest CG-to-axle distance or track (m) accepted: a rigid body 100 m long is
/// outside every model here, and the road is generated over the vehicle's length (a
/// 1e300 m wheelbase made the road range itself overflow).
pub const MAX_DIMENSION: f64 = 50.0;

/// [`positive_opt`] of a length of the vehicle, at most [`MAX_DIMENSION`].
fn dimension(path: &str, v: Option<f64>, what: &str) -> Result<f64> {
    let x = positive_opt(path, v, what)?;
    if x > MAX_DIMENSION {
        return Err(Error::invalid(
            path,
            format!(
                "{} m; allowed: at most {MAX_DIMENSION} m (a rigid vehicle body)",
                crate::number::format(x)
            ),
        ));
    }
    Ok(x)
}

/// Builds the vehicle. `corners` are the merged corner tables, already typed. Physical
/// values are checked by `Vehicle::validate` (in `VehicleModel::new`), which names them
/// by the same key paths; this layer checks only what the description itself needs
/// (a required value that is missing, a table that does not fit the topology).
pub fn vehicle(spec: &VehicleSpec, corners: &[(String, CornerSpec)]) -> Result<Vehicle> {
    let topology = spec.topology;
    let body = Body {
        mass: spec.body.mass,
        // Inertias the topology does not use are still checked when given.
        pitch_inertia: if topology.has_pitch() {
            positive_opt(
                "vehicle.body.pitch_inertia",
                spec.body.pitch_inertia,
                "pitch inertia I_yy in kg·m², required by this topology",
            )?
        } else {
            spec.body
                .pitch_inertia
                .map(|v| require_positive("vehicle.body.pitch_inertia", v))
                .transpose()?;
            0.0
        },
        roll_inertia: if topology.has_roll() {
            positive_opt(
                "vehicle.body.roll_inertia",
                spec.body.roll_inertia,
                "roll inertia I_xx in kg·m², required by this topology",
            )?
        } else {
            spec.body
                .roll_inertia
                .map(|v| require_positive("vehicle.body.roll_inertia", v))
                .transpose()?;
            0.0
        },
    };
    let g = &spec.geometry;
    let (a, b) = if topology.has_pitch() {
        (
            dimension("vehicle.geometry.a", g.a, "CG to front axle distance in m")?,
            dimension("vehicle.geometry.b", g.b, "CG to rear axle distance in m")?,
        )
    } else {
        (0.0, 0.0)
    };
    let (tf, tr) = if topology.has_roll() {
        let t = g.track;
        let tf = g.track_front.or(t);
        // The half car in roll is one axle: its track is the front one.
        let tr = if topology == Topology::HalfRoll {
            tf
        } else {
            g.track_rear.or(t)
        };
        (
            dimension(
                "vehicle.geometry.track_front",
                tf,
                "front track in m (or `track` for both axles)",
            )?,
            dimension(
                "vehicle.geometry.track_rear",
                tr,
                "rear track in m (or `track` for both axles)",
            )?,
        )
    } else {
        (0.0, 0.0)
    };
    let positions: Vec<(f64, f64)> = match topology {
        Topology::Quarter => vec![(0.0, 0.0)],
        Topology::HalfPitch => vec![(a, 0.0), (-b, 0.0)],
        Topology::HalfRoll => vec![(0.0, tf / 2.0), (0.0, -tf / 2.0)],
        Topology::Full | Topology::FullSeat => vec![
            (a, tf / 2.0),
            (a, -tf / 2.0),
            (-b, tr / 2.0),
            (-b, -tr / 2.0),
        ],
    };
    let ids = topology.corner_ids();
    let mut out = Vec::new();
    for (k, id) in ids.iter().enumerate() {
        let (_, cs) = corners.iter().find(|(n, _)| n == id).ok_or_else(|| {
            Error::invalid(
                format!("vehicle.corners.{id}"),
                "missing corner (give it, or vehicle.corner_defaults)",
            )
        })?;
        let p = format!("vehicle.corners.{id}");
        let damper = match &cs.damper {
            None => None,
            Some(d) => Some(damper(d, &format!("{p}.damper"))?),
        };
        out.push(Corner {
            id: id.to_string(),
            x: positions[k].0,
            y: positions[k].1,
            unsprung_mass: cs.unsprung_mass,
            tire: Tire {
                stiffness: cs.tire.stiffness,
                damping: cs.tire.damping,
                lift_off: cs.tire.lift_off,
            },
            spring: cs.spring.as_ref().map(|s| LinearSpring {
                stiffness: s.stiffness,
            }),
            damper,
            mcpherson: match &cs.mcpherson {
                Some(m) => Some(crate::vehicle::McPherson::new(
                    require_finite(&format!("{p}.mcpherson.alpha_deg"), m.alpha_deg)?.to_radians(),
                    m.l12,
                    m.l23,
                    m.l24,
                    &format!("{p}.mcpherson"),
                )?),
                None => None,
            },
            actuator: match &cs.actuator {
                Some(a) => Some(Actuator {
                    max_force: match a.max_force {
                        Some(f) => require_positive(&format!("{p}.actuator.max_force"), f)?,
                        None => f64::INFINITY,
                    },
                    time_constant: match a.bandwidth {
                        Some(bw) => Some(
                            1.0 / (2.0
                                * std::f64::consts::PI
                                * require_positive(&format!("{p}.actuator.bandwidth"), bw)?),
                        ),
                        None => None,
                    },
                }),
                None => None,
            },
        });
    }
    for (n, _) in corners {
        if !ids.contains(&n.as_str()) {
            return Err(Error::invalid(
                format!("vehicle.corners.{n}"),
                format!(
                    "unknown corner for topology `{}`; allowed: {}",
                    topology.name(),
                    ids.join(", ")
                ),
            ));
        }
    }
    let seat = match (&spec.seat, topology.has_seat()) {
        (Some(s), true) => Some(Seat {
            mass: s.mass,
            stiffness: s.stiffness,
            damping: s.damping,
            x: s.x,
            y: s.y,
        }),
        (None, true) => {
            return Err(Error::invalid(
                "vehicle.seat",
                "missing: the full-seat topology needs a [vehicle.seat] table",
            ))
        }
        (Some(_), false) => {
            return Err(Error::invalid(
                "vehicle.seat",
                format!(
                    "a seat needs topology `full-seat`, not `{}`",
                    topology.name()
                ),
            ))
        }
        (None, false) => None,
    };
    let mut bars = Vec::new();
    if let Some(arb) = &spec.anti_roll_bar {
        if !topology.has_roll() {
            return Err(Error::invalid(
                "vehicle.anti_roll_bar",
                format!(
                    "topology `{}` does not roll; anti-roll bars need half-roll, full or full-seat",
                    topology.name()
                ),
            ));
        }
        let axles: Vec<(&str, Option<f64>, usize, usize)> = match topology {
            Topology::HalfRoll => {
                if arb.rear.is_some() {
                    return Err(Error::invalid(
                        "vehicle.anti_roll_bar.rear",
                        "the half car in roll has one axle: use `front`",
                    ));
                }
                vec![("front", arb.front, 0, 1)]
            }
            _ => vec![("front", arb.front, 0, 1), ("rear", arb.rear, 2, 3)],
        };
        for (name, k, l, r) in axles {
            if let Some(k) = k {
                let key = format!("vehicle.anti_roll_bar.{name}");
                bars.push(AntiRollBar {
                    left: l,
                    right: r,
                    stiffness: require_non_negative(&key, k)?,
                    key,
                });
            }
        }
    }
    Ok(Vehicle {
        topology,
        body,
        corners: out,
        seat,
        anti_roll_bars: bars,
        gravity: spec.gravity.unwrap_or(STANDARD_GRAVITY),
    })
}
