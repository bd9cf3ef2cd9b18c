//! Simulation settings with their documented defaults.

use crate::error::{Error, Result};
use crate::scenario::schema::*;
use crate::sim::{Dopri5Settings, Method, RunSettings};

/// Simulation settings with documented defaults (docs/scenarios.md).
pub fn settings(spec: &SimulationSpec) -> Result<RunSettings> {
    // DOPRI5 and ROS34PW2 take the same adaptive-step settings.
    let adaptive = |name: &str, method: fn(Dopri5Settings) -> Method| -> Result<Method> {
        if spec.step.is_some() {
            return Err(Error::invalid("simulation.step", format!("applies to integrator = \"rk4\" only ({name} adapts its step: use rtol, atol, max_step)")));
        }
        let d = Dopri5Settings::default();
        Ok(method(Dopri5Settings {
            rtol: spec.rtol.unwrap_or(d.rtol),
            atol: spec.atol.unwrap_or(d.atol),
            max_step: spec.max_step.unwrap_or(d.max_step),
        }))
    };
    let method = match spec.integrator {
        Integrator::Dopri5 => adaptive("dopri5", Method::Dopri5)?,
        Integrator::Rosenbrock => adaptive("rosenbrock", Method::Rosenbrock)?,
        Integrator::Rk4 => {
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
    };
    let s = RunSettings {
        duration: spec.duration,
        output_rate: spec.output_rate.unwrap_or(1000.0),
        method,
    };
    crate::sim::runner::validate_settings(&s).map_err(|e| e.within("simulation"))?;
    Ok(s)
}
