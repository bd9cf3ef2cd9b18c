//! Damper elements from their tables: coils, affine parameters, force scale.

use crate::element::{
    Affine, BilinearDamper, BinghamMr, BoucWenMr, Coil, CommandUnit, DamperElement, LinearDamper,
    SpencerMr,
};
use crate::error::{require_finite, require_non_negative, require_positive, Error, Result};
use crate::scenario::schema::*;
use std::sync::Arc;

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
