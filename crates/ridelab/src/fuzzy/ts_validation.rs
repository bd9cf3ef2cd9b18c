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
    fn breakpoints(&self) -> Vec<f64> {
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

/// The coil commands during validation: a slow sweep across the current range, so that
/// the current premises move through their sectors: i_cmd = mid + half·sin(2π·0.5 t).
pub fn command(model: &HalfCarMr, t: f64) -> [f64; 2] {
    let (lo, hi) = model.bounds[0];
    let mid = 0.5 * (lo + hi);
    let half = 0.45 * (hi - lo);
    [mid + half * (PI * t).sin(), mid - half * (PI * t).sin()]
}

struct Ode<'a> {
    model: &'a HalfCarMr,
    ts: Option<&'a TsSystem>,
    input: &'a TestInput,
    names: Vec<String>,
    channels: Vec<Channel>,
}

impl Plant for Ode<'_> {
    fn state_names(&self) -> &[String] {
        &self.names
    }
    fn n_commands(&self) -> usize {
        0
    }
    fn initial_state(&self) -> Vec<f64> {
        let mut x = vec![0.0; 12];
        let c = command(self.model, 0.0);
        x[10] = c[0];
        x[11] = c[1];
        x
    }
    fn rhs(&self, t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
        let (w, u) = (self.input.road(t), command(self.model, t));
        let f = match self.ts {
            Some(ts) => ts.rhs(&self.model.premise_values(x, &u), x, &u, &w),
            None => self.model.rhs(x, &u, &w),
        };
        dx.copy_from_slice(&f);
    }
    fn channels(&self) -> &[Channel] {
        &self.channels
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let mut dx = vec![0.0; 12];
        self.rhs(t, x, u, &mut dx);
        y[..12].copy_from_slice(x);
        y[12] = dx[4];
        y[13] = dx[5];
        let th = self.model.premise_values(x, &command(self.model, t));
        y[14..18].copy_from_slice(&th);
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
    /// Channel names: the 12 states, `body.heave_acc`, `body.pitch_acc`, the 4 premises.
    pub names: Vec<String>,
    pub nonlinear: Vec<Vec<f64>>,
    pub ts: Vec<Vec<f64>>,
    /// First exit time and largest exit of each premise that left its sector.
    pub exits: Vec<(f64, SectorExit)>,
}

/// Recorded channels: the 12 states, `body.heave_acc`, `body.pitch_acc`, the 4 premises.
fn channel_names(model: &HalfCarMr) -> Vec<String> {
    let mut names = model.states();
    names.push("body.heave_acc".into());
    names.push("body.pitch_acc".into());
    names.extend(
        model
            .premises()
            .into_iter()
            .map(|p| format!("premise.{}", p.name)),
    );
    names
}

/// One DOPRI5 run (rtol 1e-10, atol 1e-13, max step 5 ms) of the nonlinear model
/// (`ts = None`) or of its T-S blend.
fn simulate(
    model: &HalfCarMr,
    ts: Option<&TsSystem>,
    input: &TestInput,
    duration: f64,
    output_rate: f64,
) -> Result<crate::sim::Recording> {
    let channels: Vec<Channel> = channel_names(model)
        .iter()
        .map(|n| Channel::new(n.clone(), "", ""))
        .collect();
    let settings = RunSettings {
        duration,
        output_rate,
        method: Method::Dopri5(Dopri5Settings {
            rtol: 1e-10,
            atol: 1e-13,
            max_step: 0.005,
        }),
    };
    let plant = Ode {
        model,
        ts,
        input,
        names: model.states(),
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
    let names = channel_names(model);
    let mut recs = vec![
        simulate(model, None, input, duration, output_rate)?,
        simulate(model, Some(ts), input, duration, output_rate)?,
    ];
    // Sector exits along the nonlinear trajectory.
    let mut exits: Vec<(f64, SectorExit)> = Vec::new();
    for (k, &t) in recs[0].t.iter().enumerate() {
        let theta: Vec<f64> = (14..18).map(|j| recs[0].data[j][k]).collect();
        for e in ts.memberships(&theta).1 {
            match exits.iter_mut().find(|(_, x)| x.premise == e.premise) {
                Some((_, x)) if e.by > x.by => *x = e,
                Some(_) => {}
                None => exits.push((t, e)),
            }
        }
    }
    let nl = recs.remove(0);
    let tsr = recs.remove(0);
    Ok(ValidationRun {
        t: nl.t,
        names,
        nonlinear: nl.data,
        ts: tsr.data,
        exits,
    })
}

/// Premise sectors from the envelope of a nonlinear run: the current premises span the
/// command range; each ε premise spans its simulated [min, max] widened by `margin`
/// (relative) of its range.
pub fn envelope_bounds(
    model: &HalfCarMr,
    inputs: &[TestInput],
    duration: f64,
    margin: f64,
) -> Result<[(f64, f64); 4]> {
    let wide = HalfCarMr {
        bounds: [
            model.bounds[0],
            (-1e12, 1e12),
            model.bounds[2],
            (-1e12, 1e12),
        ],
        ..model.clone()
    };
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for inp in inputs {
        let run = simulate(&wide, None, inp, duration, 1000.0)?;
        for (j, col) in [15usize, 17].iter().enumerate() {
            for v in &run.data[*col] {
                lo[j] = lo[j].min(*v);
                hi[j] = hi[j].max(*v);
            }
        }
    }
    let widen = |l: f64, h: f64| {
        let r = (h - l).max(1e-9);
        (l - margin * r, h + margin * r)
    };
    Ok([
        model.bounds[0],
        widen(lo[0], hi[0]),
        model.bounds[2],
        widen(lo[1], hi[1]),
    ])
}
