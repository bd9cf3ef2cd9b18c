//! Validation of a vehicle's T-S model against the vehicle itself: both driven through
//! the ordinary `Runner` by the same road and the same command sweep, compared state by
//! state; the premises along the nonlinear motion checked against the sectors, and the
//! sectors themselves set from the envelope of those motions.

use super::{TsPlant, VehicleTs};
use crate::control::OpenLoopTable;
use crate::error::{Error, Result};
use crate::fuzzy::takagi_sugeno::{TsModel, TsSystem};
use crate::fuzzy::ts_validation::{trace_premises, widen_envelope, ValidationRun};
use crate::sim::{Channel, Plant, Recording, RunSettings, Runner};
use crate::vehicle::VehicleModel;
use crate::TimeTable;

/// The validation runs' integrator (`fuzzy::ts_validation::reference_settings`: DOPRI5
/// at rtol 1e-10, atol 1e-13) with steps of at most 5 ms.
pub fn reference_settings(duration: f64, output_rate: f64) -> RunSettings {
    crate::fuzzy::ts_validation::reference_settings(duration, output_rate, 0.005)
}

/// The command during validation (source study 000's): a slow sweep across each
/// commanded damper's range, v(t) = mid ± 0.45 (max − min) sin(π t), neighbouring
/// commands in opposite phase, as a table with knots every 10 ms sampled every 1 ms, so
/// that the current moves the dampers through their whole range. A command without a
/// range (an actuator) stays at its operating value.
pub fn command_sweep(
    model: &VehicleModel,
    command0: &[f64],
    duration: f64,
) -> Result<OpenLoopTable> {
    let n = (duration / 0.01).ceil() as usize + 1;
    let t: Vec<f64> = (0..n).map(|k| 0.01 * k as f64).collect();
    let mut tables = Vec::new();
    let ranges = command_ranges(model);
    for (k, name) in model.command_names().iter().enumerate() {
        let range = ranges[k];
        let values: Vec<f64> = match range {
            Some((lo, hi)) => {
                let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                t.iter()
                    .map(|s| {
                        0.5 * (lo + hi) + sign * 0.45 * (hi - lo) * (std::f64::consts::PI * s).sin()
                    })
                    .collect()
            }
            None => vec![command0[k]; n],
        };
        tables.push(Some(TimeTable::new(
            t.clone(),
            values,
            &format!("command.{name}"),
        )?));
    }
    OpenLoopTable::new(0.001, tables, model.command_names().to_vec())
}

/// The range [min, max] of each command of `model` (in command order), where the
/// element it drives has one (an MR damper's current range); `None` for an actuator.
pub fn command_ranges(model: &VehicleModel) -> Vec<Option<(f64, f64)>> {
    (0..model.n_commands())
        .map(|k| {
            model
                .vehicle
                .corners
                .iter()
                .zip(model.command_index())
                .find(|(_, ci)| **ci == Some(k))
                .and_then(|(c, _)| c.damper.as_ref().and_then(|d| d.command_range()))
        })
        .collect()
}

/// The vehicle with every state recorded as a channel of its own name (the vehicle's
/// channel table does not name every state, e.g. a lagged actuator's force), then the
/// vehicle's own channels.
pub(crate) struct WithStates<'a> {
    model: &'a VehicleModel,
    channels: Vec<Channel>,
}

impl<'a> WithStates<'a> {
    pub(crate) fn new(model: &'a VehicleModel) -> Self {
        let mut channels: Vec<Channel> = model
            .state_names()
            .iter()
            .map(|s| Channel::new(format!("state.{s}"), "", "state"))
            .collect();
        channels.extend(model.channels().iter().cloned());
        Self { model, channels }
    }
}

impl Plant for WithStates<'_> {
    fn state_names(&self) -> &[String] {
        self.model.state_names()
    }
    fn command_names(&self) -> &[String] {
        self.model.command_names()
    }
    fn initial_state(&self) -> Vec<f64> {
        self.model.initial_state()
    }
    fn rhs(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.model.rhs(t, x, u, dx);
    }
    fn channels(&self) -> &[Channel] {
        &self.channels
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let n = x.len();
        y[..n].copy_from_slice(x);
        self.model.outputs(t, x, u, &mut y[n..]);
    }
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        self.model.breakpoints(t0, t1)
    }
    fn n_events(&self) -> usize {
        self.model.n_events()
    }
    fn events(&self, t: f64, x: &[f64], u: &[f64], g: &mut [f64]) {
        self.model.events(t, x, u, g);
    }
    fn jumps(&self, t0: f64, t1: f64) -> Vec<f64> {
        self.model.jumps(t0, t1)
    }
    fn apply_jump(&self, t: f64, x: &mut [f64]) {
        self.model.apply_jump(t, x);
    }
}

/// The nonlinear vehicle under the command sweep; states recorded as `state.<name>`.
pub(crate) fn nonlinear_run(
    model: &VehicleModel,
    command0: &[f64],
    s: &RunSettings,
) -> Result<Recording> {
    let mut c = command_sweep(model, command0, s.duration)?;
    Runner::run(&WithStates::new(model), &mut c, s)
}

/// The state trajectories of a nonlinear run, in state order.
pub(crate) fn states_of<'r>(model: &VehicleModel, rec: &'r Recording) -> Vec<&'r [f64]> {
    model
        .state_names()
        .iter()
        .map(|n| rec.channel(&format!("state.{n}")).unwrap_or(&[]))
        .collect()
}

/// Premise sectors of the T-S model `ts` from the envelope of the nonlinear runs of
/// `cases` (each the vehicle on one test road, under the command sweep): each premise
/// spans its simulated [min, max] widened by `margin` (relative) of its range on both
/// sides, then clipped to where it can be at all (`TsModel::premise_range`). `ts` may be
/// built on a variant of the vehicle (e.g. other Bouc-Wen constants, no coil lag); its
/// vehicle must have the same states as the cases'.
pub fn envelope_bounds(
    cases: &[&VehicleModel],
    ts: &VehicleTs,
    command0: &[f64],
    duration: f64,
    margin: f64,
) -> Result<Vec<(f64, f64)>> {
    let mut e = envelope(cases, &[ts], command0, duration, margin)?;
    Ok(e.bounds.remove(0))
}

/// What one set of nonlinear runs gives: the sectors of every T-S model asked for, and
/// each vehicle state's peak distance from the first model's operating point,
/// max |x − x*| (the LMIs' state scale).
#[derive(Debug, Clone)]
pub struct Envelope {
    /// Per model (in the order given), its premise sectors.
    pub bounds: Vec<Vec<(f64, f64)>>,
    /// Per vehicle state, max |x − x*| along the runs.
    pub state_peaks: Vec<f64>,
}

/// The nonlinear runs of `cases` once (reference settings, 1 kHz), with the premise
/// envelopes of every model in `models` along them (as [`envelope_bounds`]) and the
/// state peaks about `models[0]`'s operating point.
pub fn envelope(
    cases: &[&VehicleModel],
    models: &[&VehicleTs],
    command0: &[f64],
    duration: f64,
    margin: f64,
) -> Result<Envelope> {
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(Error::invalid("bounds.margin", "must be finite and ≥ 0"));
    }
    if cases.is_empty() {
        return Err(Error::invalid("tests", "needs at least one test input"));
    }
    let Some(first) = models.first() else {
        return Err(Error::invalid("model", "needs a T-S model"));
    };
    let (x_star, _) = first.operating_point();
    let mut lo: Vec<Vec<f64>> = models
        .iter()
        .map(|t| vec![f64::INFINITY; t.premises().len()])
        .collect();
    let mut hi: Vec<Vec<f64>> = models
        .iter()
        .map(|t| vec![f64::NEG_INFINITY; t.premises().len()])
        .collect();
    let mut peaks = vec![0.0f64; x_star.len()];
    for m in cases {
        for t in models {
            same_states(m, t)?;
        }
        let rec = nonlinear_run(m, command0, &reference_settings(duration, 1000.0))?;
        let cols = states_of(m, &rec);
        for k in 0..rec.t.len() {
            let x: Vec<f64> = cols
                .iter()
                .map(|c| c.get(k).copied().unwrap_or(0.0))
                .collect();
            for (p, (v, s)) in peaks.iter_mut().zip(x.iter().zip(x_star)) {
                *p = p.max((v - s).abs());
            }
            for (i, t) in models.iter().enumerate() {
                for (j, v) in t.premises_at(&x).iter().enumerate() {
                    lo[i][j] = lo[i][j].min(*v);
                    hi[i][j] = hi[i][j].max(*v);
                }
            }
        }
    }
    let bounds = models
        .iter()
        .enumerate()
        .map(|(i, t)| widen_envelope(&lo[i], &hi[i], margin, |j| t.premise_range(j)))
        .collect();
    Ok(Envelope {
        bounds,
        state_peaks: peaks,
    })
}

/// The premises of `ts` are read from the nonlinear vehicle's state vector, so the two
/// vehicles must name the same states in the same order.
fn same_states(model: &VehicleModel, ts: &VehicleTs) -> Result<()> {
    if model.state_names() != ts.vehicle().state_names() {
        return Err(Error::invalid(
            "model",
            format!(
                "the T-S model's vehicle has the states {:?}, the simulated vehicle {:?}",
                ts.vehicle().state_names(),
                model.state_names()
            ),
        ));
    }
    Ok(())
}

/// The vehicle `model` (on one test road) and the T-S model `ts` (its `system`, built
/// on the same vehicle or a variant of it) side by side under the command sweep: the
/// states of `ts` and the accelerations both record, compared by name, and the premises
/// along the nonlinear motion with their exits from `system`'s sectors. The T-S plant
/// runs on `model`'s road.
pub fn validate_case(
    model: &VehicleModel,
    ts: &VehicleTs,
    system: &TsSystem,
    command0: &[f64],
    duration: f64,
    output_rate: f64,
) -> Result<ValidationRun> {
    same_states(model, ts)?;
    let ts = ts.on_road_of(model)?;
    let settings = reference_settings(duration, output_rate);
    let nl = nonlinear_run(model, command0, &settings)?;
    let plant = TsPlant::new(&ts, system);
    let mut c = command_sweep(model, command0, duration)?;
    let tr = Runner::run(&plant, &mut c, &settings)?;
    let mut names: Vec<String> = plant.state_names().to_vec();
    names.extend(
        plant
            .channels()
            .iter()
            .map(|c| c.name.clone())
            .filter(|n| n.ends_with("_acc") && nl.channel(n).is_some()),
    );
    let col = |r: &Recording, n: &str| r.channel(n).map(<[f64]>::to_vec).unwrap_or_default();
    let nonlinear: Vec<Vec<f64>> = names
        .iter()
        .map(|n| {
            nl.channel(&format!("state.{n}"))
                .map(<[f64]>::to_vec)
                .unwrap_or_else(|| col(&nl, n))
        })
        .collect();
    let tsd: Vec<Vec<f64>> = names.iter().map(|n| col(&tr, n)).collect();
    let nl_states = states_of(model, &nl);
    let nx = nl_states.len();
    let trace = trace_premises(system, &nl.t, |k| {
        let x: Vec<f64> = (0..nx).map(|j| nl_states[j][k]).collect();
        ts.premises_at(&x)
    });
    Ok(ValidationRun {
        t: nl.t.clone(),
        names,
        nonlinear,
        ts: tsd,
        premise_names: system.premises.iter().map(|p| p.name.clone()).collect(),
        premises: trace.values,
        exits: trace.exits,
    })
}
