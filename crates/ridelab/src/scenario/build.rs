//! From a validated schema to models: every range check here names its key path.

use super::schema::*;
use crate::control::{
    CommandLaw, Constant, Controller, DesiredForce, ForceLaw, FuzzyLaw, OpenLoopTable, Passive,
    SemiActive, Signal,
};
use crate::control::{Pid, StateFeedback};
use crate::element::{
    Actuator, Affine, BilinearDamper, BinghamMr, BoucWenMr, Coil, CommandUnit, DamperElement,
    LinearDamper, LinearSpring, SpencerMr,
};
use crate::error::{require_finite, require_non_negative, require_positive, Error, Result};
use crate::fuzzy::Fis;
use crate::road::fade::FadeIn;
use crate::road::iso8608::{Iso8608Profile, Iso8608Settings, RoadClass};
use crate::road::{
    Bump, BumpHole, Chirp, Flat, Motion, Profile, Road, Sine, Step, SumProfile, TableProfile,
};
use crate::sim::{Dopri5Settings, Method, RunSettings};
use crate::vehicle::{
    AntiRollBar, Body, Corner, Loads, Seat, Tire, Topology, Vehicle, STANDARD_GRAVITY,
};
use crate::TimeTable;
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;
use std::path::Path;
use std::sync::Arc;

fn positive_opt(path: &str, v: Option<f64>, what: &str) -> Result<f64> {
    match v {
        Some(x) => require_positive(path, x),
        None => Err(Error::invalid(path, format!("missing: {what}"))),
    }
}

/// Builds the vehicle. `corners` are the merged corner tables, already typed.
pub fn vehicle(spec: &VehicleSpec, corners: &[(String, CornerSpec)]) -> Result<Vehicle> {
    let topology = Topology::from_name(&spec.topology).ok_or_else(|| {
        Error::invalid(
            "vehicle.topology",
            format!(
                "unknown topology `{}`; allowed: {}",
                spec.topology,
                Topology::NAMES.join(", ")
            ),
        )
    })?;
    let body = Body {
        mass: require_positive("vehicle.body.mass", spec.body.mass)?,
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
            positive_opt("vehicle.geometry.a", g.a, "CG to front axle distance in m")?,
            positive_opt("vehicle.geometry.b", g.b, "CG to rear axle distance in m")?,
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
            positive_opt(
                "vehicle.geometry.track_front",
                tf,
                "front track in m (or `track` for both axles)",
            )?,
            positive_opt(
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
            unsprung_mass: require_positive(&format!("{p}.unsprung_mass"), cs.unsprung_mass)?,
            tire: Tire {
                stiffness: require_positive(&format!("{p}.tire.stiffness"), cs.tire.stiffness)?,
                damping: require_non_negative(&format!("{p}.tire.damping"), cs.tire.damping)?,
                lift_off: cs.tire.lift_off,
            },
            spring: match &cs.spring {
                Some(s) => Some(LinearSpring {
                    stiffness: require_non_negative(&format!("{p}.spring.stiffness"), s.stiffness)?,
                }),
                None => None,
            },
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
            mass: require_positive("vehicle.seat.mass", s.mass)?,
            stiffness: require_positive("vehicle.seat.stiffness", s.stiffness)?,
            damping: require_non_negative("vehicle.seat.damping", s.damping)?,
            x: require_finite("vehicle.seat.x", s.x)?,
            y: require_finite("vehicle.seat.y", s.y)?,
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
                bars.push(AntiRollBar {
                    left: l,
                    right: r,
                    stiffness: require_non_negative(&format!("vehicle.anti_roll_bar.{name}"), k)?,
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
        gravity: require_positive("vehicle.gravity", spec.gravity.unwrap_or(STANDARD_GRAVITY))?,
    })
}

fn coil(path: &str, unit: &str, min: f64, max: f64, eta: f64) -> Result<Coil> {
    let unit = match unit {
        "A" => CommandUnit::Ampere,
        "V" => CommandUnit::Volt,
        other => {
            return Err(Error::invalid(
                format!("{path}.command_unit"),
                format!("unknown unit `{other}`; allowed: A, V"),
            ))
        }
    };
    require_finite(&format!("{path}.command_min"), min)?;
    require_finite(&format!("{path}.command_max"), max)?;
    if min >= max {
        return Err(Error::invalid(
            format!("{path}.command_max"),
            format!("must be greater than command_min = {min}, got {max}"),
        ));
    }
    Ok(Coil {
        eta: require_positive(&format!("{path}.eta"), eta)?,
        min,
        max,
        unit,
    })
}

/// An affine parameter that must stay ≥ 0 (or > 0 with `strict`) over the command range.
fn affine(path: &str, a: &AffineSpec, c: &Coil, strict: bool) -> Result<Affine> {
    require_finite(&format!("{path}.a"), a.a)?;
    require_finite(&format!("{path}.b"), a.b)?;
    let p = Affine { a: a.a, b: a.b };
    for u in [c.min, c.max] {
        let v = p.at(u);
        if v < 0.0 || (strict && v <= 0.0) {
            return Err(Error::invalid(
                path,
                format!(
                    "a + b·u = {v} at u = {u} {}: must be {} over the command range",
                    c.unit.symbol(),
                    if strict { "> 0" } else { ">= 0" }
                ),
            ));
        }
    }
    Ok(p)
}

/// `force_scale` (default 1, must be > 0): multiplies every force coefficient of an MR
/// damper model, sizing a published damper to another vehicle; the force scales exactly
/// by it, the hysteresis shape is unchanged.
fn scale(path: &str, s: Option<f64>) -> Result<f64> {
    s.map_or(Ok(1.0), |v| {
        require_positive(&format!("{path}.force_scale"), v)
    })
}

/// Builds a damper element from its table; `path` names the table in errors.
pub fn damper(d: &DamperSpec, path: &str) -> Result<Arc<dyn DamperElement>> {
    let nn = |k: &str, v: f64| require_non_negative(&format!("{path}.{k}"), v);
    let exponent = |v: f64| {
        if v.is_finite() && v >= 1.0 {
            Ok(v)
        } else {
            Err(Error::invalid(
                format!("{path}.n"),
                format!("must be a finite number >= 1, got {v}"),
            ))
        }
    };
    Ok(match d {
        DamperSpec::Linear { coefficient } => Arc::new(LinearDamper {
            coefficient: nn("coefficient", *coefficient)?,
        }),
        DamperSpec::Bilinear { bump, rebound } => Arc::new(BilinearDamper {
            bump: nn("bump", *bump)?,
            rebound: nn("rebound", *rebound)?,
        }),
        DamperSpec::MrSpencer {
            command_unit,
            command_min,
            command_max,
            eta,
            force_scale,
            c0,
            c1,
            alpha,
            k0,
            k1,
            x0,
            gamma,
            beta,
            a,
            n,
            ..
        } => {
            let c = coil(path, command_unit, *command_min, *command_max, *eta)?;
            let s = scale(path, *force_scale)?;
            Arc::new(SpencerMr {
                c0: affine(&format!("{path}.c0"), c0, &c, false)?.scaled(s),
                c1: affine(&format!("{path}.c1"), c1, &c, true)?.scaled(s),
                alpha: affine(&format!("{path}.alpha"), alpha, &c, false)?.scaled(s),
                k0: s * nn("k0", *k0)?,
                k1: s * nn("k1", *k1)?,
                x0: require_finite(&format!("{path}.x0"), *x0)?,
                gamma: require_finite(&format!("{path}.gamma"), *gamma)?,
                beta: require_finite(&format!("{path}.beta"), *beta)?,
                a: require_finite(&format!("{path}.a"), *a)?,
                n: exponent(*n)?,
                coil: c,
            })
        }
        DamperSpec::MrBoucWen {
            command_unit,
            command_min,
            command_max,
            eta,
            force_scale,
            c: cc,
            k,
            alpha,
            gamma,
            beta,
            delta,
            n,
            ..
        } => {
            let c = coil(path, command_unit, *command_min, *command_max, *eta)?;
            let s = scale(path, *force_scale)?;
            Arc::new(BoucWenMr {
                c: affine(&format!("{path}.c"), cc, &c, false)?.scaled(s),
                k: affine(&format!("{path}.k"), k, &c, false)?.scaled(s),
                alpha: affine(&format!("{path}.alpha"), alpha, &c, false)?.scaled(s),
                gamma: require_finite(&format!("{path}.gamma"), *gamma)?,
                beta: require_finite(&format!("{path}.beta"), *beta)?,
                delta: require_finite(&format!("{path}.delta"), *delta)?,
                n: exponent(*n)?,
                coil: c,
            })
        }
        DamperSpec::MrBingham {
            command_unit,
            command_min,
            command_max,
            eta,
            force_scale,
            fc,
            c0,
            f0,
            v_smooth,
            ..
        } => {
            let c = coil(path, command_unit, *command_min, *command_max, *eta)?;
            let s = scale(path, *force_scale)?;
            Arc::new(BinghamMr {
                fc: affine(&format!("{path}.fc"), fc, &c, false)?.scaled(s),
                c0: affine(&format!("{path}.c0"), c0, &c, false)?.scaled(s),
                f0: s * require_finite(&format!("{path}.f0"), *f0)?,
                v_smooth: require_positive(&format!("{path}.v_smooth"), *v_smooth)?,
                coil: c,
            })
        }
    })
}

fn table(path: &str, t: &TableSpec) -> Result<TimeTable> {
    TimeTable::new(t.t.clone(), t.value.clone(), path)
}

/// Forward motion from `road.speed` and `road.start`.
pub fn motion(spec: &RoadSpec) -> Result<Motion> {
    let start = require_finite("road.start", spec.start)?;
    match &spec.speed {
        SpeedSpec::Constant(v) => {
            require_positive("road.speed", *v)?;
            Motion::constant(start, *v)
        }
        SpeedSpec::Table(t) => Motion::table(start, t.t.clone(), t.value.clone(), "road.speed"),
    }
}

/// Reads a CSV road (distance, left height, right height; SI; optional header line).
pub fn read_csv_road(file: &Path, path: &str) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| Error::invalid(path, format!("cannot read `{}`: {e}", file.display())))?;
    let (mut s, mut l, mut r) = (Vec::new(), Vec::new(), Vec::new());
    let mut header_seen = false;
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cols: Vec<&str> = line.split(',').map(str::trim).collect();
        let nums: std::result::Result<Vec<f64>, _> =
            cols.iter().map(|c| c.parse::<f64>()).collect();
        match nums {
            Ok(n) if n.len() == 2 || n.len() == 3 => {
                s.push(n[0]);
                l.push(n[1]);
                r.push(*n.get(2).unwrap_or(&n[1]));
            }
            Ok(n) => {
                return Err(Error::invalid(path, format!("`{}` line {}: expected 2 or 3 columns (distance m, left height m[, right height m]), got {}", file.display(), k + 1, n.len())))
            }
            // A header: the first line that is not a comment, before any data.
            Err(_) if s.is_empty() && !header_seen => {
                header_seen = true;
                continue;
            }
            Err(_) => {
                return Err(Error::invalid(path, format!("`{}` line {}: not a number", file.display(), k + 1)))
            }
        }
    }
    Ok((s, l, r))
}

/// Default fade-in length of random profiles (m).
pub const DEFAULT_FADE_IN: f64 = 10.0;

/// One profile part; `start` is the front axle's distance at t = 0 (random profiles
/// fade in from there).
#[allow(clippy::too_many_arguments)]
fn profile(
    p: &ProfileSpec,
    start: f64,
    path: &str,
    side: &str,
    base_dir: &Path,
    range: (f64, f64),
    rng: &mut ChaCha8Rng,
) -> Result<Box<dyn Profile>> {
    let f = |k: &str, v: f64| require_finite(&format!("{path}.{k}"), v);
    let pos = |k: &str, v: f64| require_positive(&format!("{path}.{k}"), v);
    let nonneg = |k: &str, v: f64| require_non_negative(&format!("{path}.{k}"), v);
    Ok(match p {
        ProfileSpec::Flat {} => Box::new(Flat),
        ProfileSpec::Step {
            at,
            height,
            rise_length,
        } => Box::new(Step {
            at: f("at", *at)?,
            height: f("height", *height)?,
            rise_length: nonneg("rise_length", *rise_length)?,
        }),
        ProfileSpec::Bump {
            start,
            length,
            height,
        } => Box::new(Bump {
            start: f("start", *start)?,
            length: pos("length", *length)?,
            height: f("height", *height)?,
        }),
        ProfileSpec::BumpHole {
            start,
            edge,
            height,
            bump_length,
            gap,
            depth,
            hole_length,
        } => Box::new(BumpHole {
            start: f("start", *start)?,
            edge: nonneg("edge", *edge)?,
            height: f("height", *height)?,
            bump_length: nonneg("bump_length", *bump_length)?,
            gap: nonneg("gap", *gap)?,
            depth: f("depth", *depth)?,
            hole_length: nonneg("hole_length", *hole_length)?,
        }),
        ProfileSpec::Sine {
            start,
            length,
            amplitude,
            wavelength,
            phase,
        } => Box::new(Sine {
            start: f("start", *start)?,
            length: match length {
                Some(l) => pos("length", *l)?,
                None => f64::INFINITY,
            },
            amplitude: f("amplitude", *amplitude)?,
            wavelength: pos("wavelength", *wavelength)?,
            phase: f("phase", *phase)?,
        }),
        ProfileSpec::Chirp {
            start,
            length,
            amplitude,
            n_start,
            n_end,
        } => Box::new(Chirp {
            start: f("start", *start)?,
            length: pos("length", *length)?,
            amplitude: f("amplitude", *amplitude)?,
            n_start: pos("n_start", *n_start)?,
            n_end: pos("n_end", *n_end)?,
        }),
        ProfileSpec::Iso8608 {
            class,
            gd_n0,
            waviness,
            n_min,
            n_max,
            fade_in,
        } => {
            let c = RoadClass::from_letter(class).ok_or_else(|| {
                Error::invalid(
                    format!("{path}.class"),
                    format!("unknown ISO 8608 class `{class}`; allowed: A, B, C, D, E, F, G, H"),
                )
            })?;
            let d = Iso8608Settings::from_class(c);
            let set = Iso8608Settings {
                gd_n0: gd_n0.unwrap_or(d.gd_n0),
                waviness: waviness.unwrap_or(d.waviness),
                n_min: n_min.unwrap_or(d.n_min),
                n_max: n_max.unwrap_or(d.n_max),
            };
            set.validate().map_err(|e| e.within(path))?;
            let fade = nonneg("fade_in", fade_in.unwrap_or(DEFAULT_FADE_IN))?;
            let inner = Box::new(
                Iso8608Profile::generate(&set, range.0, range.1, rng)
                    .map_err(|e| e.within(path))?,
            );
            if fade > 0.0 {
                Box::new(FadeIn {
                    inner,
                    from: start,
                    length: fade,
                })
            } else {
                inner
            }
        }
        ProfileSpec::Csv { file, column } => {
            let fp = format!("{path}.file");
            let (s, l, r) = read_csv_road(&base_dir.join(file), &fp)?;
            let col = column.as_deref().unwrap_or(side);
            let h = match col {
                "left" => l,
                "right" => r,
                other => {
                    return Err(Error::invalid(
                        format!("{path}.column"),
                        format!("unknown column `{other}`; allowed: left, right"),
                    ))
                }
            };
            Box::new(TableProfile::new(s, h, &fp)?)
        }
    })
}

fn track(
    list: &[ProfileSpec],
    start: f64,
    path: &str,
    side: &str,
    base_dir: &Path,
    range: (f64, f64),
    rng: &mut ChaCha8Rng,
) -> Result<Arc<dyn Profile>> {
    let mut parts = Vec::new();
    for (k, p) in list.iter().enumerate() {
        parts.push(profile(
            p,
            start,
            &format!("{path}[{k}]"),
            side,
            base_dir,
            range,
            rng,
        )?);
    }
    Ok(match parts.len() {
        0 => Arc::new(Flat),
        1 => Arc::from(parts.remove(0)),
        _ => Arc::new(SumProfile { parts }),
    })
}

/// Builds the two-track road. `range` is the distance span the wheels cover (m).
/// Random parts draw from `rng` in order: left track parts, then right track parts.
pub fn road(
    spec: &RoadSpec,
    base_dir: &Path,
    range: (f64, f64),
    rng: &mut ChaCha8Rng,
) -> Result<Road> {
    let motion = motion(spec)?;
    let independent = match spec.tracks.as_deref() {
        None | Some("identical") => false,
        Some("independent") => true,
        Some(other) => {
            return Err(Error::invalid(
                "road.tracks",
                format!("unknown value `{other}`; allowed: identical, independent"),
            ))
        }
    };
    let (left, right) = match (&spec.profile, &spec.left, &spec.right) {
        (Some(p), None, None) => {
            // Identical tracks: the right track's random parts replay the left track's
            // stream (same phases); a CSV part still reads each track's own column.
            let replay = rng.clone();
            let l = track(p, spec.start, "road.profile", "left", base_dir, range, rng)?;
            let has_csv = p.iter().any(|x| matches!(x, ProfileSpec::Csv { .. }));
            let r = if independent {
                track(p, spec.start, "road.profile", "right", base_dir, range, rng)?
            } else if has_csv {
                let mut replay = replay;
                track(
                    p,
                    spec.start,
                    "road.profile",
                    "right",
                    base_dir,
                    range,
                    &mut replay,
                )?
            } else {
                l.clone()
            };
            (l, r)
        }
        (None, l, r) => {
            if spec.tracks.is_some() {
                return Err(Error::invalid("road.tracks", "applies only with road.profile (both tracks); with road.left / road.right each track is given"));
            }
            let empty = Vec::new();
            (
                track(
                    l.as_ref().unwrap_or(&empty),
                    spec.start,
                    "road.left",
                    "left",
                    base_dir,
                    range,
                    rng,
                )?,
                track(
                    r.as_ref().unwrap_or(&empty),
                    spec.start,
                    "road.right",
                    "right",
                    base_dir,
                    range,
                    rng,
                )?,
            )
        }
        (Some(_), _, _) => {
            return Err(Error::invalid(
                "road.profile",
                "give either road.profile (both tracks) or road.left / road.right, not both",
            ))
        }
    };
    Ok(Road {
        left,
        right,
        motion,
    })
}

pub fn loads(spec: &LoadsSpec) -> Result<Loads> {
    Ok(Loads {
        heave_force: spec
            .heave_force
            .as_ref()
            .map(|t| table("loads.heave_force", t))
            .transpose()?,
        pitch_moment: spec
            .pitch_moment
            .as_ref()
            .map(|t| table("loads.pitch_moment", t))
            .transpose()?,
        roll_moment: spec
            .roll_moment
            .as_ref()
            .map(|t| table("loads.roll_moment", t))
            .transpose()?,
    })
}

/// Simulation settings with documented defaults (docs/scenarios.md).
pub fn settings(spec: &SimulationSpec) -> Result<RunSettings> {
    let method = match spec.integrator.as_deref().unwrap_or("dopri5") {
        name @ ("dopri5" | "rosenbrock") => {
            if spec.step.is_some() {
                return Err(Error::invalid("simulation.step", format!("applies to integrator = \"rk4\" only ({name} adapts its step: use rtol, atol, max_step)")));
            }
            let d = Dopri5Settings::default();
            let set = Dopri5Settings {
                rtol: spec.rtol.unwrap_or(d.rtol),
                atol: spec.atol.unwrap_or(d.atol),
                max_step: spec.max_step.unwrap_or(d.max_step),
            };
            if name == "dopri5" {
                Method::Dopri5(set)
            } else {
                Method::Rosenbrock(set)
            }
        }
        "rk4" => {
            for (k, v) in [
                ("rtol", spec.rtol),
                ("atol", spec.atol),
                ("max_step", spec.max_step),
            ] {
                if v.is_some() {
                    return Err(Error::invalid(
                        format!("simulation.{k}"),
                        "applies to integrator = \"dopri5\" or \"rosenbrock\" only (rk4 takes `step`)",
                    ));
                }
            }
            Method::Rk4 {
                step: spec.step.unwrap_or(1e-4),
            }
        }
        other => {
            return Err(Error::invalid(
                "simulation.integrator",
                format!("unknown integrator `{other}`; allowed: dopri5, rosenbrock, rk4"),
            ))
        }
    };
    let s = RunSettings {
        duration: spec.duration,
        output_rate: spec.output_rate.unwrap_or(1000.0),
        method,
    };
    crate::sim::runner::validate_settings(&s)?;
    Ok(s)
}

/// The command names of a vehicle, in command order: `<corner>.command` for every
/// commanded corner (as `VehicleModel::command_names`).
fn command_names(vehicle: &Vehicle, command_index: &[Option<usize>]) -> Vec<String> {
    let mut names = vec![String::new(); command_index.iter().flatten().count()];
    for (c, ci) in vehicle.corners.iter().zip(command_index) {
        if let Some(k) = ci {
            names[*k] = format!("{}.command", c.id);
        }
    }
    names
}

/// Commanded dampers of a vehicle: (corner id, command index, v_min, v_max).
fn commanded_dampers(
    vehicle: &Vehicle,
    command_index: &[Option<usize>],
    by: &str,
) -> Result<Vec<(String, usize, f64, f64)>> {
    let mut out = Vec::new();
    for (c, ci) in vehicle.corners.iter().zip(command_index) {
        if let Some(k) = ci {
            let range = c.damper.as_ref().and_then(|d| d.command_range()).ok_or_else(|| {
                Error::invalid("control.type", format!("the {by} controller drives commanded dampers (MR), but corner `{}` has an actuator", c.id))
            })?;
            out.push((c.id.clone(), *k, range.0, range.1));
        }
    }
    if out.is_empty() {
        return Err(Error::invalid("control.type", format!("the {by} controller needs commanded dampers (e.g. type = \"mr-spencer\"); this vehicle has none")));
    }
    Ok(out)
}

/// A fresh controller for one run (controllers carry state).
pub fn controller(
    spec: &ControlSpec,
    vehicle: &Vehicle,
    command_index: &[Option<usize>],
    base_dir: &Path,
    lqr: Option<&crate::analysis::LqrDesign>,
    mpc: Option<&crate::control::MpcModel>,
    lqg: Option<&crate::control::Lqg>,
) -> Result<Box<dyn Controller>> {
    Ok(match spec {
        ControlSpec::Passive {} => Box::new(Passive),
        ControlSpec::Pid {
            sample_time,
            kp,
            ki,
            kd,
            derivative_filter,
            max_force,
            measured,
            setpoint,
            anti_windup,
        } => {
            require_positive("control.sample_time", *sample_time)?;
            for (k, v) in [("kp", kp), ("ki", ki), ("kd", kd)] {
                require_non_negative(&format!("control.{k}"), *v)?;
            }
            let n = match derivative_filter {
                Some(n) => require_positive("control.derivative_filter", *n)?,
                None => f64::INFINITY,
            };
            let u_max = match max_force {
                Some(f) => require_positive("control.max_force", *f)?,
                None => f64::INFINITY,
            };
            if command_index.iter().flatten().count() == 0 {
                return Err(Error::invalid(
                    "control.type",
                    "pid needs an actuator (vehicle.corners.<id>.actuator)",
                ));
            }
            if vehicle.corners.iter().any(|c| {
                c.damper
                    .as_ref()
                    .is_some_and(|d| d.command_unit().is_some())
            }) {
                return Err(Error::invalid(
                    "control.type",
                    "pid drives actuators (force commands), not MR dampers",
                ));
            }
            Box::new(Pid::new(
                *sample_time,
                *kp,
                *ki,
                *kd,
                n,
                u_max,
                require_finite("control.setpoint", *setpoint)?,
                measured.clone(),
                anti_windup.unwrap_or(true),
            ))
        }
        ControlSpec::Nn {
            sample_time,
            weights,
            max_force,
        } => {
            require_positive("control.sample_time", *sample_time)?;
            let file = base_dir.join(weights);
            let text = std::fs::read_to_string(&file).map_err(|e| {
                Error::invalid(
                    "control.weights",
                    format!("cannot read `{}`: {e}", file.display()),
                )
            })?;
            let spec: crate::control::MlpSpec = serde_json::from_str(&text).map_err(|e| {
                Error::invalid("control.weights", format!("`{}`: {e}", file.display()))
            })?;
            spec.validate(&format!("control.weights ({})", file.display()))?;
            let u_max = match max_force {
                Some(f) => require_positive("control.max_force", *f)?,
                None => f64::INFINITY,
            };
            Box::new(crate::control::NnController::new(*sample_time, spec, u_max))
        }
        ControlSpec::Lqg { .. } => {
            let c = lqg.ok_or_else(|| {
                Error::invalid("control.type", "lqg needs [design.lqr] and [design.lqg]")
            })?;
            Box::new(c.clone())
        }
        ControlSpec::Mpc { .. } => {
            let m = mpc.ok_or_else(|| {
                Error::invalid(
                    "control.type",
                    "mpc needs a [design.lqr] table with the weights",
                )
            })?;
            Box::new(crate::control::Mpc::new(m.clone())?)
        }
        ControlSpec::Lqr { sample_time } => {
            require_positive("control.sample_time", *sample_time)?;
            let d = lqr.ok_or_else(|| {
                Error::invalid(
                    "control.type",
                    "lqr needs a [design.lqr] table with the weights",
                )
            })?;
            Box::new(StateFeedback::from_design(*sample_time, d)?)
        }
        ControlSpec::Constant {
            sample_time,
            command,
            corners,
        } => {
            require_positive("control.sample_time", *sample_time)?;
            let dampers = commanded_dampers(vehicle, command_index, "constant")?;
            let mut commands = vec![0.0; dampers.len()];
            for (id, k, lo, hi) in &dampers {
                let v = match corners.get(id) {
                    Some(v) => *v,
                    None => match command {
                        toml::Value::String(s) if s == "min" => *lo,
                        toml::Value::String(s) if s == "max" => *hi,
                        toml::Value::Float(v) => *v,
                        toml::Value::Integer(v) => *v as f64,
                        other => {
                            return Err(Error::invalid(
                                "control.command",
                                format!("must be a number or \"min\" / \"max\", got {other}"),
                            ))
                        }
                    },
                };
                if !(v.is_finite() && v >= *lo && v <= *hi) {
                    return Err(Error::invalid(
                        if corners.contains_key(id) { format!("control.corners.{id}") } else { "control.command".to_string() },
                        format!("{v} is outside the damper's command range [{lo}, {hi}] at corner `{id}`"),
                    ));
                }
                commands[*k] = v;
            }
            for id in corners.keys() {
                if !dampers.iter().any(|(d, ..)| d == id) {
                    return Err(Error::invalid(
                        format!("control.corners.{id}"),
                        "not a corner with a commanded damper",
                    ));
                }
            }
            Box::new(Constant::new(
                *sample_time,
                commands,
                command_names(vehicle, command_index),
            )?)
        }
        ControlSpec::SemiActive {
            sample_time,
            law,
            command,
        } => {
            require_positive("control.sample_time", *sample_time)?;
            let dampers = commanded_dampers(vehicle, command_index, "semi-active")?;
            let nn = |k: &str, v: f64| require_non_negative(&format!("control.law.{k}"), v);
            let force_law = match law {
                LawSpec::Skyhook { c_sky } => Some(ForceLaw::Skyhook {
                    c_sky: nn("c_sky", *c_sky)?,
                }),
                LawSpec::Groundhook { c_gnd } => Some(ForceLaw::Groundhook {
                    c_gnd: nn("c_gnd", *c_gnd)?,
                }),
                LawSpec::Hybrid {
                    c_sky,
                    c_gnd,
                    alpha,
                } => {
                    if !(0.0..=1.0).contains(alpha) {
                        return Err(Error::invalid(
                            "control.law.alpha",
                            format!("must be in [0, 1], got {alpha}"),
                        ));
                    }
                    Some(ForceLaw::Hybrid {
                        c_sky: nn("c_sky", *c_sky)?,
                        c_gnd: nn("c_gnd", *c_gnd)?,
                        alpha: *alpha,
                    })
                }
                LawSpec::Add { c_min, c_max } => Some(ForceLaw::Add {
                    c_min: nn("c_min", *c_min)?,
                    c_max: nn("c_max", *c_max)?,
                }),
                LawSpec::Fuzzy { .. } => None,
            };
            let laws: Vec<Box<dyn DesiredForce>> = match (force_law, law) {
                (Some(l), _) => dampers
                    .iter()
                    .map(|_| Box::new(l.clone()) as Box<dyn DesiredForce>)
                    .collect(),
                (
                    None,
                    LawSpec::Fuzzy {
                        file,
                        inputs,
                        input_gains,
                        output_gain,
                    },
                ) => {
                    let fis = Fis::from_file(base_dir.join(file)).map_err(|e| match e {
                        Error::Invalid { path, message } => {
                            Error::invalid(format!("control.law.file ({file}): {path}"), message)
                        }
                        other => other,
                    })?;
                    let mut feeds = Vec::new();
                    for name in fis.input_names() {
                        let sig = inputs.get(name).ok_or_else(|| {
                            Error::invalid(format!("control.law.inputs.{name}"), format!("missing: which corner signal feeds FIS input `{name}`; allowed: {}", Signal::NAMES.join(", ")))
                        })?;
                        feeds.push(Signal::from_name(sig).ok_or_else(|| {
                            Error::invalid(
                                format!("control.law.inputs.{name}"),
                                format!(
                                    "unknown signal `{sig}`; allowed: {}",
                                    Signal::NAMES.join(", ")
                                ),
                            )
                        })?);
                    }
                    for k in inputs.keys() {
                        if !fis.input_names().contains(&k.as_str()) {
                            return Err(Error::invalid(
                                format!("control.law.inputs.{k}"),
                                format!(
                                    "not an input of the FIS; its inputs: {}",
                                    fis.input_names().join(", ")
                                ),
                            ));
                        }
                    }
                    let mut gains = Vec::new();
                    for name in fis.input_names() {
                        let g = input_gains.get(name).copied().unwrap_or(1.0);
                        gains.push(require_finite(
                            &format!("control.law.input_gains.{name}"),
                            g,
                        )?);
                    }
                    for k in input_gains.keys() {
                        if !fis.input_names().contains(&k.as_str()) {
                            return Err(Error::invalid(
                                format!("control.law.input_gains.{k}"),
                                format!(
                                    "not an input of the FIS; its inputs: {}",
                                    fis.input_names().join(", ")
                                ),
                            ));
                        }
                    }
                    let og = require_finite("control.law.output_gain", output_gain.unwrap_or(1.0))?;
                    let law = FuzzyLaw::new(fis, feeds, gains, og, "control.law")?;
                    dampers
                        .iter()
                        .map(|_| Box::new(law.clone()) as Box<dyn DesiredForce>)
                        .collect()
                }
                (None, _) => Vec::new(),
            };
            let cmd = match command.as_str() {
                "clipped-optimal" => CommandLaw::ClippedOptimal,
                "on-off" => CommandLaw::OnOff,
                "inverse-model" => CommandLaw::InverseModel(
                    dampers
                        .iter()
                        .filter_map(|(id, ..)| {
                            vehicle
                                .corners
                                .iter()
                                .find(|c| &c.id == id)
                                .and_then(|c| c.damper.clone())
                        })
                        .collect(),
                ),
                other => {
                    return Err(Error::invalid(
                        "control.command",
                        format!(
                        "unknown law `{other}`; allowed: clipped-optimal, on-off, inverse-model"
                    ),
                    ))
                }
            };
            let name = match law {
                LawSpec::Skyhook { .. } => "skyhook",
                LawSpec::Groundhook { .. } => "groundhook",
                LawSpec::Hybrid { .. } => "hybrid",
                LawSpec::Add { .. } => "add",
                LawSpec::Fuzzy { .. } => "fuzzy",
            };
            Box::new(SemiActive::new(
                format!("{name} + {command}"),
                *sample_time,
                laws,
                cmd,
                dampers,
            ))
        }
        ControlSpec::OpenLoop {
            sample_time,
            commands,
        } => {
            require_positive("control.sample_time", *sample_time)?;
            let n = command_index.iter().flatten().count();
            let mut tables = vec![None; n];
            for (id, t) in commands {
                let p = format!("control.commands.{id}");
                let k = vehicle
                    .corners
                    .iter()
                    .position(|c| &c.id == id)
                    .ok_or_else(|| {
                        let ids: Vec<&str> =
                            vehicle.corners.iter().map(|c| c.id.as_str()).collect();
                        Error::invalid(&p, format!("unknown corner; allowed: {}", ids.join(", ")))
                    })?;
                let ci = command_index[k].ok_or_else(|| {
                    Error::invalid(
                        &p,
                        "this corner has no commanded element (add vehicle.corners.<id>.actuator)",
                    )
                })?;
                tables[ci] = Some(table(&p, t)?);
            }
            Box::new(OpenLoopTable::new(
                *sample_time,
                tables,
                command_names(vehicle, command_index),
            )?)
        }
    })
}

/// The master random stream of run `run_index` of a scenario with `seed`: ChaCha8
/// seeded from the seed, on stream `run_index` (one independent stream per run).
pub fn rng(seed: u64, run_index: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(run_index);
    r
}
