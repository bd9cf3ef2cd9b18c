//! The MPC's prediction model: the LQR design discretised at the sample time, with the
//! LQR's P as terminal cost and the linearised model's travel rows as soft constraints.

use super::lqr::LqrDesign;
use crate::analysis::linearize;
use crate::control::MpcModel;
use crate::error::{require_positive, Error, Result};
use crate::linalg::c2d;
use crate::vehicle::VehicleModel;
use nalgebra::DMatrix;

/// The MPC's settings: sample time T_s (s), horizon N (samples), travel limit (m) and the
/// weight of its slack, force limit (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcSettings {
    pub sample_time: f64,
    pub horizon: usize,
    pub travel_max: f64,
    pub slack_weight: f64,
    pub max_force: f64,
}

/// The prediction model x⁺ = A_d x + B_d u (zero-order hold at T_s) with the stage
/// weights of `lqr` and its P as terminal cost (the cost-to-go of the unconstrained
/// law), and every `<corner>.travel` row of the linearised model constrained softly.
pub fn design_mpc(model: &VehicleModel, lqr: &LqrDesign, s: &MpcSettings) -> Result<MpcModel> {
    require_positive("sample_time", s.sample_time)?;
    require_positive("travel_max", s.travel_max)?;
    require_positive("slack_weight", s.slack_weight)?;
    require_positive("max_force", s.max_force)?;
    if s.horizon == 0 {
        return Err(Error::invalid("horizon", "must be >= 1 (samples)"));
    }
    let lin = linearize(model)?;
    let rows: Vec<usize> = lin
        .outputs
        .iter()
        .enumerate()
        .filter(|(_, n)| n.ends_with(".travel"))
        .map(|(k, _)| k)
        .collect();
    let c = DMatrix::from_fn(rows.len(), lin.a.nrows(), |i, j| lin.c[(rows[i], j)]);
    let (ad, bd) = c2d(&lqr.a, &lqr.b, s.sample_time);
    Ok(MpcModel {
        ad,
        bd,
        q: lqr.q.clone(),
        r: lqr.r.clone(),
        n: lqr.n.clone(),
        p: lqr.solution.p.clone(),
        travel_rows: c,
        travel_max: s.travel_max,
        slack_weight: s.slack_weight,
        u_max: s.max_force,
        horizon: s.horizon,
        sample_time: s.sample_time,
        states: lqr.states.clone(),
        commands: lqr.inputs.clone(),
    })
}
