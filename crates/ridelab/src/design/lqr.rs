//! LQR design for the linear vehicle models: output and state weights turned into the
//! (Q, R, N) of the Riccati equation, solved with its verification.

use crate::analysis::linear::{linearize, LinearModel};
use crate::error::{Error, Result};
use crate::linalg::{care, CareSolution};
use crate::sim::Plant;
use crate::vehicle::VehicleModel;
use nalgebra::DMatrix;
use std::collections::BTreeMap;

/// Weights of J = ∫ (Σ w_o y_o² + Σ w_s x_s² + ρ Σ u²) dt: outputs by channel name
/// (e.g. `body.heave_acc` in (m/s²)⁻², `wheel.travel` in m⁻², `wheel.tire_force` in N⁻²),
/// states by state name, and ρ (N⁻²) on every actuator force. All ≥ 0, ρ > 0 unless an
/// output weight already makes R positive definite.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LqrWeights {
    pub outputs: BTreeMap<String, f64>,
    pub states: BTreeMap<String, f64>,
    pub input: f64,
}

/// An LQR design: the model it was made for and the solved Riccati equation, u = −K x.
#[derive(Debug, Clone)]
pub struct LqrDesign {
    pub states: Vec<String>,
    /// Command inputs (`<c>.command`, actuator forces in N).
    pub inputs: Vec<String>,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub q: DMatrix<f64>,
    pub r: DMatrix<f64>,
    pub n: DMatrix<f64>,
    pub solution: CareSolution,
}

/// Output weights w on y = C x + D u add Cᵀ w C to Q, Cᵀ w D to N and Dᵀ w D to R
/// (an acceleration depends on the actuator force directly, hence the cross term).
/// `path` names the weights' table in errors.
pub fn design_lqr(model: &VehicleModel, w: &LqrWeights, path: &str) -> Result<LqrDesign> {
    let lin: LinearModel = linearize(model)?;
    let cmd: Vec<usize> = lin
        .inputs
        .iter()
        .enumerate()
        .filter(|(_, n)| model.command_names().contains(n))
        .map(|(k, _)| k)
        .collect();
    if cmd.is_empty() {
        return Err(Error::invalid(path, "LQR needs actuators (vehicle.corners.<id>.actuator); this vehicle has no commanded force"));
    }
    let nx = lin.a.nrows();
    let nu = cmd.len();
    let b = DMatrix::from_fn(nx, nu, |i, j| lin.b[(i, cmd[j])]);
    let mut q = DMatrix::<f64>::zeros(nx, nx);
    let mut r = DMatrix::<f64>::identity(nu, nu) * w.input;
    let mut n = DMatrix::<f64>::zeros(nx, nu);
    if !(w.input.is_finite() && w.input >= 0.0) {
        return Err(Error::invalid(
            format!("{path}.input_weight"),
            format!("must be a finite number >= 0, got {}", w.input),
        ));
    }
    for (name, &wt) in &w.outputs {
        let at = format!("{path}.outputs.{name}");
        if !(wt.is_finite() && wt >= 0.0) {
            return Err(Error::invalid(
                at,
                format!("must be a finite number >= 0, got {wt}"),
            ));
        }
        let o = lin.outputs.iter().position(|c| c == name).ok_or_else(|| {
            Error::invalid(
                &at,
                "unknown output channel (see channels.json of a run for the names)",
            )
        })?;
        let c = lin.c.row(o).into_owned();
        let d = DMatrix::from_fn(1, nu, |_, j| lin.d[(o, cmd[j])]);
        q += c.transpose() * &c * wt;
        n += c.transpose() * &d * wt;
        r += d.transpose() * &d * wt;
    }
    for (name, &wt) in &w.states {
        let at = format!("{path}.states.{name}");
        if !(wt.is_finite() && wt >= 0.0) {
            return Err(Error::invalid(
                at,
                format!("must be a finite number >= 0, got {wt}"),
            ));
        }
        let s = lin.states.iter().position(|c| c == name).ok_or_else(|| {
            Error::invalid(
                &at,
                format!("unknown state; allowed: {}", lin.states.join(", ")),
            )
        })?;
        q[(s, s)] += wt;
    }
    // R must be positive definite (u = −R⁻¹(Bᵀ P + Nᵀ) x): with ρ = 0 only output weights
    // on channels that feed the force through (D ≠ 0) make it so, and rarely for every
    // actuator.
    let r_eig = r.clone().symmetric_eigen().eigenvalues;
    let (r_min, r_max) = r_eig.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &e| {
        (lo.min(e), hi.max(e))
    });
    if !(r_min > 1e-12 * r_max && r_min > 0.0) {
        // Weights spanning too many decades make R singular in double precision (a
        // 1e300 weight on an acceleration beside ρ = 1e-6): name the extreme one.
        if let Some((key, span)) = widest_weight(w, path) {
            return Err(Error::invalid(
                key,
                format!("R (the weight on the {nu} actuator forces) is singular in double precision; {span}"),
            ));
        }
        return Err(Error::invalid(
            format!("{path}.input_weight"),
            format!(
                "is {}, and the output weights leave R (the weight on the {nu} actuator forces) singular where the Riccati solution needs it positive definite; allowed: > 0",
                crate::number::format(w.input)
            ),
        ));
    }
    let solution = care(&lin.a, &b, &q, &r, &n).map_err(|e| match e {
        Error::Linalg(m) => match widest_weight(w, path) {
            Some((key, span)) => Error::invalid(key, format!("{m}; {span}")),
            None => Error::invalid(path, m),
        },
        other => other,
    })?;
    Ok(LqrDesign {
        states: lin.states.clone(),
        inputs: cmd.iter().map(|&k| lin.inputs[k].clone()).collect(),
        a: lin.a.clone(),
        b,
        q,
        r,
        n,
        solution,
    })
}

/// When a Riccati solve fails on weights spanning more than 1e12 (e.g. one output weight
/// of 1e300 beside ρ = 1e-6), the weight farthest (in decades) from the median of all
/// nonzero weights, and a sentence giving the span; `None` for a narrower span, where
/// the failure is the model's (not stabilisable or not detectable).
fn widest_weight(w: &LqrWeights, path: &str) -> Option<(String, String)> {
    let mut all: Vec<(String, f64)> = Vec::new();
    if w.input > 0.0 {
        all.push((format!("{path}.input_weight"), w.input));
    }
    all.extend(
        w.outputs
            .iter()
            .map(|(k, &v)| (format!("{path}.outputs.{k}"), v)),
    );
    all.extend(
        w.states
            .iter()
            .map(|(k, &v)| (format!("{path}.states.{k}"), v)),
    );
    widest(&all, "weights")
}

/// Of keyed positive values (`what`: "weights", "noise intensities") spanning more than
/// 1e12, the key farthest in decades from their median, and a sentence giving the span;
/// `None` for a narrower span. Zeros are ignored.
pub(crate) fn widest(values: &[(String, f64)], what: &str) -> Option<(String, String)> {
    let all: Vec<&(String, f64)> = values.iter().filter(|(_, v)| *v > 0.0).collect();
    let lo = all.iter().min_by(|a, b| a.1.total_cmp(&b.1))?;
    let hi = all.iter().max_by(|a, b| a.1.total_cmp(&b.1))?;
    if hi.1 / lo.1 <= 1e12 {
        return None;
    }
    let mut logs: Vec<f64> = all.iter().map(|(_, v)| v.log10()).collect();
    logs.sort_by(f64::total_cmp);
    let median = logs[logs.len() / 2];
    let far = all.iter().max_by(|a, b| {
        (a.1.log10() - median)
            .abs()
            .total_cmp(&(b.1.log10() - median).abs())
    })?;
    let f = crate::number::format;
    Some((
        far.0.clone(),
        format!(
            "the {what} span {} ({}) to {} ({}), too wide for a Riccati solve in double precision; allowed: {what} within 1e12 of each other (rescale or drop {})",
            f(lo.1),
            lo.0,
            f(hi.1),
            hi.0,
            far.0
        ),
    ))
}
