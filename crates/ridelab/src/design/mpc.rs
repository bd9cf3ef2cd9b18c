//! The MPC's prediction model: the LQR design discretised at the sample time, with the
//! LQR's P as terminal cost, the linearised model's travel rows as soft constraints and
//! its road columns as the (previewed or unmeasured) disturbance.

use super::lqr::{LqrDesign, LqrWeights};
use crate::analysis::linearize;
use crate::control::mpc::{RoadInput, MAX_HORIZON};
use crate::control::MpcModel;
use crate::error::{require_positive, Error, Result};
use crate::linalg::c2d;
use crate::vehicle::VehicleModel;
use nalgebra::DMatrix;

/// The MPC's settings: sample time T_s (s), horizon N (samples), travel limit (m) and the
/// weight of its slack, force limit (N), and whether the road ahead is previewed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcSettings {
    pub sample_time: f64,
    pub horizon: usize,
    pub travel_max: f64,
    pub slack_weight: f64,
    pub max_force: f64,
    pub preview: bool,
}

/// The prediction model x⁺ = A_d x + B_d u + E_d w (zero-order hold at T_s, w the road
/// height and rate under each wheel) with the stage weights of `lqr`, the road couplings
/// S_x = Σ w_o c_oᵀ d_{w,o}, S_u = Σ w_o d_oᵀ d_{w,o} of the same weighted outputs
/// (`weights`), the LQR's P as terminal cost (the cost-to-go of the unconstrained law),
/// and every `<corner>.travel` row of the linearised model constrained softly.
pub fn design_mpc(
    model: &VehicleModel,
    lqr: &LqrDesign,
    weights: &LqrWeights,
    s: &MpcSettings,
) -> Result<MpcModel> {
    require_positive("sample_time", s.sample_time)?;
    require_positive("travel_max", s.travel_max)?;
    require_positive("slack_weight", s.slack_weight)?;
    require_positive("max_force", s.max_force)?;
    if !(1..=MAX_HORIZON).contains(&s.horizon) {
        return Err(Error::invalid(
            "horizon",
            format!("must be 1 to {MAX_HORIZON} (samples), got {}", s.horizon),
        ));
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
    // The road inputs: each corner's height column, then its rate column if it has one.
    let wheels = model.wheel_positions();
    let mut cols = Vec::new();
    let mut road_inputs = Vec::new();
    for (corner, (_, zc, rc)) in lin.road_columns.iter().enumerate() {
        let (lag, side) = wheels[corner];
        cols.push(*zc);
        road_inputs.push(RoadInput {
            lag,
            side,
            rate: false,
        });
        if let Some(rc) = rc {
            cols.push(*rc);
            road_inputs.push(RoadInput {
                lag,
                side,
                rate: true,
            });
        }
    }
    let nx = lin.a.nrows();
    let (nu, nw) = (lqr.b.ncols(), cols.len());
    let e = DMatrix::from_fn(nx, nw, |i, j| lin.b[(i, cols[j])]);
    let mut be = DMatrix::<f64>::zeros(nx, nu + nw);
    be.view_mut((0, 0), (nx, nu)).copy_from(&lqr.b);
    be.view_mut((0, nu), (nx, nw)).copy_from(&e);
    let (ad, bed) = c2d(&lqr.a, &be, s.sample_time);
    let bd = bed.columns(0, nu).into_owned();
    let ed = bed.columns(nu, nw).into_owned();
    // Road couplings of the weighted outputs (the names were checked by the LQR design).
    let cmd: Vec<usize> = lqr
        .inputs
        .iter()
        .filter_map(|n| lin.inputs.iter().position(|i| i == n))
        .collect();
    let mut sx = DMatrix::<f64>::zeros(nx, nw);
    let mut su = DMatrix::<f64>::zeros(nu, nw);
    for (name, &wt) in &weights.outputs {
        let Some(o) = lin.outputs.iter().position(|c| c == name) else {
            continue;
        };
        let co = lin.c.row(o).transpose();
        let du = DMatrix::from_fn(nu, 1, |j, _| lin.d[(o, cmd[j])]);
        let dw = DMatrix::from_fn(1, nw, |_, j| lin.d[(o, cols[j])]);
        sx += &co * &dw * wt;
        su += &du * &dw * wt;
    }
    Ok(MpcModel {
        ad,
        bd,
        ed,
        q: lqr.q.clone(),
        r: lqr.r.clone(),
        n: lqr.n.clone(),
        sx,
        su,
        p: lqr.solution.p.clone(),
        travel_rows: c,
        travel_max: s.travel_max,
        slack_weight: s.slack_weight,
        u_max: s.max_force,
        horizon: s.horizon,
        sample_time: s.sample_time,
        road_inputs,
        preview: s.preview,
        states: lqr.states.clone(),
        commands: lqr.inputs.clone(),
    })
}
