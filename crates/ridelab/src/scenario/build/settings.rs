//! Simulation settings with their documented defaults.

use crate::error::{Error, Result};
use crate::scenario::schema::*;
use crate::sim::{Dopri5Settings, Method, RunSettings};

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
