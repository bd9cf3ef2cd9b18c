//! The `[design]` tables of a scenario turned into the controller's design
//! (`crate::design`): the scenario's part is to check its own keys and to name them in
//! errors; the mathematics is the design module's.

use super::schema::{self, ControlSpec, DesignSpec, ScenarioSpec};
use crate::design::{
    design_lqg, design_lqr, design_mpc, Design, LqrDesign, LqrWeights, MpcSettings,
};
use crate::error::{require_positive, Error, Result};
use crate::vehicle::VehicleModel;

/// The LQR design of a scenario's `[design.lqr]` weights for its model.
pub fn lqr_design(model: &VehicleModel, w: &schema::LqrSpec) -> Result<LqrDesign> {
    design_lqr(model, &lqr_weights(w), "design.lqr")
}

/// The weights of a `[design.lqr]` table.
fn lqr_weights(w: &schema::LqrSpec) -> LqrWeights {
    LqrWeights {
        outputs: w.outputs.clone(),
        states: w.states.clone(),
        input: w.input_weight,
    }
}

/// The design the scenario's controller needs (LQR, LQG or MPC), or `None` for
/// controllers without one; a controller type whose `[design]` table is missing is an
/// error naming the table.
pub fn controller_design(spec: &ScenarioSpec, model: &VehicleModel) -> Result<Option<Design>> {
    let lqr_spec = spec.design.as_ref().and_then(|d| d.lqr.as_ref());
    Ok(match &spec.control {
        ControlSpec::Mpc {
            sample_time,
            horizon,
            travel_max,
            slack_weight,
            max_force,
            preview,
        } => {
            let w = lqr_spec.ok_or_else(|| {
                Error::invalid(
                "design.lqr",
                "missing: control.type = \"mpc\" takes its stage weights from a [design.lqr] table",
            )
            })?;
            require_positive("control.sample_time", *sample_time)?;
            require_positive("control.travel_max", *travel_max)?;
            require_positive("control.slack_weight", *slack_weight)?;
            require_positive("control.max_force", *max_force)?;
            let max = crate::control::mpc::MAX_HORIZON as i64;
            if !(1..=max).contains(horizon) {
                return Err(Error::invalid(
                    "control.horizon",
                    format!("must be a whole number from 1 to {max} (samples), got {horizon}"),
                ));
            }
            let d = lqr_design(model, w)?;
            let weights = lqr_weights(w);
            let settings = MpcSettings {
                sample_time: *sample_time,
                horizon: *horizon as usize,
                travel_max: *travel_max,
                slack_weight: *slack_weight,
                max_force: *max_force,
                preview: preview.unwrap_or(false),
            };
            Some(Design::Mpc(Box::new(
                design_mpc(model, &d, &weights, &settings).map_err(|e| e.within("control"))?,
            )))
        }
        ControlSpec::Lqg { sample_time } => {
            let (w, g) = match spec.design.as_ref() {
                Some(DesignSpec {
                    lqr: Some(w),
                    lqg: Some(g),
                }) => (w, g),
                _ => return Err(Error::invalid("design.lqg", "missing: control.type = \"lqg\" needs [design.lqr] (weights) and [design.lqg] (measurements and noise)")),
            };
            require_positive("control.sample_time", *sample_time)?;
            require_positive("design.lqg.road_noise", g.road_noise)?;
            if g.measured.is_empty() {
                return Err(Error::invalid(
                    "design.lqg.measured",
                    "needs at least one measured channel",
                ));
            }
            let d = lqr_design(model, w)?;
            let measured: Vec<(String, f64)> =
                g.measured.iter().map(|(k, v)| (k.clone(), *v)).collect();
            // The seed is checked after the design, as it always was (same first error).
            let mut lqg = design_lqg(
                model,
                d,
                &measured,
                g.road_noise,
                *sample_time,
                0,
                "design.lqg",
            )?;
            lqg.noise_seed = match g.seed {
                Some(s) if s >= 0 => s as u64,
                Some(s) => {
                    return Err(Error::invalid(
                        "design.lqg.seed",
                        format!("must be a non-negative integer, got {s}"),
                    ))
                }
                None => 0,
            };
            Some(Design::Lqg(Box::new(lqg)))
        }
        ControlSpec::Lqr { .. } => {
            let w = lqr_spec.ok_or_else(|| {
                Error::invalid(
                    "design.lqr",
                    "missing: control.type = \"lqr\" needs a [design.lqr] table with the weights",
                )
            })?;
            Some(Design::Lqr(Box::new(lqr_design(model, w)?)))
        }
        _ => None,
    })
}
