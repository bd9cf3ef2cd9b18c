//! A T-S study file (`ridelab ts build | validate | synthesize MODEL.toml`) with a model
//! written in TOML (`type = "affine"`), and the tables every T-S study file shares
//! (`[bounds]`, `[validation]`, `[synthesis]`) with the study on a scenario's vehicle
//! (`ts::study`). Every error names its key path (docs/takagi-sugeno.md, "Study file").

use super::affine_model::{AffineModel, AffineSpec};
use super::takagi_sugeno::TsModel;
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
    /// `affine` ([`AffineSpec`]); a study with `type = "vehicle"` is read by
    /// `ts::study` instead.
    pub model: toml::Value,
    #[serde(default)]
    pub bounds: BoundsSpec,
    pub tests: Vec<TestSpec>,
    #[serde(default)]
    pub validation: ValidationSpec,
    #[serde(default)]
    pub synthesis: Option<SynthesisSpec>,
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

/// `[[tests]]` of a model written in TOML: a named free response from `x0`
/// (`type = "initial"`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestSpec {
    pub name: String,
    #[serde(rename = "type")]
    pub kind: String,
    /// Initial state of the free response.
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

impl ValidationSpec {
    /// A positive duration ≤ 10⁴ s and between 10 and 10⁷ samples, each named by its key
    /// (the rate when the samples are out of range).
    pub fn check(&self) -> Result<()> {
        require_positive("validation.duration", self.duration)?;
        require_positive("validation.output_rate", self.output_rate)?;
        let f = crate::number::format;
        if self.duration > 1e4 {
            return Err(Error::invalid(
                "validation.duration",
                format!("{} s; allowed: at most 10000 s", f(self.duration)),
            ));
        }
        let samples = self.duration * self.output_rate;
        if !(10.0..=1e7).contains(&samples) {
            // Named: whichever of the two is farther (in decades) from its default.
            let off = |v: f64, default: f64| (v / default).log10().abs();
            let by_duration =
                off(self.duration, default_duration()) > off(self.output_rate, default_rate());
            let n = crate::number::format_approx(samples.round());
            let (key, what) = if by_duration {
                (
                    "validation.duration",
                    format!(
                        "{} s at validation.output_rate = {} Hz gives about {n} samples",
                        f(self.duration),
                        f(self.output_rate)
                    ),
                )
            } else {
                (
                    "validation.output_rate",
                    format!(
                        "{} Hz over validation.duration = {} s gives about {n} samples",
                        f(self.output_rate),
                        f(self.duration)
                    ),
                )
            };
            return Err(Error::invalid(key, format!("{what}; allowed: 10 to 10⁷")));
        }
        Ok(())
    }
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

/// `[synthesis]` (`ts synthesize`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthesisSpec {
    pub problem: crate::lmi::PdcProblem,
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

    /// `[validation]`: a positive duration ≤ 10⁴ s and between 10 and 10⁷ samples.
    pub fn check_validation(&self) -> Result<()> {
        self.validation.check()
    }
}

impl SynthesisSpec {
    /// Every value of `[synthesis]` that can be checked without the model: finite,
    /// in range, named by its key. Called when the study file is read, so that
    /// `ts build`, `ts validate` and `ts synthesize` refuse the same file alike.
    pub fn validate(&self) -> Result<()> {
        if !(self.decay_rate.is_finite() && self.decay_rate >= 0.0) {
            return Err(Error::invalid(
                "synthesis.decay_rate",
                format!("must be finite and ≥ 0 (s⁻¹), got {}", self.decay_rate),
            ));
        }
        if let Some(r) = self.sample_rate {
            require_positive("synthesis.sample_rate", r)?;
        }
        for (k, p) in self.performance.iter().enumerate() {
            if !(p.weight.is_finite() && p.weight > 0.0) {
                return Err(Error::invalid(
                    format!("synthesis.performance[{k}].weight"),
                    format!("must be finite and > 0, got {}", p.weight),
                ));
            }
        }
        for (name, [lo, hi]) in &self.design_bounds {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(Error::invalid(
                    format!("synthesis.design_bounds.\"{name}\""),
                    format!("must be [min, max] with min < max, got [{lo}, {hi}]"),
                ));
            }
        }
        if let Some(scale) = &self.state_scale {
            for (k, v) in scale.iter().enumerate() {
                require_positive(&format!("synthesis.state_scale[{k}]"), *v)?;
            }
        }
        if let Some(l) = self.input_limit {
            require_positive("synthesis.input_limit", l)?;
        }
        Ok(())
    }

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
    // The model type first: it decides which schema the rest of the file follows (and
    // a parsed spec is always `affine`; `type = "vehicle"` is `ts::study`'s).
    match tree.get("model").and_then(|m| m.get("type")) {
        Some(toml::Value::String(t)) if t == "affine" => {}
        Some(toml::Value::String(t)) => {
            return Err(Error::invalid(
                "model.type",
                format!("unknown model `{t}`; allowed: vehicle, affine"),
            ))
        }
        Some(_) => {
            return Err(Error::invalid(
                "model.type",
                "must be a string; allowed: vehicle, affine",
            ))
        }
        None => {
            return Err(Error::invalid(
                "model.type",
                "is required; allowed: vehicle, affine",
            ))
        }
    }
    let spec: TsStudySpec = crate::scenario::deserialize_located(tree)?;
    if spec.schema_version != 1 {
        return Err(Error::invalid("schema_version", "unsupported; allowed: 1"));
    }
    if let Some(syn) = &spec.synthesis {
        syn.validate()?;
    }
    Ok(spec)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn key(duration: f64, output_rate: f64) -> String {
        match (ValidationSpec {
            duration,
            output_rate,
        })
        .check()
        {
            Err(Error::Invalid { path, .. }) => path,
            other => panic!("accepted or not Invalid: {other:?}"),
        }
    }

    /// Too few or too many samples are refused at whichever key is farther (in decades)
    /// from its default (5 s, 500 Hz): the one the user most likely mistyped.
    #[test]
    fn a_validation_of_too_few_samples_names_the_key_to_change() {
        assert!(ValidationSpec::default().check().is_ok());
        assert_eq!(key(1e-300, 500.0), "validation.duration");
        assert_eq!(key(5.0, 1e-300), "validation.output_rate");
        assert_eq!(key(1.0, 1.0), "validation.output_rate");
        assert_eq!(key(5.0, 1e7), "validation.output_rate");
        assert_eq!(key(2e4, 500.0), "validation.duration");
    }
}
