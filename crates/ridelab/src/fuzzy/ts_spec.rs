//! A T-S study file (`ridelab ts build | validate | synthesize MODEL.toml`): a shipped model
//! picked by name with parameter overrides, the test inputs, how the sectors are set, the
//! optional paper variant and the synthesis. Every error names its key path
//! (docs/takagi-sugeno.md, "Study file").

use super::affine_model::{AffineModel, AffineSpec};
use super::halfcar_mr::{HalfCarMr, PremiseSet};
use super::halfcar_mr_paper::HalfCarMrPaper;
use super::takagi_sugeno::TsModel;
use super::ts_validation::{envelope_bounds, TestInput};
use crate::error::{require_positive, Error, Result};
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TsStudySpec {
    pub schema_version: i64,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    /// `halfcar-mr` ([`ModelSpec`]) or `affine` ([`AffineSpec`]), told apart by `type`.
    pub model: toml::Value,
    #[serde(default)]
    pub bounds: BoundsSpec,
    pub tests: Vec<TestSpec>,
    #[serde(default)]
    pub validation: ValidationSpec,
    #[serde(default)]
    pub paper_variant: Option<PaperSpec>,
    #[serde(default)]
    pub synthesis: Option<SynthesisSpec>,
}

/// A study's model: the shipped half car, or one written in the file.
#[derive(Debug, Clone)]
pub enum StudyModel {
    HalfCar(HalfCarMr),
    Affine(AffineModel),
}

impl StudyModel {
    pub fn as_ts_model(&self) -> &dyn TsModel {
        match self {
            StudyModel::HalfCar(m) => m,
            StudyModel::Affine(m) => m,
        }
    }
}

/// `[model]`: `type = "halfcar-mr"`, `preset = "study002-substitute"`, and any parameter.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(default)]
    pub preset: Option<String>,
    /// "force-per-ampere" (default) or "current".
    #[serde(default)]
    pub premises: Option<String>,
    pub body_mass: Option<f64>,
    pub pitch_inertia: Option<f64>,
    pub a: Option<f64>,
    pub b: Option<f64>,
    pub wheel_mass: Option<[f64; 2]>,
    pub spring: Option<[f64; 2]>,
    pub tire: Option<[f64; 2]>,
    /// [value at 0 A, slope per A]
    pub c: Option<[f64; 2]>,
    pub k: Option<[f64; 2]>,
    pub alpha: Option<[f64; 2]>,
    pub gamma: Option<f64>,
    pub beta: Option<f64>,
    pub delta: Option<f64>,
    pub eta: Option<f64>,
    pub current_range: Option<[f64; 2]>,
    pub nominal_current: Option<f64>,
}

/// `[bounds]`: sectors from the simulated envelope widened by `margin`, except premises
/// listed in `given` (name → [min, max]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsSpec {
    #[serde(default = "default_margin")]
    pub margin: f64,
    #[serde(default)]
    pub given: BTreeMap<String, [f64; 2]>,
}

fn default_margin() -> f64 {
    0.25
}

impl Default for BoundsSpec {
    fn default() -> Self {
        BoundsSpec {
            margin: default_margin(),
            given: BTreeMap::new(),
        }
    }
}

/// `[[tests]]`: a named bump or sine (see [`TestInput`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestSpec {
    pub name: String,
    #[serde(rename = "type")]
    pub kind: String,
    pub height: Option<f64>,
    pub t_front: Option<f64>,
    pub t_rear: Option<f64>,
    pub width: Option<f64>,
    pub amplitude: Option<f64>,
    pub frequency: Option<f64>,
    pub delay: Option<f64>,
    /// Initial state of a free response (`type = "initial"`, affine models).
    pub x0: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidationSpec {
    #[serde(default = "default_duration")]
    pub duration: f64,
    #[serde(default = "default_rate")]
    pub output_rate: f64,
}

fn default_duration() -> f64 {
    5.0
}
fn default_rate() -> f64 {
    500.0
}

impl Default for ValidationSpec {
    fn default() -> Self {
        ValidationSpec {
            duration: default_duration(),
            output_rate: default_rate(),
        }
    }
}

/// `[paper_variant]`: the heuristic Bouc-Wen constants of the simplified T-S model.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperSpec {
    pub gamma: f64,
    pub beta: f64,
    pub delta: f64,
}

/// `[synthesis]` (`ts synthesize`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthesisSpec {
    /// "hinf" or "stabilisation".
    pub problem: String,
    #[serde(default)]
    pub decay_rate: f64,
    #[serde(default)]
    pub performance: Vec<PerformanceSpec>,
    /// Sectors of the design model, replacing the validated ones by name.
    #[serde(default)]
    pub design_bounds: BTreeMap<String, [f64; 2]>,
    /// Add |u| ≤ (i_max − i_min)/2 on the ellipsoid holding each state's envelope peak.
    #[serde(default)]
    pub input_bound: bool,
    /// Controller sample rate in Hz (default 1000).
    #[serde(default)]
    pub sample_rate: Option<f64>,
    /// Typical magnitude of each state, for scaling the LMIs (affine models; the half car
    /// uses its envelope peaks).
    #[serde(default)]
    pub state_scale: Option<Vec<f64>>,
    /// H∞: tighten γ by bisection on fixed-γ feasibility (default true).
    #[serde(default)]
    pub refine_gamma: Option<bool>,
    /// |u| bound of `input_bound` for affine models (the half car uses its current range).
    #[serde(default)]
    pub input_limit: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerformanceSpec {
    pub output: String,
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

impl TsStudySpec {
    /// The shipped model named by `[model]` with its overrides, premise sectors not yet set.
    /// `model.type`.
    pub fn model_type(&self) -> Result<String> {
        match self.model.get("type").and_then(|t| t.as_str()) {
            Some(t @ ("halfcar-mr" | "affine")) => Ok(t.to_string()),
            Some(other) => Err(Error::invalid(
                "model.type",
                format!("unknown model `{other}`; allowed: halfcar-mr, affine"),
            )),
            None => Err(Error::invalid(
                "model.type",
                "is required; allowed: halfcar-mr, affine",
            )),
        }
    }

    /// The model of the study, with its sectors set.
    pub fn study_model(&self) -> Result<StudyModel> {
        match self.model_type()?.as_str() {
            "affine" => Ok(StudyModel::Affine(self.affine_model()?)),
            _ => Ok(StudyModel::HalfCar(self.model()?)),
        }
    }

    /// The affine model written in `[model]` (sectors as written).
    pub fn affine_model(&self) -> Result<AffineModel> {
        let spec: AffineSpec = crate::scenario::deserialize_located(self.model.clone())
            .map_err(|e| e.within("model"))?;
        AffineModel::from_spec(&spec)
    }

    /// Initial-state tests of an affine model: (name, x0).
    pub fn initial_tests(&self, n_states: usize) -> Result<Vec<(String, Vec<f64>)>> {
        if self.tests.is_empty() {
            return Err(Error::invalid("tests", "needs at least one test input"));
        }
        let mut out = Vec::new();
        for (k, t) in self.tests.iter().enumerate() {
            let p = format!("tests[{k}]");
            check_test_name(&p, &t.name, &out)?;
            if t.kind != "initial" {
                return Err(Error::invalid(
                    format!("{p}.type"),
                    format!(
                        "unknown test `{}` for an affine model; allowed: initial",
                        t.kind
                    ),
                ));
            }
            let x0 =
                t.x0.clone()
                    .ok_or_else(|| Error::invalid(format!("{p}.x0"), "is required"))?;
            if x0.len() != n_states || x0.iter().any(|v| !v.is_finite()) {
                return Err(Error::invalid(
                    format!("{p}.x0"),
                    format!("must have {n_states} finite entries (one per state)"),
                ));
            }
            out.push((t.name.clone(), x0));
        }
        Ok(out)
    }

    pub fn base_model(&self) -> Result<HalfCarMr> {
        if self.model_type()? != "halfcar-mr" {
            return Err(Error::invalid(
                "model.type",
                "this needs the shipped half car; allowed: halfcar-mr",
            ));
        }
        let m: ModelSpec = crate::scenario::deserialize_located(self.model.clone())
            .map_err(|e| e.within("model"))?;
        let m = &m;
        let mut h = match m.preset.as_deref().unwrap_or("study002-substitute") {
            "study002-substitute" => HalfCarMr::study002_substitute(),
            other => {
                return Err(Error::invalid(
                    "model.preset",
                    format!("unknown preset `{other}`; allowed: study002-substitute"),
                ))
            }
        };
        h.premise_set = match m.premises.as_deref().unwrap_or("force-per-ampere") {
            "force-per-ampere" => PremiseSet::ForcePerAmpere,
            "current" => PremiseSet::Current,
            other => {
                return Err(Error::invalid(
                    "model.premises",
                    format!("unknown premise set `{other}`; allowed: force-per-ampere, current"),
                ))
            }
        };
        let pos = |k: &str, v: Option<f64>, slot: &mut f64| -> Result<()> {
            if let Some(v) = v {
                *slot = require_positive(&format!("model.{k}"), v)?;
            }
            Ok(())
        };
        pos("body_mass", m.body_mass, &mut h.body_mass)?;
        pos("pitch_inertia", m.pitch_inertia, &mut h.pitch_inertia)?;
        pos("a", m.a, &mut h.a)?;
        pos("b", m.b, &mut h.b)?;
        pos("gamma", m.gamma, &mut h.gamma)?;
        pos("delta", m.delta, &mut h.delta)?;
        pos("eta", m.eta, &mut h.eta)?;
        if let Some(v) = m.beta {
            if !v.is_finite() {
                return Err(Error::invalid("model.beta", "must be finite"));
            }
            h.beta = v;
        }
        for (k, v, slot) in [
            ("wheel_mass", m.wheel_mass, &mut h.wheel_mass),
            ("spring", m.spring, &mut h.spring),
            ("tire", m.tire, &mut h.tire),
        ] {
            if let Some(v) = v {
                for (j, x) in v.iter().enumerate() {
                    require_positive(&format!("model.{k}[{j}]"), *x)?;
                }
                *slot = v;
            }
        }
        for (k, v, slot) in [
            ("c", m.c, &mut h.c),
            ("k", m.k, &mut h.k),
            ("alpha", m.alpha, &mut h.alpha),
        ] {
            if let Some([a, b]) = v {
                if !(a.is_finite() && b.is_finite() && a >= 0.0 && b >= 0.0) {
                    return Err(Error::invalid(
                        format!("model.{k}"),
                        "must be [value at 0 A, slope per A], both finite and ≥ 0",
                    ));
                }
                *slot = (a, b);
            }
        }
        if let Some([lo, hi]) = m.current_range {
            if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi) {
                return Err(Error::invalid(
                    "model.current_range",
                    format!("must be [min, max] A with 0 ≤ min < max, got [{lo}, {hi}]"),
                ));
            }
            h.current_range = (lo, hi);
            h.nominal_current = 0.5 * (lo + hi);
        }
        if let Some(i0) = m.nominal_current {
            let (lo, hi) = h.current_range;
            if !(i0.is_finite() && lo <= i0 && i0 <= hi) {
                return Err(Error::invalid(
                    "model.nominal_current",
                    format!("must lie in the current range [{lo}, {hi}] A, got {i0}"),
                ));
            }
            h.nominal_current = i0;
        }
        Ok(h)
    }

    /// The test inputs, checked.
    pub fn test_inputs(&self) -> Result<Vec<(String, TestInput)>> {
        if self.tests.is_empty() {
            return Err(Error::invalid("tests", "needs at least one test input"));
        }
        let mut out: Vec<(String, TestInput)> = Vec::new();
        for (k, t) in self.tests.iter().enumerate() {
            let p = format!("tests[{k}]");
            check_test_name(&p, &t.name, &out)?;
            let need = |key: &str, v: Option<f64>| -> Result<f64> {
                let v = v.ok_or_else(|| Error::invalid(format!("{p}.{key}"), "is required"))?;
                if !v.is_finite() {
                    return Err(Error::invalid(format!("{p}.{key}"), "must be finite"));
                }
                Ok(v)
            };
            let input = match t.kind.as_str() {
                "bump" => TestInput::Bump {
                    height: need("height", t.height)?,
                    t_front: need("t_front", t.t_front)?,
                    t_rear: need("t_rear", t.t_rear)?,
                    width: require_positive(&format!("{p}.width"), need("width", t.width)?)?,
                },
                "sine" => TestInput::Sine {
                    amplitude: need("amplitude", t.amplitude)?,
                    frequency: require_positive(
                        &format!("{p}.frequency"),
                        need("frequency", t.frequency)?,
                    )?,
                    delay: need("delay", t.delay)?,
                },
                other => {
                    return Err(Error::invalid(
                        format!("{p}.type"),
                        format!("unknown test `{other}`; allowed: bump, sine"),
                    ))
                }
            };
            out.push((t.name.clone(), input));
        }
        Ok(out)
    }

    /// `[validation]`: a positive duration ≤ 10⁴ s and between 10 and 10⁷ samples.
    pub fn check_validation(&self) -> Result<()> {
        let v = &self.validation;
        require_positive("validation.duration", v.duration)?;
        require_positive("validation.output_rate", v.output_rate)?;
        if v.duration > 1e4 {
            return Err(Error::invalid("validation.duration", "at most 10000 s"));
        }
        let samples = v.duration * v.output_rate;
        if !(10.0..=1e7).contains(&samples) {
            return Err(Error::invalid(
                "validation.output_rate",
                format!("gives {samples:.0} samples over the duration; allowed: 10 to 10⁷"),
            ));
        }
        Ok(())
    }

    /// The model with its sectors: the envelope of the nonlinear runs on the tests, widened
    /// by `bounds.margin`, then `bounds.given` by name.
    pub fn model(&self) -> Result<HalfCarMr> {
        let mut m = self.base_model()?;
        let inputs: Vec<TestInput> = self.test_inputs()?.into_iter().map(|t| t.1).collect();
        let v = &self.validation;
        self.check_validation()?;
        if !(self.bounds.margin.is_finite() && self.bounds.margin >= 0.0) {
            return Err(Error::invalid("bounds.margin", "must be finite and ≥ 0"));
        }
        let env = envelope_bounds(&m, &m, &inputs, v.duration, self.bounds.margin)?;
        m.bounds = [env[0], env[1], env[2], env[3]];
        let names = m.premise_names();
        override_bounds(&names, &mut m.bounds, &self.bounds.given, "bounds.given")?;
        Ok(m)
    }

    /// The paper variant, with sectors from the envelope of its own premises.
    pub fn paper_model(&self, model: &HalfCarMr) -> Result<Option<HalfCarMrPaper>> {
        let Some(p) = &self.paper_variant else {
            return Ok(None);
        };
        require_positive("paper_variant.gamma", p.gamma)?;
        require_positive("paper_variant.delta", p.delta)?;
        if !p.beta.is_finite() {
            return Err(Error::invalid("paper_variant.beta", "must be finite"));
        }
        let mut pm = HalfCarMrPaper {
            base: HalfCarMr {
                premise_set: PremiseSet::ForcePerAmpere,
                ..model.clone()
            },
            gamma: p.gamma,
            beta: p.beta,
            delta: p.delta,
            bounds: model.bounds,
        };
        let inputs: Vec<TestInput> = self.test_inputs()?.into_iter().map(|t| t.1).collect();
        let env = envelope_bounds(
            model,
            &pm,
            &inputs,
            self.validation.duration,
            self.bounds.margin,
        )?;
        pm.bounds = [env[0], env[1], env[2], env[3]];
        Ok(Some(pm))
    }
}

impl SynthesisSpec {
    /// The weighted performance outputs of `model`, or `None` when none are listed.
    pub fn performance(
        &self,
        model: &dyn TsModel,
        ts: &super::takagi_sugeno::TsSystem,
    ) -> Result<Option<crate::lmi::Performance>> {
        if self.performance.is_empty() {
            return Ok(None);
        }
        let outputs: Vec<(String, f64)> = self
            .performance
            .iter()
            .map(|p| (p.output.clone(), p.weight))
            .collect();
        crate::lmi::Performance::from_outputs(model, ts, &outputs).map(Some)
    }
}

/// A test name names output files: letters, digits, '-', '_', unique, and none of the
/// names the outputs use themselves (`gamma`, `decay_rate`, `<case>-paper`).
pub fn check_test_name<T>(p: &str, name: &str, seen: &[(String, T)]) -> Result<()> {
    if name == "gamma" || name == "decay_rate" || name.ends_with("-paper") {
        return Err(Error::invalid(
            format!("{p}.name"),
            format!("`{name}` is reserved (gamma, decay_rate, *-paper name outputs)"),
        ));
    }
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(Error::invalid(
            format!("{p}.name"),
            "must be non-empty letters, digits, '-' or '_' (it names output files)",
        ));
    }
    if seen.iter().any(|(n, _)| n == name) {
        return Err(Error::invalid(
            format!("{p}.name"),
            format!("`{name}` is used twice"),
        ));
    }
    Ok(())
}

/// Replaces sectors by premise name; unknown names and min ≥ max are located errors.
pub fn override_bounds(
    names: &[&str],
    bounds: &mut [(f64, f64)],
    given: &BTreeMap<String, [f64; 2]>,
    path: &str,
) -> Result<()> {
    for (name, [lo, hi]) in given {
        let Some(j) = names.iter().position(|n| n == name) else {
            return Err(Error::invalid(
                format!("{path}.\"{name}\""),
                format!("unknown premise; allowed: {}", names.join(", ")),
            ));
        };
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(Error::invalid(
                format!("{path}.\"{name}\""),
                format!("must be [min, max] with min < max, got [{lo}, {hi}]"),
            ));
        }
        bounds[j] = (*lo, *hi);
    }
    Ok(())
}

/// Parses a study file's tree (after `scenario::read_tree`).
pub fn parse(tree: toml::Value) -> Result<TsStudySpec> {
    let spec: TsStudySpec = crate::scenario::deserialize_located(tree)?;
    if spec.schema_version != 1 {
        return Err(Error::invalid("schema_version", "unsupported; allowed: 1"));
    }
    Ok(spec)
}

/// The design model's premise names (for synthesis errors).
pub fn premise_names(m: &HalfCarMr) -> Vec<String> {
    m.premises().into_iter().map(|p| p.name).collect()
}
