//! Compare: several configurations of a scenario side by side, each metric's change
//! against a baseline configuration (docs/scenarios.md, "Comparison studies").

use super::plan::{metric_names, run_all, RunPlan};
use super::run::RunResult;
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// A comparison study file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareSpec {
    pub schema_version: i64,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    /// Name of the configuration the `change_pct` columns are relative to.
    pub baseline: String,
    pub config: Vec<ConfigSpec>,
    #[serde(default)]
    pub plots: Option<PlotsSpec>,
    /// The report's headline table: these metrics, in this order, with their change
    /// against the baseline (default: body r.m.s. and Wk metrics).
    #[serde(default)]
    pub table: Option<TableSpec>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    pub metrics: Vec<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigSpec {
    pub name: String,
    /// Scenario file, relative to the study file.
    pub scenario: String,
    /// Overrides by parameter path.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotsSpec {
    /// Channels to overlay, one plot each (default: the standard plots).
    #[serde(default)]
    pub channels: Vec<String>,
}

/// 100·(x − baseline)/baseline; `None` where either is missing or the baseline is 0.
pub fn change_pct(x: Option<f64>, base: Option<f64>) -> Option<f64> {
    match (x, base) {
        (Some(x), Some(b)) if b != 0.0 => Some(100.0 * (x - b) / b),
        _ => None,
    }
}

/// A validated comparison, ready to run: one [`RunPlan`] per configuration.
#[derive(Debug, Clone)]
pub struct ComparePlan {
    pub spec: CompareSpec,
    pub plans: Vec<RunPlan>,
    /// Index of the baseline configuration.
    pub baseline: usize,
}

impl ComparePlan {
    /// Checks the spec (schema version, at least one configuration, unique names, a
    /// known baseline); `file` is the study file, which errors name and scenario paths
    /// are relative to.
    pub fn new(spec: CompareSpec, file: &Path) -> Result<Self> {
        let f = file.display().to_string();
        let err = |e: Error| e.in_file(&f);
        if spec.schema_version != crate::scenario::schema::SCHEMA_VERSION {
            return Err(err(Error::invalid(
                "schema_version",
                "unsupported; allowed: 1",
            )));
        }
        if spec.config.is_empty() {
            return Err(err(Error::invalid(
                "config",
                "needs at least one [[config]]",
            )));
        }
        let mut names = std::collections::BTreeSet::new();
        for (k, c) in spec.config.iter().enumerate() {
            if !names.insert(c.name.clone()) {
                return Err(err(Error::invalid(
                    format!("config[{k}].name"),
                    format!("duplicate configuration name `{}`", c.name),
                )));
            }
        }
        let baseline = spec
            .config
            .iter()
            .position(|c| c.name == spec.baseline)
            .ok_or_else(|| {
                let all: Vec<&str> = spec.config.iter().map(|c| c.name.as_str()).collect();
                err(Error::invalid(
                    "baseline",
                    format!(
                        "unknown configuration `{}`; allowed: {}",
                        spec.baseline,
                        all.join(", ")
                    ),
                ))
            })?;
        let plans = spec
            .config
            .iter()
            .enumerate()
            .map(|(i, c)| RunPlan {
                label: c.name.clone(),
                scenario: super::beside(file, &c.scenario),
                overrides: c.set.iter().map(|(k, v)| (k.clone(), v.clone())).collect(),
                origin: Some((file.to_path_buf(), format!("config[{i}]"))),
            })
            .collect();
        Ok(Self {
            spec,
            plans,
            baseline,
        })
    }

    /// Builds every configuration, then runs them in parallel (`on_done` after each).
    pub fn run(self, on_done: &(dyn Fn() + Sync)) -> Result<Comparison> {
        let t0 = Instant::now();
        let runs = run_all(&self.plans, on_done)?;
        let wall_time_s = t0.elapsed().as_secs_f64();
        let metrics = metric_names(&runs);
        Ok(Comparison {
            plan: self,
            runs,
            metrics,
            wall_time_s,
        })
    }
}

/// The finished comparison: every configuration's scenario and run, in the study's
/// order, and the union of their metric names.
pub struct Comparison {
    pub plan: ComparePlan,
    pub runs: Vec<(Scenario, RunResult)>,
    /// Every metric of any run, sorted.
    pub metrics: Vec<String>,
    pub wall_time_s: f64,
}

impl Comparison {
    /// Metric `m` of configuration `k`, if that run has it.
    pub fn value(&self, k: usize, m: &str) -> Option<f64> {
        self.runs[k].1.metrics.get(m)
    }
    /// 100·(x − baseline)/baseline of metric `m` for configuration `k`.
    pub fn change_pct(&self, k: usize, m: &str) -> Option<f64> {
        change_pct(self.value(k, m), self.value(self.plan.baseline, m))
    }
}
