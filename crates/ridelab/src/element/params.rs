//! Damper parameter tables as scenario files write them (`type = "<model>"` and the
//! model's keys), and the pieces the MR damper tables share: the coil, affine
//! parameters checked over the command range, the force scale and the Bouc-Wen
//! exponent. Each damper model's own table lives in its file beside its physics and is
//! registered by one line in `scenario::schema` (`damper_types!`).

use super::{Affine, Coil, CommandUnit, DamperElement};
use crate::error::{require_finite, require_positive, Error, Result};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// A damper model's parameter table: how it becomes the element, with every range
/// checked and named under `path` (e.g. `vehicle.corners.front.damper`).
pub trait DamperParams {
    fn build(&self, path: &str) -> Result<Arc<dyn DamperElement>>;
}

/// p(u) = a + b·u; `b` defaults to 0 (a constant).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AffineParams {
    pub a: f64,
    #[serde(default)]
    pub b: f64,
}

impl AffineParams {
    /// An affine parameter that must stay ≥ 0 (or > 0 with `strict`) over the command
    /// range of `coil`.
    pub fn over(&self, path: &str, coil: &Coil, strict: bool) -> Result<Affine> {
        let p = Affine {
            a: self.a,
            b: self.b,
        };
        p.require_over(path, coil, strict)?;
        Ok(p)
    }
}

/// The coil of an MR damper table: unit `A` or `V`, range [min, max], lag rate η.
pub fn coil(path: &str, unit: &str, min: f64, max: f64, eta: f64) -> Result<Coil> {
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

/// `force_scale` (default 1, must be > 0): multiplies every force coefficient of an MR
/// damper model, sizing a published damper to another vehicle; the force scales exactly
/// by it, the hysteresis shape is unchanged.
pub fn force_scale(path: &str, s: Option<f64>) -> Result<f64> {
    s.map_or(Ok(1.0), |v| {
        require_positive(&format!("{path}.force_scale"), v)
    })
}

/// The Bouc-Wen shape constants γ, β (m⁻ⁿ) and δ (dimensionless; `a` in Spencer's
/// model, named `delta_key` here), each finite, in the range where the hysteretic state z
/// stays bounded from rest under any stroke. From ż = δẋ − γ|ẋ||z|ⁿ⁻¹z − βẋ|z|ⁿ (Spencer
/// et al. 1997; Ikhouane & Rodellar, "Systems with Hysteresis", Wiley 2007, ch. 2):
/// - loading (ẋ z > 0): ż = δẋ (1 − (γ + β)|z|ⁿ/δ), which saturates at
///   |z|ⁿ = δ/(γ + β) only if γ + β > 0 (otherwise z grows without bound, in finite
///   stroke for n > 1);
/// - unloading from that saturation (ẋ z < 0): ż = ẋ (δ + (γ − β)|z|ⁿ) = 2γδẋ/(γ + β),
///   which turns z back towards zero only if γ ≥ 0 (otherwise |z| grows past the
///   saturation on every reversal and diverges);
/// - δ ≥ 0: with δ < 0 the loop runs backwards (z opposes the stroke), outside the
///   model's use.
///
/// So: δ ≥ 0, γ ≥ 0, γ + β > 0. Refused values name the key and the reason instead of
/// failing later as a step-size underflow.
pub fn bouc_wen_shape(
    path: &str,
    gamma: f64,
    beta: f64,
    delta: f64,
    delta_key: &str,
) -> Result<()> {
    let g = crate::error::require_finite(&format!("{path}.gamma"), gamma)?;
    let b = crate::error::require_finite(&format!("{path}.beta"), beta)?;
    let d = crate::error::require_finite(&format!("{path}.{delta_key}"), delta)?;
    if d < 0.0 {
        return Err(Error::invalid(
            format!("{path}.{delta_key}"),
            format!("must be ≥ 0 (the hysteretic state follows the stroke), got {d}"),
        ));
    }
    if g < 0.0 {
        return Err(Error::invalid(
            format!("{path}.gamma"),
            format!("must be ≥ 0, got {g}: with γ < 0 the hysteretic state z grows past its saturation at every reversal of the stroke and diverges"),
        ));
    }
    if g + b <= 0.0 {
        return Err(Error::invalid(
            format!("{path}.beta"),
            format!("gamma + beta must be > 0, got {g} + {b}: otherwise the hysteretic state z never saturates and grows without bound"),
        ));
    }
    Ok(())
}

/// The Bouc-Wen exponent n: finite and ≥ 1.
pub fn exponent(path: &str, n: f64) -> Result<f64> {
    if n.is_finite() && n >= 1.0 {
        Ok(n)
    } else {
        Err(Error::invalid(
            format!("{path}.n"),
            format!("must be a finite number >= 1, got {n}"),
        ))
    }
}
