//! An optimisation file and its validated plan (docs/scenarios.md, "Optimisation").

use super::expr::{Constraint, Expr};
use crate::error::{Error, Result};
use crate::study::batch::plan::{DistributionName, ParameterSpec};
use crate::study::batch::{BatchPlan, BatchSpec, RoadStreams};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Upper bound on `optimize.max_evaluations`.
pub const MAX_EVALUATIONS: u64 = 1_000_000;

/// An optimisation file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizeSpec {
    pub schema_version: i64,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    /// Base scenario, relative to this file.
    pub scenario: String,
    /// Seed of the optimiser and master seed of the roads; default the scenario's seed.
    #[serde(default)]
    pub seed: Option<u64>,
    /// `common` (default): every evaluation on the road of stream 0, so designs are
    /// compared on the same road (a fixed road seed); `per-run`: evaluation i on stream i.
    #[serde(default = "common")]
    pub road: RoadStreams,
    /// Fixed overrides by parameter path.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    /// The design variables.
    pub parameter: Vec<DesignVariable>,
    pub optimize: OptimizerSpec,
}

fn common() -> RoadStreams {
    RoadStreams::Common
}

/// How a variable maps onto the optimiser's unit interval.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scale {
    #[default]
    Linear,
    /// Uniform in ln x: for coefficients whose range spans decades.
    Log,
}

/// One `[[parameter]]`: a path with bounds (SI units) and an optional start.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DesignVariable {
    pub path: String,
    pub low: f64,
    pub high: f64,
    #[serde(default)]
    pub scale: Scale,
    /// Where CMA-ES and Nelder–Mead start (default the middle of the range, in `scale`).
    #[serde(default)]
    pub start: Option<f64>,
}

/// The optimisers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MethodName {
    #[default]
    CmaEs,
    NelderMead,
    Nsga2,
}

/// `[optimize]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizerSpec {
    #[serde(default)]
    pub method: MethodName,
    /// The one objective of `cma-es` and `nelder-mead` (minimised).
    #[serde(default)]
    pub objective: Option<String>,
    /// The two or three objectives of `nsga2` (each minimised).
    #[serde(default)]
    pub objectives: Option<Vec<String>>,
    /// `expression <= value` or `expression >= value`.
    #[serde(default)]
    pub constraints: Vec<String>,
    pub max_evaluations: u64,
    /// Population (0: CMA-ES 4 + ⌊3 ln n⌋; NSGA-II 40).
    #[serde(default)]
    pub population: usize,
    /// CMA-ES restarts with doubled population (default 4).
    #[serde(default)]
    pub restarts: Option<usize>,
    /// Convergence in the unit cube (default 1e-4) and relative in the objective
    /// (default 1e-9).
    #[serde(default)]
    pub tol_x: Option<f64>,
    #[serde(default)]
    pub tol_fun: Option<f64>,
    /// CMA-ES initial step size in the unit cube (default 0.3); Nelder–Mead's first
    /// simplex edge (default 0.1).
    #[serde(default)]
    pub step: Option<f64>,
}

/// A validated optimisation.
#[derive(Debug, Clone)]
pub struct OptimizePlan {
    pub spec: OptimizeSpec,
    /// The evaluations as a batch: evaluation i is run i (parameters given, not drawn);
    /// `runs` is the evaluation budget.
    pub batch: BatchPlan,
    pub objectives: Vec<(String, Expr)>,
    pub constraints: Vec<Constraint>,
}

impl OptimizePlan {
    /// Checks the file: the variables and their bounds, the method against the number
    /// of objectives, every expression's syntax, and the base scenario (through the
    /// batch plan, built once with every variable at the middle of its range).
    pub fn new(spec: OptimizeSpec, file: &Path) -> Result<Self> {
        let f = file.display().to_string();
        let err = |p: &str, m: String| Error::invalid(p, m).in_file(&f);
        if spec.parameter.is_empty() {
            return Err(err(
                "parameter",
                "give at least one [[parameter]] (path, low, high)".into(),
            ));
        }
        for (k, p) in spec.parameter.iter().enumerate() {
            let at = format!("parameter[{k}]");
            if !(p.low.is_finite() && p.high.is_finite() && p.low < p.high) {
                return Err(err(
                    &format!("{at}.high"),
                    format!(
                        "bounds must be finite with low < high, got {} and {}",
                        p.low, p.high
                    ),
                ));
            }
            if p.scale == Scale::Log && p.low <= 0.0 {
                return Err(err(
                    &format!("{at}.low"),
                    format!("scale = \"log\" needs low > 0, got {}", p.low),
                ));
            }
            if let Some(s) = p.start {
                if !(s >= p.low && s <= p.high) {
                    return Err(err(
                        &format!("{at}.start"),
                        format!("{s} is outside [{}, {}]", p.low, p.high),
                    ));
                }
            }
        }
        let o = &spec.optimize;
        if o.max_evaluations == 0 || o.max_evaluations > MAX_EVALUATIONS {
            return Err(err(
                "optimize.max_evaluations",
                format!(
                    "{} is out of range; allowed: 1 to {MAX_EVALUATIONS}",
                    o.max_evaluations
                ),
            ));
        }
        let objectives: Vec<(String, String)> = match (o.method, &o.objective, &o.objectives) {
            (MethodName::Nsga2, None, Some(v)) if (2..=3).contains(&v.len()) => v
                .iter()
                .enumerate()
                .map(|(k, t)| (format!("optimize.objectives[{k}]"), t.clone()))
                .collect(),
            (MethodName::Nsga2, _, _) => {
                return Err(err(
                    "optimize.objectives",
                    "method = \"nsga2\" takes two or three `objectives = [..]` (and no `objective`)".into(),
                ))
            }
            (_, Some(t), None) => vec![("optimize.objective".into(), t.clone())],
            _ => {
                return Err(err(
                    "optimize.objective",
                    "`cma-es` and `nelder-mead` take one `objective = \"..\"`; for two or three objectives use method = \"nsga2\" with `objectives`".into(),
                ))
            }
        };
        let objectives = objectives
            .into_iter()
            .map(|(at, t)| {
                Expr::parse(&t, &at)
                    .map(|e| (t, e))
                    .map_err(|e| e.in_file(&f))
            })
            .collect::<Result<Vec<_>>>()?;
        let constraints = o
            .constraints
            .iter()
            .enumerate()
            .map(|(k, t)| {
                Constraint::parse(t, &format!("optimize.constraints[{k}]"))
                    .map_err(|e| e.in_file(&f))
            })
            .collect::<Result<Vec<_>>>()?;
        for (key, v) in [
            ("optimize.tol_x", o.tol_x),
            ("optimize.tol_fun", o.tol_fun),
            ("optimize.step", o.step),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(err(key, format!("must be a finite number > 0, got {v}")));
                }
            }
        }
        // The first generation must fit in the budget, or nothing would run.
        let n = spec.parameter.len();
        let first = match o.method {
            MethodName::CmaEs if o.population == 0 => 4 + (3.0 * (n as f64).ln()).floor() as usize,
            MethodName::CmaEs => o.population.max(2),
            MethodName::NelderMead => n + 1,
            MethodName::Nsga2 => (if o.population == 0 { 40 } else { o.population })
                .max(4)
                .div_ceil(2)
                .saturating_mul(2),
        };
        if first as u64 > o.max_evaluations {
            return Err(err(
                "optimize.max_evaluations",
                format!(
                    "{} is less than the first generation ({first} evaluations{}); allowed: {first} or more",
                    o.max_evaluations,
                    if o.population > 0 { ", from `population`" } else { "" }
                ),
            ));
        }
        if o.method == MethodName::NelderMead && o.step.is_some_and(|s| s > 0.5) {
            return Err(err(
                "optimize.step",
                format!(
                    "{} is too large for the first simplex; allowed: up to 0.5 (of the unit range)",
                    o.step.unwrap_or(0.0)
                ),
            ));
        }
        let batch_spec = BatchSpec {
            schema_version: spec.schema_version,
            name: spec.name.clone(),
            description: spec.description.clone(),
            scenario: spec.scenario.clone(),
            runs: o.max_evaluations,
            seed: spec.seed,
            road: spec.road,
            set: spec.set.clone(),
            parameter: spec
                .parameter
                .iter()
                .map(|p| ParameterSpec {
                    path: p.path.clone(),
                    distribution: match p.scale {
                        Scale::Linear => DistributionName::Uniform,
                        Scale::Log => DistributionName::LogUniform,
                    },
                    low: Some(p.low),
                    high: Some(p.high),
                    mean: None,
                    std: None,
                    median: None,
                    sigma: None,
                })
                .collect(),
            metrics: None,
            montecarlo: None,
        };
        let batch = BatchPlan::new(batch_spec, file)?;
        Ok(Self {
            spec,
            batch,
            objectives,
            constraints,
        })
    }

    /// A unit-cube point as parameter values (integers rounded).
    pub fn to_values(&self, x: &[f64]) -> Vec<f64> {
        self.spec
            .parameter
            .iter()
            .zip(x)
            .zip(&self.batch.parameters)
            .map(|((p, &u), bp)| {
                let v = match p.scale {
                    Scale::Linear => p.low + u * (p.high - p.low),
                    Scale::Log => (p.low.ln() + u * (p.high.ln() - p.low.ln())).exp(),
                };
                // Rounding in the exponential can step past a bound.
                let v = v.clamp(p.low, p.high);
                if bp.integer {
                    v.round()
                } else {
                    v
                }
            })
            .collect()
    }

    /// Parameter values as a unit-cube point.
    pub fn to_unit(&self, values: &[f64]) -> Vec<f64> {
        self.spec
            .parameter
            .iter()
            .zip(values)
            .map(|(p, &v)| match p.scale {
                Scale::Linear => (v - p.low) / (p.high - p.low),
                Scale::Log => (v.ln() - p.low.ln()) / (p.high.ln() - p.low.ln()),
            })
            .collect()
    }

    /// Where CMA-ES and Nelder–Mead start, in the unit cube.
    pub fn start(&self) -> Vec<f64> {
        let v: Vec<f64> = self
            .spec
            .parameter
            .iter()
            .map(|p| match (p.start, p.scale) {
                (Some(s), _) => s,
                (None, Scale::Linear) => 0.5 * (p.low + p.high),
                (None, Scale::Log) => (p.low * p.high).sqrt(),
            })
            .collect();
        self.to_unit(&v)
    }

    /// The base scenario's own values of the variables (its design before optimising),
    /// when it holds every one within the bounds.
    pub fn baseline(&self) -> Option<Vec<f64>> {
        self.spec
            .parameter
            .iter()
            .map(|p| {
                self.batch
                    .base_value(&p.path)
                    .filter(|v| *v >= p.low && *v <= p.high)
            })
            .collect()
    }

    /// What identifies this optimisation's evaluations: the batch's identity (scenario,
    /// `set`, bounds, seed, road, version) and the optimiser's settings. 64-bit FNV-1a.
    pub fn fingerprint(&self) -> String {
        let mut o = self.spec.optimize.clone();
        o.max_evaluations = 0;
        let text = format!(
            "{}\n{}\n{}",
            self.batch.fingerprint(),
            serde_json::to_string(&o).unwrap_or_default(),
            serde_json::to_string(&self.spec.parameter).unwrap_or_default()
        );
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}
