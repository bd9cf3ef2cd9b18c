//! Controllers from the `[control]` table.

use super::road::table;
use crate::control::{
    CommandLaw, Constant, Controller, DesiredForce, ForceLaw, FuzzyLaw, OpenLoopTable, Passive,
    SemiActive, Signal,
};
use crate::control::{Pid, StateFeedback};
use crate::error::{require_finite, require_non_negative, require_positive, Error, Result};
use crate::fuzzy::Fis;
use crate::scenario::schema::*;
use crate::vehicle::Vehicle;
use std::path::Path;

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
pub(crate) fn commanded_dampers(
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
        return Err(Error::invalid("control.type", format!("the {by} controller needs commanded dampers (e.g. type = \"mr-spencer\"); this vehicle has none (no vehicle.corners.<id>.damper or vehicle.corner_defaults.damper takes a command)")));
    }
    Ok(out)
}

/// A fresh controller for one run (controllers carry state); `design` is the scenario's
/// controller design (`designs::controller_design`), for LQR, LQG and MPC; `road` the
/// run's road, which an MPC with preview reads ahead.
pub fn controller(
    spec: &ControlSpec,
    vehicle: &Vehicle,
    command_index: &[Option<usize>],
    base_dir: &Path,
    design: Option<&crate::design::Design>,
    road: &crate::road::Road,
) -> Result<Box<dyn Controller>> {
    use crate::design::Design;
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
            let text = crate::input::read_text(&file).map_err(|e| {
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
        ControlSpec::Lqg { .. } => match design {
            Some(Design::Lqg(d)) => Box::new(crate::control::Lqg::from_design(d)),
            _ => {
                return Err(Error::invalid(
                    "control.type",
                    "lqg needs [design.lqr] and [design.lqg]",
                ))
            }
        },
        ControlSpec::Mpc { .. } => match design {
            Some(Design::Mpc(m)) => Box::new(crate::control::Mpc::new(
                m.as_ref().clone(),
                m.preview.then(|| road.clone()),
            )?),
            _ => {
                return Err(Error::invalid(
                    "control.type",
                    "mpc needs a [design.lqr] table with the weights",
                ))
            }
        },
        ControlSpec::Lqr { sample_time } => {
            require_positive("control.sample_time", *sample_time)?;
            match design {
                Some(Design::Lqr(d)) => Box::new(StateFeedback::from_design(*sample_time, d)?),
                _ => {
                    return Err(Error::invalid(
                        "control.type",
                        "lqr needs a [design.lqr] table with the weights",
                    ))
                }
            }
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
            let cmd = match command {
                CommandLawName::ClippedOptimal => CommandLaw::ClippedOptimal,
                CommandLawName::OnOff => CommandLaw::OnOff,
                CommandLawName::InverseModel => CommandLaw::InverseModel(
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
            };
            let name = match law {
                LawSpec::Skyhook { .. } => "skyhook",
                LawSpec::Groundhook { .. } => "groundhook",
                LawSpec::Hybrid { .. } => "hybrid",
                LawSpec::Add { .. } => "add",
                LawSpec::Fuzzy { .. } => "fuzzy",
            };
            Box::new(SemiActive::new(
                format!("{name} + {}", command.as_str()),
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
