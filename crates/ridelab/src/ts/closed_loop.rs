//! Closed-loop runs of a vehicle under a controller, on the vehicle itself (the damper
//! clamps its command to its range) or on its T-S model (`TsPlant`, commands as the law
//! gives them: where the LMI guarantee applies), through the ordinary `Runner`, with the
//! figures of merit of a PDC design: the r.m.s. of each performance output, the
//! attenuation ‖z‖₂/‖w‖₂ and where the premises left the design sectors.

use super::validate::{states_of, WithStates};
use super::{TsPlant, VehicleTs};
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::fuzzy::takagi_sugeno::{SectorExit, TsSystem};
use crate::fuzzy::ts_validation::trace_premises;
use crate::metrics::summary::rms;
use crate::sim::{Dopri5Settings, Method, Recording, RunSettings, Runner};
use crate::vehicle::VehicleModel;

/// Which plant a closed loop runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopPlant {
    /// The vehicle (the simulator's nonlinear model).
    Nonlinear,
    /// The T-S model of the design, as a `TsPlant`.
    Ts,
}

impl LoopPlant {
    /// `nonlinear` or `ts`, as closed_loop.csv names them.
    pub fn as_str(self) -> &'static str {
        match self {
            LoopPlant::Nonlinear => "nonlinear",
            LoopPlant::Ts => "ts",
        }
    }
}

/// The experiment of a closed-loop run: its length, the output rate, and the weighted
/// performance outputs z (channel name, weight) of the attenuation.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// s
    pub duration: f64,
    /// Hz
    pub output_rate: f64,
    pub performance: Vec<(String, f64)>,
}

/// A closed-loop run and its figures of merit.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    pub controller: String,
    pub plant: LoopPlant,
    /// The r.m.s. of each performance output over the run, in the output's unit
    /// (m/s², rad/s², m, …), in the order of `Experiment::performance`.
    pub rms: Vec<(String, f64)>,
    /// sqrt(Σ|W z|² / Σ|w|²) over the samples, with W the performance weights and w the
    /// road heights under every wheel: the energy gain the H∞ design bounds by γ (on the
    /// T-S plant, inside the sectors). `None` when the road is flat.
    pub attenuation: Option<f64>,
    /// The fraction of samples at which the controller's command left its range
    /// (`Controller::report` `clip_fraction`), where the controller reports one.
    pub clip_fraction: Option<f64>,
    /// Fraction of samples with some premise outside the design sectors (where the T-S
    /// model, and so the guarantee, does not describe the motion).
    pub outside_fraction: f64,
    /// First exit time and largest exit of each premise that left its sector.
    pub exits: Vec<(f64, SectorExit)>,
    pub recording: Recording,
}

/// The integrator of the closed loops: DOPRI5 at rtol 1e-8, atol 1e-11, steps ≤ 2 ms
/// (the controller samples at 1 ms; the Runner also stops at every sample).
pub fn loop_settings(duration: f64, output_rate: f64) -> RunSettings {
    RunSettings {
        duration,
        output_rate,
        method: Method::Dopri5(Dopri5Settings {
            rtol: 1e-8,
            atol: 1e-11,
            max_step: 0.002,
        }),
    }
}

/// Runs `controller` (labelled `label` in the result) on the vehicle `model` (one test road) or on the T-S model `design`
/// (its `system`) on that road, and checks the premises along the motion against the
/// design sectors.
pub fn run(
    label: &str,
    model: &VehicleModel,
    design: &VehicleTs,
    system: &TsSystem,
    plant: LoopPlant,
    controller: &mut dyn Controller,
    ex: &Experiment,
) -> Result<ClosedLoop> {
    let settings = loop_settings(ex.duration, ex.output_rate);
    let design = design.on_road_of(model)?;
    let (rec, theta): (Recording, Vec<Vec<f64>>) = match plant {
        LoopPlant::Nonlinear => {
            let rec = Runner::run(&WithStates::new(model), controller, &settings)?;
            let cols = states_of(model, &rec);
            let theta = (0..rec.t.len())
                .map(|k| {
                    let x: Vec<f64> = cols.iter().map(|c| c[k]).collect();
                    design.premises_at(&x)
                })
                .collect();
            (rec, theta)
        }
        LoopPlant::Ts => {
            let p = TsPlant::new(&design, system);
            let rec = Runner::run(&p, controller, &settings)?;
            let cols: Vec<&[f64]> = system
                .premises
                .iter()
                .map(|p| rec.channel(&format!("premise.{}", p.name)).unwrap_or(&[]))
                .collect();
            let theta = (0..rec.t.len())
                .map(|k| {
                    cols.iter()
                        .map(|c| c.get(k).copied().unwrap_or(0.0))
                        .collect()
                })
                .collect();
            (rec, theta)
        }
    };
    let mut z = Vec::new();
    for (name, w) in &ex.performance {
        let Some(c) = rec.channel(name) else {
            return Err(Error::invalid(
                "synthesis.performance",
                format!(
                    "`{name}` is not recorded on the {} plant, so the closed loop cannot measure it",
                    plant.as_str()
                ),
            ));
        };
        z.push((name.clone(), *w, c));
    }
    let zz: f64 = z
        .iter()
        .map(|(_, w, c)| c.iter().map(|v| (w * v).powi(2)).sum::<f64>())
        .sum();
    let ww: f64 = rec
        .t
        .iter()
        .map(|&t| model.road_at(t).iter().map(|r| r.0 * r.0).sum::<f64>())
        .sum();
    let trace = trace_premises(system, &rec.t, |k| theta[k].clone());
    let clip_fraction = controller
        .report()
        .into_iter()
        .find(|(k, _)| k == "clip_fraction")
        .map(|x| x.1);
    Ok(ClosedLoop {
        controller: label.to_string(),
        plant,
        rms: z.iter().map(|(n, _, c)| (n.clone(), rms(c))).collect(),
        attenuation: (ww > 0.0).then(|| (zz / ww).sqrt()),
        clip_fraction,
        outside_fraction: trace.outside_samples as f64 / rec.t.len().max(1) as f64,
        exits: trace.exits,
        recording: rec,
    })
}
