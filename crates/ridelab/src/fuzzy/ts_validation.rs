//! What every T-S validation shares: the run record ([`ValidationRun`]), premises traced
//! against their sectors, sectors from a simulated envelope, the reference integrator,
//! and the free responses of a model written in TOML (`validate_affine`). A vehicle's
//! T-S model is validated against the vehicle itself in `ts::validate`.

use super::takagi_sugeno::{SectorExit, TsModel, TsSystem};
use crate::control::Passive;
use crate::error::Result;
use crate::sim::{Channel, Dopri5Settings, Method, Plant, RunSettings, Runner};

/// One validation run: both models' recordings and where the premises left their sectors.
pub struct ValidationRun {
    pub t: Vec<f64>,
    /// Channels both models have: the T-S states and the accelerations both record.
    pub names: Vec<String>,
    pub nonlinear: Vec<Vec<f64>>,
    pub ts: Vec<Vec<f64>>,
    /// Premise values along the nonlinear motion (`premise.<name>`), for plots and bounds.
    pub premise_names: Vec<String>,
    pub premises: Vec<Vec<f64>>,
    /// First exit time and largest exit of each premise that left its sector.
    pub exits: Vec<(f64, SectorExit)>,
}

/// The premises along a recorded motion, checked against the sectors of a T-S model.
pub struct PremiseTrace {
    /// `values[j][k]`: premise j at sample k.
    pub values: Vec<Vec<f64>>,
    /// Per premise that left its sector: the first time, and its largest exit.
    pub exits: Vec<(f64, SectorExit)>,
    /// Samples at which some premise was outside.
    pub outside_samples: usize,
}

/// Evaluates θ at every sample time (`theta_at(k)`) and checks it against `ts`'s sectors.
pub fn trace_premises(
    ts: &TsSystem,
    t: &[f64],
    theta_at: impl Fn(usize) -> Vec<f64>,
) -> PremiseTrace {
    let mut tr = PremiseTrace {
        values: vec![Vec::with_capacity(t.len()); ts.premises.len()],
        exits: Vec::new(),
        outside_samples: 0,
    };
    for (k, &tk) in t.iter().enumerate() {
        let theta = theta_at(k);
        for (j, v) in theta.iter().enumerate() {
            tr.values[j].push(*v);
        }
        let outside = ts.memberships(&theta).1;
        tr.outside_samples += usize::from(!outside.is_empty());
        for e in outside {
            match tr.exits.iter_mut().find(|(_, x)| x.premise == e.premise) {
                Some((_, x)) if e.by > x.by => *x = e,
                Some(_) => {}
                None => tr.exits.push((tk, e)),
            }
        }
    }
    tr
}

/// Sectors from a simulated envelope [lo_j, hi_j]: each widened by `margin` (relative) of
/// its range on both sides, then clipped to `range(j)`, where premise j can be at all. A
/// premise that never moves still gets a sector of nonzero width.
pub fn widen_envelope(
    lo: &[f64],
    hi: &[f64],
    margin: f64,
    range: impl Fn(usize) -> (f64, f64),
) -> Vec<(f64, f64)> {
    (0..lo.len())
        .map(|j| {
            let floor = 1e-6 * lo[j].abs().max(hi[j].abs()).max(1.0);
            let r = (hi[j] - lo[j]).max(floor);
            let (pmin, pmax) = range(j);
            let w = (margin * r).max(floor);
            ((lo[j] - w).max(pmin), (hi[j] + w).min(pmax))
        })
        .collect()
}

/// ẋ = f(x) from x₀, recorded at `output_rate` (DOPRI5, rtol 1e-10, atol 1e-13).
struct Free<'a> {
    f: &'a (dyn Fn(&[f64]) -> Vec<f64> + Sync),
    x0: &'a [f64],
    names: Vec<String>,
    channels: Vec<Channel>,
}

impl Plant for Free<'_> {
    fn state_names(&self) -> &[String] {
        &self.names
    }
    fn command_names(&self) -> &[String] {
        &[]
    }
    fn initial_state(&self) -> Vec<f64> {
        self.x0.to_vec()
    }
    fn rhs(&self, _t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
        dx.copy_from_slice(&(self.f)(x));
    }
    fn channels(&self) -> &[Channel] {
        &self.channels
    }
    fn outputs(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y.copy_from_slice(x);
    }
    fn breakpoints(&self, _t0: f64, _t1: f64) -> Vec<f64> {
        Vec::new()
    }
}

/// Free response ẋ = f(x) from `x0` (states recorded as channels).
pub fn free_response(
    f: &(dyn Fn(&[f64]) -> Vec<f64> + Sync),
    names: &[String],
    x0: &[f64],
    duration: f64,
    output_rate: f64,
) -> Result<crate::sim::Recording> {
    let plant = Free {
        f,
        x0,
        names: names.to_vec(),
        channels: names
            .iter()
            .map(|n| Channel::new(n.clone(), "", ""))
            .collect(),
    };
    let settings = reference_settings(duration, output_rate, duration / 100.0);
    Runner::run(&plant, &mut Passive, &settings)
}

/// The validation runs' integrator: DOPRI5 at rtol 1e-10, atol 1e-13, so that integration
/// error sits far below the 1e-6 exactness bar the T-S comparison is held to.
pub fn reference_settings(duration: f64, output_rate: f64, max_step: f64) -> RunSettings {
    RunSettings {
        duration,
        output_rate,
        method: Method::Dopri5(Dopri5Settings {
            rtol: 1e-10,
            atol: 1e-13,
            max_step,
        }),
    }
}

/// A model written as `AffineModel` against its T-S model: free responses from `x0` with
/// u = 0, w = 0, compared state by state; sector exits along the nonlinear motion.
pub fn validate_affine(
    model: &super::affine_model::AffineModel,
    ts: &TsSystem,
    x0: &[f64],
    duration: f64,
    output_rate: f64,
) -> Result<ValidationRun> {
    let names = model.states();
    let (m, nw) = (model.inputs().len(), model.disturbances().len());
    let (u, w) = (vec![0.0; m], vec![0.0; nw]);
    let nl_f = |x: &[f64]| model.rhs(x, &u, &w);
    let ts_f = |x: &[f64]| ts.rhs(&model.premise_values(x, &u), x, &u, &w);
    let nl = free_response(&nl_f, &names, x0, duration, output_rate)?;
    let tr = free_response(&ts_f, &names, x0, duration, output_rate)?;
    let premise_names: Vec<String> = model.premises().into_iter().map(|p| p.name).collect();
    let trace = trace_premises(ts, &nl.t, |k| {
        let x: Vec<f64> = nl.data.iter().map(|c| c[k]).collect();
        model.premise_values(&x, &u)
    });
    Ok(ValidationRun {
        t: nl.t,
        names,
        nonlinear: nl.data,
        ts: tr.data,
        premise_names,
        premises: trace.values,
        exits: trace.exits,
    })
}
