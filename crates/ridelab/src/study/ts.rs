//! A Takagi–Sugeno study file read and run the one way the CLI (`ridelab ts build |
//! validate`) and the Python package (`ridelab.ts`) both use (docs/takagi-sugeno.md).
//! The file is either a study on a scenario's vehicle (`[model] type = "vehicle"`: the
//! T-S model derived from the simulator's own plant) or a model written in TOML (an
//! affine model with its premises); both give a [`TsSystem`] and validation runs.

use crate::error::{Error, Result};
use crate::fuzzy::takagi_sugeno::{build, TsModel as _, TsSystem};
use crate::fuzzy::ts_spec::{parse, TsStudySpec};
use crate::fuzzy::ts_validation::{validate_affine, ValidationRun};
use crate::scenario::read_tree;
use crate::ts::study::{is_vehicle_study, VehicleTsStudy};
use crate::ts::validate::validate_case;
use std::path::Path;

/// A T-S study file, read and built.
pub enum TsStudy {
    /// On a scenario's vehicle.
    Vehicle(Box<VehicleTsStudy>),
    /// A model written in TOML, with its T-S model.
    Affine {
        spec: Box<TsStudySpec>,
        system: TsSystem,
        /// The study tree as read (overrides applied), where a failed validation run
        /// looks for its likely cause ([`crate::scenario::suspect`]).
        tree: Box<toml::Value>,
    },
}

/// The error of one closed channel of a validation: the nonlinear model's peak |x| and
/// the largest and r.m.s. |nonlinear − T-S|, absolute and relative to that peak
/// (validation.json).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelError {
    pub peak: f64,
    pub max_abs_error: f64,
    pub rms_abs_error: f64,
    pub max_rel_error: f64,
    pub rms_rel_error: f64,
}

impl ChannelError {
    /// The errors of `ts` against `nonlinear`, sample by sample over the samples both
    /// have. A NaN in either (a diverged run) makes every error NaN rather than hiding.
    pub fn of(nonlinear: &[f64], ts: &[f64]) -> Self {
        let n = nonlinear.len().min(ts.len());
        let peak = nonlinear[..n].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let (mut max, mut ss) = (0.0f64, 0.0);
        for (a, b) in nonlinear[..n].iter().zip(&ts[..n]) {
            let e = (a - b).abs();
            // f64::max would drop a NaN; keep it.
            max = if e.is_nan() || e > max { e } else { max };
            ss += e * e;
        }
        let rms = (ss / n.max(1) as f64).sqrt();
        let rel = |v: f64| if peak > 0.0 { v / peak } else { 0.0 * v };
        Self {
            peak,
            max_abs_error: max,
            rms_abs_error: rms,
            max_rel_error: rel(max),
            rms_rel_error: rel(rms),
        }
    }
}

impl TsStudy {
    /// Reads `file` with `overrides` (parameter paths of the study file) applied.
    pub fn load(file: &Path, overrides: &[(String, toml::Value)]) -> Result<Self> {
        let f = file.display().to_string();
        let mut tree = read_tree(file).map_err(|e| e.in_file(&f))?;
        for (path, value) in overrides {
            crate::scenario::path::set(&mut tree, path, value.clone())
                .map_err(|e| e.in_file(&f))?;
        }
        if is_vehicle_study(&tree) {
            return Ok(Self::Vehicle(Box::new(
                VehicleTsStudy::load(tree, file).map_err(|e| e.in_file(&f))?,
            )));
        }
        let spec = parse(tree.clone()).map_err(|e| e.in_file(&f))?;
        let model = spec.affine_model().map_err(|e| e.in_file(&f))?;
        let system = build(&model).map_err(|e| e.in_file(&f))?;
        Ok(Self::Affine {
            spec: Box::new(spec),
            system,
            tree: Box::new(tree),
        })
    }

    /// The T-S model (its rules, premises and vertex systems).
    pub fn system(&self) -> &TsSystem {
        match self {
            Self::Vehicle(v) => &v.system,
            Self::Affine { system, .. } => system,
        }
    }

    /// The study's name, if it has one.
    pub fn name(&self) -> Option<&str> {
        match self {
            Self::Vehicle(v) => v.spec.name.as_deref(),
            Self::Affine { spec, .. } => spec.name.as_deref(),
        }
    }

    /// Every validation case: the nonlinear model against the T-S model on the study's
    /// tests (a vehicle study's paper variant, when it has one, as `<test>-paper`).
    pub fn validate(&self) -> Result<Vec<(String, ValidationRun)>> {
        let mut runs = Vec::new();
        match self {
            Self::Vehicle(study) => {
                return Ok(validate_vehicle(study)?
                    .into_iter()
                    .map(|(n, r, _)| (n, r))
                    .collect())
            }
            Self::Affine { spec, system, tree } => {
                let model = spec.affine_model()?;
                spec.check_validation()?;
                let v = &spec.validation;
                for (case, x0) in spec.initial_tests(model.states().len())? {
                    let run = validate_affine(&model, system, &x0, v.duration, v.output_rate)
                        .map_err(|e| crate::scenario::suspect::likely_cause(e, &[tree]))?;
                    runs.push((case, run));
                }
            }
        }
        Ok(runs)
    }
}

/// The validation cases of a vehicle study: each test's nonlinear vehicle against its
/// T-S model, and against the paper variant's as `<test>-paper` (the flag says which
/// system a case used). A test name that would clash with a paper case is refused.
pub fn validate_vehicle(study: &VehicleTsStudy) -> Result<Vec<(String, ValidationRun, bool)>> {
    let v = &study.spec.validation;
    if study.paper.is_some() {
        for (name, _) in &study.cases {
            if let Some(base) = name.strip_suffix("-paper") {
                if study.cases.iter().any(|(n, _)| n == base) {
                    return Err(Error::invalid(
                        "tests",
                        format!("test `{name}` has the name of test `{base}`'s paper-variant case; rename it"),
                    ));
                }
            }
        }
    }
    let mut runs = Vec::new();
    for (name, s) in &study.cases {
        let at = |e: Error| {
            crate::scenario::suspect::likely_cause(e, &[&study.tree])
                .in_file(&format!("test `{name}`"))
        };
        let run = |model: &crate::ts::VehicleTs, system: &TsSystem| {
            validate_case(
                &s.model,
                model,
                system,
                &study.command0,
                v.duration,
                v.output_rate,
            )
        };
        runs.push((
            name.clone(),
            run(&study.model, &study.system).map_err(at)?,
            false,
        ));
        if let Some(p) = &study.paper {
            runs.push((
                format!("{name}-paper"),
                run(&p.model, &p.system).map_err(at)?,
                true,
            ));
        }
    }
    Ok(runs)
}
