//! PDC synthesis on a vehicle's T-S model (`ridelab ts synthesize` on a study with
//! `[model] type = "vehicle"`, docs/takagi-sugeno.md, "Synthesis"): the design model is
//! the validated T-S model with `synthesis.design_bounds` replacing some sectors; the
//! LMIs are scaled by each state's peak along the nonlinear test runs; then every test
//! road is driven in closed loop through the ordinary Runner: fixed commands at both ends
//! of the range (passive-off, passive-on), on-off skyhook, and the PDC law on the vehicle
//! (commands clamped to the range) and on the T-S model (unclamped, where the guarantee
//! applies).
//!
//! No state index is written here: states, commands and performance outputs are the
//! simulator's, found by name (`VehicleTs`, `Signature`).

use crate::control::{
    CommandLaw, Constant, Controller, DesiredForce, ForceLaw, PdcController, SemiActive,
};
use crate::error::{require_positive, Error, Result};
use crate::fuzzy::takagi_sugeno::{build, TsModel, TsSystem};
use crate::fuzzy::ts_spec::{override_bounds, SynthesisSpec};
use crate::lmi::pdc::InputBound;
use crate::lmi::{synthesize as solve, PdcDesign, PdcProblem, PdcSpec, Performance, SdpSettings};
use crate::scenario::build::commanded_dampers;
use crate::sim::Plant;
use crate::ts::closed_loop::{self, ClosedLoop, Experiment, LoopPlant};
use crate::ts::study::VehicleTsStudy;
use crate::ts::validate::command_ranges;
use crate::ts::VehicleTs;
use crate::vehicle::VehicleModel;

/// A PDC design on a vehicle's T-S model and its closed loops.
pub struct TsSynthesis {
    pub spec: SynthesisSpec,
    pub problem: PdcProblem,
    /// The LMI solution: gains in rule order, X, P, γ, status and its verification.
    pub design: PdcDesign,
    /// The design model: the validated T-S model on the design sectors.
    pub model: VehicleTs,
    /// Its vertex systems (what `controller.json` holds as `design_model`).
    pub system: TsSystem,
    /// |ũ| bound of `synthesis.input_bound`, when set.
    pub input_limit: Option<f64>,
    /// The LMI state scale: each state's peak |x − x*| over the nonlinear test runs.
    pub state_scale: Vec<f64>,
    /// The controller's sample time (s).
    pub sample_time: f64,
    /// Per test (in file order): the closed loops; empty unless the design is feasible.
    pub closed_loops: Vec<(String, Vec<ClosedLoop>)>,
}

/// The synthesis of `study` (its `[synthesis]` table is required).
pub fn synthesize(study: &VehicleTsStudy) -> Result<TsSynthesis> {
    let Some(syn) = study.spec.synthesis.clone() else {
        return Err(Error::invalid(
            "synthesis",
            "is required for `ts synthesize` (problem, performance, ...)",
        ));
    };
    let problem = syn.problem;
    let v = &study.spec.validation;
    let rate = syn.sample_rate.unwrap_or(1000.0);
    if !(rate.is_finite() && rate * v.duration >= 10.0 && rate <= 1e6) {
        return Err(Error::invalid(
            "synthesis.sample_rate",
            format!(
                "must give at least 10 samples over the {} s run and at most 10⁶ Hz, got {rate}",
                v.duration
            ),
        ));
    }
    let dt = 1.0 / rate;
    // The design model: the validated sectors, with `design_bounds` replacing some.
    let names: Vec<String> = study.model.premises().into_iter().map(|p| p.name).collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut bounds = study.bounds.clone();
    override_bounds(
        &refs,
        &mut bounds,
        &syn.design_bounds,
        "synthesis.design_bounds",
    )?;
    let model = study.model.clone().with_bounds(&bounds)?;
    let system = build(&model)?;
    let weights: Vec<(String, f64)> = syn
        .performance
        .iter()
        .map(|p| (p.output.clone(), p.weight))
        .collect();
    let performance = if weights.is_empty() {
        None
    } else {
        Some(Performance::from_outputs(&model, &system, &weights)?)
    };
    let state_scale = match &syn.state_scale {
        Some(s) => {
            if s.len() != system.states.len() || s.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(Error::invalid(
                    "synthesis.state_scale",
                    format!(
                        "needs {} finite values > 0, one per state ({})",
                        system.states.len(),
                        system.states.join(", ")
                    ),
                ));
            }
            s.clone()
        }
        None => state_peaks(study, &model)?,
    };
    let input_limit = if syn.input_bound {
        Some(input_limit(&study.cases[0].1.model, &study.command0, &syn)?)
    } else {
        None
    };
    let n = system.states.len();
    let input_bound = input_limit.map(|limit| InputBound {
        limit,
        points: (0..n)
            .map(|k| {
                let mut p = vec![0.0; n];
                p[k] = state_scale[k];
                p
            })
            .collect(),
    });
    let spec = PdcSpec {
        problem,
        decay_rate: syn.decay_rate,
        performance,
        input_bound,
        margin: None,
        state_scale: Some(state_scale.clone()),
        fixed_gamma: None,
        refine_gamma: syn.refine_gamma.unwrap_or(true),
        settings: SdpSettings::default(),
    };
    let design = solve(&system, &spec)?;
    let mut out = TsSynthesis {
        spec: syn,
        problem,
        design,
        model,
        system,
        input_limit,
        state_scale,
        sample_time: dt,
        closed_loops: Vec::new(),
    };
    if out.design.status == crate::lmi::pdc::PdcStatus::Feasible {
        out.closed_loops = closed_loops(study, &out, &weights)?;
    }
    Ok(out)
}

/// Each T-S state's peak |x − x*| over the nonlinear runs of the tests (the envelope
/// runs of the study, recorded at 1 kHz); a state the tests never move keeps its own
/// unit.
fn state_peaks(study: &VehicleTsStudy, model: &VehicleTs) -> Result<Vec<f64>> {
    Ok(model
        .state_indices()
        .iter()
        .map(|&k| study.state_peaks.get(k).copied().unwrap_or(0.0))
        .map(|p| if p > 1e-12 { p } else { 1.0 })
        .collect())
}

/// |ũ| ≤ limit for `input_bound`: `synthesis.input_limit`, or the largest offset every
/// command can take inside its range, min_k min(max_k − u*_k, u*_k − min_k).
fn input_limit(model: &VehicleModel, command0: &[f64], syn: &SynthesisSpec) -> Result<f64> {
    if let Some(l) = syn.input_limit {
        return require_positive("synthesis.input_limit", l);
    }
    let mut limit = f64::INFINITY;
    for (k, r) in command_ranges(model).into_iter().enumerate() {
        let name = &model.command_names()[k];
        let Some((lo, hi)) = r else {
            return Err(Error::invalid(
                "synthesis.input_limit",
                format!("is required: the command `{name}` has no range to take the bound from"),
            ));
        };
        limit = limit.min((hi - command0[k]).min(command0[k] - lo));
    }
    if !(limit > 0.0 && limit.is_finite()) {
        return Err(Error::invalid(
            "model.operating_command",
            format!(
                "is at an end of a command range, so input_bound leaves no command \
                 ({limit}); allowed: strictly inside every range"
            ),
        ));
    }
    Ok(limit)
}

/// The closed loops of a feasible design on every test road.
fn closed_loops(
    study: &VehicleTsStudy,
    s: &TsSynthesis,
    performance: &[(String, f64)],
) -> Result<Vec<(String, Vec<ClosedLoop>)>> {
    let v = &study.spec.validation;
    let ex = Experiment {
        duration: v.duration,
        output_rate: v.output_rate,
        performance: performance.to_vec(),
    };
    let u_star = study.command0.clone();
    let x_star = s.model.state_operating_point();
    let mut out = Vec::new();
    for (case, scen) in &study.cases {
        let m = &scen.model;
        let ranges = command_ranges(m);
        let names = m.command_names().to_vec();
        let dampers: Option<Vec<(f64, f64)>> = ranges.iter().copied().collect();
        // The PDC law's range applies to the offset ũ = u − u*.
        let offsets: Vec<(f64, f64)> = ranges
            .iter()
            .zip(&u_star)
            .map(|(r, u)| {
                r.map_or((f64::NEG_INFINITY, f64::INFINITY), |(lo, hi)| {
                    (lo - u, hi - u)
                })
            })
            .collect();
        let pdc = |clamp: bool| -> Result<Box<dyn Controller>> {
            Ok(Box::new(
                PdcController::new(
                    "pdc",
                    s.model.clone(),
                    s.system.clone(),
                    s.design.gains.clone(),
                    s.sample_time,
                    Some(offsets.clone()),
                    clamp,
                )?
                .with_operating_point(&x_star, &u_star)?,
            ))
        };
        let mut runs: Vec<(String, LoopPlant, Box<dyn Controller>)> = Vec::new();
        if let Some(r) = &dampers {
            let lo = r.iter().map(|x| x.0).collect();
            let hi = r.iter().map(|x| x.1).collect();
            runs.push((
                "passive-off".into(),
                LoopPlant::Nonlinear,
                Box::new(Constant::new(s.sample_time, lo, names.clone())?),
            ));
            runs.push((
                "passive-on".into(),
                LoopPlant::Nonlinear,
                Box::new(Constant::new(s.sample_time, hi, names.clone())?),
            ));
            runs.push((
                "skyhook".into(),
                LoopPlant::Nonlinear,
                skyhook(m, s.sample_time)?,
            ));
        }
        runs.push(("pdc".into(), LoopPlant::Nonlinear, pdc(true)?));
        runs.push(("pdc".into(), LoopPlant::Ts, pdc(false)?));
        let mut per = Vec::new();
        for (label, plant, mut c) in runs {
            per.push(closed_loop::run(
                &label,
                m,
                &s.model,
                &s.system,
                plant,
                c.as_mut(),
                &ex,
            )?);
        }
        out.push((case.clone(), per));
    }
    Ok(out)
}

/// On-off skyhook on every commanded damper (Karnopp, Crosby & Harwood 1974): the top of
/// the range when the body velocity above the damper and the damper's rate have the same
/// sign (the damper force then opposes the body motion), the bottom otherwise. With the
/// on-off command law only the sign of the skyhook force matters, so c_sky = 1 N·s/m.
fn skyhook(m: &VehicleModel, dt: f64) -> Result<Box<dyn Controller>> {
    let corners = commanded_dampers(&m.vehicle, m.command_index(), "skyhook")?;
    let laws: Vec<Box<dyn DesiredForce>> = corners
        .iter()
        .map(|_| Box::new(ForceLaw::Skyhook { c_sky: 1.0 }) as Box<dyn DesiredForce>)
        .collect();
    Ok(Box::new(SemiActive::new(
        "skyhook",
        dt,
        laws,
        CommandLaw::OnOff,
        corners,
    )))
}
