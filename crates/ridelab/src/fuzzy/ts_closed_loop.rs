//! Closed-loop runs of study 000's half car on the validation inputs: the nonlinear model
//! (commands clipped to the current range by the controller) or its T-S model (unclipped,
//! where an H∞ guarantee applies), under a PDC law, fixed currents or on-off skyhook.

use super::halfcar_mr::HalfCarMr;
use super::takagi_sugeno::{TsModel, TsSystem};
use super::ts_validation::TestInput;
use crate::control::signature::gather;
use crate::control::{Controller, Measurement, Signature};
use crate::error::Result;
use crate::sim::{Channel, Dopri5Settings, Method, Plant, RunSettings, Runner};

/// The half car driven by commands (current offsets u = i_cmd − i₀) held by a controller.
struct Loop<'a> {
    model: &'a HalfCarMr,
    ts: Option<&'a TsSystem>,
    input: &'a TestInput,
    names: Vec<String>,
    /// The T-S model's inputs (current offsets), the PDC law's commands.
    commands: Vec<String>,
    channels: Vec<Channel>,
}

/// Recorded channels, in order.
pub const CHANNELS: [&str; 7] = [
    "body.heave_acc",
    "body.pitch_acc",
    "front.travel",
    "rear.travel",
    "front.current",
    "rear.current",
    "road.front",
];

impl Plant for Loop<'_> {
    fn state_names(&self) -> &[String] {
        &self.names
    }
    fn command_names(&self) -> &[String] {
        &self.commands
    }
    fn initial_state(&self) -> Vec<f64> {
        vec![0.0; 12]
    }
    fn rhs(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let w = self.input.road(t);
        let f = match self.ts {
            Some(ts) => ts.rhs(&self.model.premise_values(x, u), x, u, &w),
            None => self.model.rhs(x, u, &w),
        };
        dx.copy_from_slice(&f);
    }
    fn channels(&self) -> &[Channel] {
        &self.channels
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let mut dx = [0.0; 12];
        self.rhs(t, x, u, &mut dx);
        let d = self.model.deflections(x);
        let w = self.input.road(t);
        let i0 = self.model.nominal_current;
        y[..7].copy_from_slice(&[dx[4], dx[5], d[0].0, d[1].0, x[10] + i0, x[11] + i0, w[0]]);
        // The premises, for checking them against the design sectors.
        y[7..].copy_from_slice(&self.model.premise_values(x, u));
    }
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        self.input
            .breakpoints()
            .into_iter()
            .filter(|&t| t > t0 && t < t1)
            .collect()
    }
}

/// On-off skyhook for the two dampers: i_max when the body velocity over the damper and
/// the damper's rate have the same sign (the damper force then opposes the body motion),
/// else i_min (Karnopp 1974); commands are offsets from i₀.
pub struct SkyhookOnOff {
    model: HalfCarMr,
    sample_time: f64,
    /// The plant's index of each of the model's states and inputs, by name.
    index: Vec<usize>,
    commands: Vec<usize>,
    x: Vec<f64>,
}

impl SkyhookOnOff {
    pub fn new(model: HalfCarMr, sample_time: f64) -> Self {
        SkyhookOnOff {
            model,
            sample_time,
            index: Vec::new(),
            commands: Vec::new(),
            x: Vec::new(),
        }
    }
}

impl Controller for SkyhookOnOff {
    fn name(&self) -> &str {
        "skyhook"
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time)
    }
    fn bind(&mut self, sig: &Signature) -> Result<()> {
        self.index = sig.states_named("skyhook", &self.model.states())?;
        self.commands = sig.commands_exactly("skyhook", &self.model.inputs())?;
        self.x = vec![0.0; self.index.len()];
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        gather(m.state, &self.index, &mut self.x);
        let x = &self.x;
        let d = self.model.deflections(x);
        let body = [x[4] + self.model.a * x[5], x[4] - self.model.b * x[5]];
        let (lo, hi) = self.model.current_range;
        for j in 0..2 {
            let on = body[j] * d[j].1 > 0.0;
            commands[self.commands[j]] = if on { hi } else { lo } - self.model.nominal_current;
        }
        Ok(())
    }
}

/// A constant current (passive-off at i_min, passive-on at i_max).
pub struct FixedCurrent {
    name: String,
    offset: f64,
}

impl FixedCurrent {
    pub fn new(name: &str, model: &HalfCarMr, current: f64) -> Self {
        FixedCurrent {
            name: name.to_string(),
            offset: current - model.nominal_current,
        }
    }
}

impl Controller for FixedCurrent {
    fn name(&self) -> &str {
        &self.name
    }
    fn sample_time(&self) -> Option<f64> {
        Some(1.0)
    }
    fn bind(&mut self, _sig: &Signature) -> Result<()> {
        Ok(())
    }
    fn update(&mut self, _m: &Measurement, commands: &mut [f64]) -> Result<()> {
        commands.fill(self.offset);
        Ok(())
    }
}

/// A closed-loop run and its figures of merit.
pub struct ClosedLoopRun {
    pub t: Vec<f64>,
    /// `data[k]` is channel `CHANNELS[k]`, then `premise.<name>` for the four premises.
    pub data: Vec<Vec<f64>>,
    /// r.m.s. of each of the first four channels (m/s², rad/s², m, m).
    pub rms: [f64; 4],
    /// sqrt(∫|z|² / ∫|w|²) with z = weights ⊙ (heave acc, pitch acc, travel f, travel r)
    /// and w = (road front, road rear); `None` when ∫|w|² = 0.
    pub attenuation: Option<f64>,
    pub report: Vec<(String, f64)>,
    /// Fraction of samples at which some premise was outside the sectors of `sectors`
    /// (where the T-S model, and so the LMI guarantee, does not describe the motion).
    pub outside_fraction: f64,
    /// First exit time and largest exit of each premise that left its sector.
    pub exits: Vec<(f64, super::takagi_sugeno::SectorExit)>,
}

/// The experiment of a closed-loop run: the test input, its length, the output rate and
/// the weights of z = (heave acc, pitch acc, travel f, travel r) for the attenuation.
#[derive(Debug, Clone, Copy)]
pub struct Experiment<'a> {
    pub input: &'a TestInput,
    /// s
    pub duration: f64,
    /// Hz
    pub output_rate: f64,
    pub weights: [f64; 4],
}

/// Runs `controller` on the nonlinear model (`ts = None`) or on the T-S model, checking the
/// premises against the sectors of `sectors` along the way.
pub fn run(
    model: &HalfCarMr,
    ts: Option<&TsSystem>,
    sectors: &TsSystem,
    controller: &mut dyn Controller,
    ex: &Experiment,
) -> Result<ClosedLoopRun> {
    let Experiment {
        input,
        duration,
        output_rate,
        weights,
    } = *ex;
    let plant = Loop {
        model,
        ts,
        input,
        names: model.states(),
        commands: model.inputs(),
        channels: CHANNELS
            .iter()
            .map(|n| n.to_string())
            .chain(model.premise_names().iter().map(|p| format!("premise.{p}")))
            .map(|n| Channel::new(n, "", ""))
            .collect(),
    };
    let settings = RunSettings {
        duration,
        output_rate,
        method: Method::Dopri5(Dopri5Settings {
            rtol: 1e-8,
            atol: 1e-11,
            max_step: 0.002,
        }),
    };
    let rec = Runner::run(&plant, controller, &settings)?;
    let n = rec.t.len().max(1) as f64;
    let rms = [0, 1, 2, 3].map(|k| (rec.data[k].iter().map(|v| v * v).sum::<f64>() / n).sqrt());
    let mut zz = 0.0;
    let mut ww = 0.0;
    for (k, &t) in rec.t.iter().enumerate() {
        for (j, w) in weights.iter().enumerate() {
            zz += (w * rec.data[j][k]).powi(2);
        }
        ww += input.road(t).iter().map(|v| v * v).sum::<f64>();
    }
    let trace = super::ts_validation::trace_premises(sectors, &rec.t, |k| {
        rec.data[7..].iter().map(|c| c[k]).collect()
    });
    let outside_fraction = trace.outside_samples as f64 / rec.t.len().max(1) as f64;
    Ok(ClosedLoopRun {
        t: rec.t,
        data: rec.data,
        rms,
        attenuation: (ww > 0.0).then(|| (zz / ww).sqrt()),
        report: controller.report(),
        outside_fraction,
        exits: trace.exits,
    })
}
