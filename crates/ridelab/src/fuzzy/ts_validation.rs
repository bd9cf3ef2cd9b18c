//! Side-by-side simulation of a nonlinear model and its T-S model on test inputs (source
//! study 000: a 0.04 m bump and a sine, rear input delayed by the wheelbase).

use super::halfcar_mr::HalfCarMr;
use super::takagi_sugeno::{SectorExit, TsModel, TsSystem};
use crate::control::Passive;
use crate::error::Result;
use crate::sim::{Channel, Dopri5Settings, Method, Plant, RunSettings, Runner};
use std::f64::consts::PI;

/// A test input: road heights at the front and rear wheels and the coil commands, as
/// functions of time, with the times where they are not smooth.
#[derive(Debug, Clone, PartialEq)]
pub enum TestInput {
    /// z_r = (h/2)(1 − cos(2π (t − t₀)/T)) on [t₀, t₀ + T] at the front from `t_front`, at
    /// the rear from `t_rear` (study 000: h = 0.04 m, 0.5 s and 3.0 s).
    Bump {
        height: f64,
        t_front: f64,
        t_rear: f64,
        width: f64,
    },
    /// z_r = A sin(2π f t) at the front, the same delayed by `delay` at the rear.
    Sine {
        amplitude: f64,
        frequency: f64,
        delay: f64,
    },
}

impl TestInput {
    pub fn road(&self, t: f64) -> [f64; 2] {
        match *self {
            TestInput::Bump {
                height,
                t_front,
                t_rear,
                width,
            } => {
                let b = |t0: f64| {
                    let s = (t - t0) / width;
                    if (0.0..=1.0).contains(&s) {
                        0.5 * height * (1.0 - (2.0 * PI * s).cos())
                    } else {
                        0.0
                    }
                };
                [b(t_front), b(t_rear)]
            }
            TestInput::Sine {
                amplitude,
                frequency,
                delay,
            } => {
                let s = |t: f64| {
                    if t >= 0.0 {
                        amplitude * (2.0 * PI * frequency * t).sin()
                    } else {
                        0.0
                    }
                };
                [s(t), s(t - delay)]
            }
        }
    }
    pub fn breakpoints(&self) -> Vec<f64> {
        match *self {
            TestInput::Bump {
                t_front,
                t_rear,
                width,
                ..
            } => vec![t_front, t_front + width, t_rear, t_rear + width],
            TestInput::Sine { delay, .. } => vec![delay],
        }
    }
}

/// The coil commands during validation, as offsets from the nominal current: a slow sweep
/// across the current range, so that the current moves the dampers through their whole
/// range: i_cmd = mid ± 0.45 (i_max − i_min) sin(π t), front and rear in opposite phase.
pub fn command(model: &HalfCarMr, t: f64) -> [f64; 2] {
    let (lo, hi) = model.current_range;
    let mid = 0.5 * (lo + hi);
    let half = 0.45 * (hi - lo);
    let i0 = model.nominal_current;
    [
        mid + half * (PI * t).sin() - i0,
        mid - half * (PI * t).sin() - i0,
    ]
}

/// The nonlinear model, or a T-S model (`design` with its rules) driven by the same road
/// and commands. The design may have fewer states (the paper variant has no coil states).
struct Ode<'a> {
    model: &'a HalfCarMr,
    design: Option<(&'a dyn TsModel, &'a TsSystem)>,
    input: &'a TestInput,
    names: Vec<String>,
    channels: Vec<Channel>,
}

impl Ode<'_> {
    fn premises(&self, x: &[f64], u: &[f64]) -> Vec<f64> {
        match self.design {
            Some((d, _)) => d.premise_values(x, u),
            None => self.model.premise_values(x, u),
        }
    }
}

impl Plant for Ode<'_> {
    fn state_names(&self) -> &[String] {
        &self.names
    }
    fn command_names(&self) -> &[String] {
        &[]
    }
    fn initial_state(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.names.len()];
        if x.len() == 12 {
            let c = command(self.model, 0.0);
            x[10] = c[0];
            x[11] = c[1];
        }
        x
    }
    fn rhs(&self, t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
        let (w, u) = (self.input.road(t), command(self.model, t));
        let f = match self.design {
            Some((d, ts)) => ts.rhs(&d.premise_values(x, &u), x, &u, &w),
            None => self.model.rhs(x, &u, &w),
        };
        dx.copy_from_slice(&f);
    }
    fn channels(&self) -> &[Channel] {
        &self.channels
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let n = x.len();
        let mut dx = vec![0.0; n];
        self.rhs(t, x, u, &mut dx);
        y[..n].copy_from_slice(x);
        y[n] = dx[4];
        y[n + 1] = dx[5];
        let th = self.premises(x, &command(self.model, t));
        y[n + 2..n + 2 + th.len()].copy_from_slice(&th);
    }
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        self.input
            .breakpoints()
            .into_iter()
            .filter(|&t| t > t0 && t < t1)
            .collect()
    }
}

/// One validation run: both models' recordings and where the premises left their sectors.
pub struct ValidationRun {
    pub t: Vec<f64>,
    /// Channels both models have: the states, `body.heave_acc`, `body.pitch_acc`.
    pub names: Vec<String>,
    pub nonlinear: Vec<Vec<f64>>,
    pub ts: Vec<Vec<f64>>,
    /// Premise values along the nonlinear motion (`premise.<name>`), for plots and bounds.
    pub premise_names: Vec<String>,
    pub premises: Vec<Vec<f64>>,
    /// First exit time and largest exit of each premise that left its sector.
    pub exits: Vec<(f64, SectorExit)>,
}

/// Recorded channels of a model: its states, `body.heave_acc`, `body.pitch_acc`, and
/// `premise.<name>` for each premise.
fn channel_names(design: &dyn TsModel) -> Vec<String> {
    let mut names = design.states();
    names.push("body.heave_acc".into());
    names.push("body.pitch_acc".into());
    names.extend(
        design
            .premises()
            .into_iter()
            .map(|p| format!("premise.{}", p.name)),
    );
    names
}

/// One DOPRI5 run (rtol 1e-10, atol 1e-13, max step 5 ms) of the nonlinear model
/// (`design = None`) or of a T-S model.
fn simulate(
    model: &HalfCarMr,
    design: Option<(&dyn TsModel, &TsSystem)>,
    input: &TestInput,
    duration: f64,
    output_rate: f64,
) -> Result<crate::sim::Recording> {
    let names = match design {
        Some((d, _)) => channel_names(d),
        None => channel_names(model),
    };
    let channels: Vec<Channel> = names
        .iter()
        .map(|n| Channel::new(n.clone(), "", ""))
        .collect();
    let settings = reference_settings(duration, output_rate, 0.005);
    let plant = Ode {
        model,
        design,
        input,
        names: design.map_or_else(|| model.states(), |(d, _)| d.states()),
        channels,
    };
    Runner::run(&plant, &mut Passive, &settings)
}

/// Simulates the nonlinear model and its T-S model (DOPRI5, rtol 1e-10) on `input`.
pub fn validate(
    model: &HalfCarMr,
    ts: &TsSystem,
    input: &TestInput,
    duration: f64,
    output_rate: f64,
) -> Result<ValidationRun> {
    validate_design(model, model, ts, input, duration, output_rate)
}

/// Simulates the nonlinear `model` and the T-S model `ts` of `design` (which may be a
/// simplified model, e.g. [`super::halfcar_mr_paper::HalfCarMrPaper`]) on `input`, and
/// compares the channels they share. Sector exits are those of `design`'s premises along
/// the nonlinear motion.
pub fn validate_design(
    model: &HalfCarMr,
    design: &dyn TsModel,
    ts: &TsSystem,
    input: &TestInput,
    duration: f64,
    output_rate: f64,
) -> Result<ValidationRun> {
    let nl = simulate(model, None, input, duration, output_rate)?;
    let tsr = simulate(model, Some((design, ts)), input, duration, output_rate)?;
    let nd = design.states().len();
    let mut names = design.states();
    names.push("body.heave_acc".into());
    names.push("body.pitch_acc".into());
    let col = |rec: &crate::sim::Recording, n: &str| -> Vec<f64> {
        rec.channel(n).map(|c| c.to_vec()).unwrap_or_default()
    };
    let nonlinear: Vec<Vec<f64>> = names.iter().map(|n| col(&nl, n)).collect();
    let tsd: Vec<Vec<f64>> = names.iter().map(|n| col(&tsr, n)).collect();
    let premise_names: Vec<String> = design.premises().into_iter().map(|p| p.name).collect();
    let trace = trace_premises(ts, &nl.t, |k| {
        let x: Vec<f64> = (0..nd).map(|j| nl.data[j][k]).collect();
        design.premise_values(&x, &command(model, nl.t[k]))
    });
    Ok(ValidationRun {
        t: nl.t,
        names,
        nonlinear,
        ts: tsd,
        premise_names,
        premises: trace.values,
        exits: trace.exits,
    })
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

/// Premise sectors of `design` from the envelope of nonlinear runs of `model` on `inputs`:
/// each premise spans its simulated [min, max] widened by `margin` (relative) of its range
/// on both sides, then clipped to where the premise can be at all
/// ([`TsModel::premise_range`]).
pub fn envelope_bounds(
    model: &HalfCarMr,
    design: &dyn TsModel,
    inputs: &[TestInput],
    duration: f64,
    margin: f64,
) -> Result<Vec<(f64, f64)>> {
    let nd = design.states().len();
    let np = design.premises().len();
    let mut lo = vec![f64::INFINITY; np];
    let mut hi = vec![f64::NEG_INFINITY; np];
    for inp in inputs {
        let run = simulate(model, None, inp, duration, 1000.0)?;
        for (k, &t) in run.t.iter().enumerate() {
            let x: Vec<f64> = (0..nd).map(|j| run.data[j][k]).collect();
            for (j, v) in design
                .premise_values(&x, &command(model, t))
                .iter()
                .enumerate()
            {
                lo[j] = lo[j].min(*v);
                hi[j] = hi[j].max(*v);
            }
        }
    }
    Ok(widen_envelope(&lo, &hi, margin, |j| {
        design.premise_range(j)
    }))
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
