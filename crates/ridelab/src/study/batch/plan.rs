//! A batch file and its validated plan: the base scenario, the parameters with their
//! distributions, the master seed and the random streams of each run.

use super::distribution::Distribution;
use crate::error::{Error, Result};
use crate::scenario::{apply_override, expand_preset, path, read_tree, Scenario};
use crate::study::beside;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Upper bound on `runs`. The rows are held in memory until the table is written (about
/// 1 KB per run with every metric of a quarter car, less with `metrics = [...]`), so ten
/// million runs is about the most a workstation holds; a typo (`runs = 1e12`) is refused
/// rather than started.
pub const MAX_RUNS: u64 = 10_000_000;

/// A batch (Monte Carlo) file (docs/scenarios.md, "Batches and Monte Carlo").
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BatchSpec {
    pub schema_version: i64,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    /// Base scenario, relative to the batch file.
    pub scenario: String,
    /// Number of runs (1 to [`MAX_RUNS`]).
    pub runs: u64,
    /// Master seed; default the scenario's own `seed` (or 0 without one). Run i draws its
    /// parameters and its random road from streams i of generators seeded by it.
    #[serde(default)]
    pub seed: Option<u64>,
    /// `per-run` (default): every run drives its own random road (stream i);
    /// `common`: every run drives the road of stream 0 (common random numbers, for
    /// comparing designs with less noise).
    #[serde(default)]
    pub road: RoadStreams,
    /// Fixed overrides by parameter path, applied to every run before the parameters.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    #[serde(default)]
    pub parameter: Vec<ParameterSpec>,
    /// Metrics to keep, as names or patterns with `*` (e.g. `body.heave_acc.*`,
    /// `*.tire_force.rel_rms`); default every metric of docs/outputs.md.
    #[serde(default)]
    pub metrics: Option<Vec<String>>,
    /// Presentation of `ridelab montecarlo` (not part of the batch's identity).
    #[serde(default)]
    pub montecarlo: Option<MonteCarloSpec>,
}

/// Which random road each run drives.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RoadStreams {
    #[default]
    PerRun,
    Common,
}

/// `[montecarlo]`: what the statistics report plots.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloSpec {
    /// Metrics with histogram, empirical CDF and convergence plots (default: up to four
    /// of the kept metrics, body acceleration and tyre load first).
    #[serde(default)]
    pub plots: Vec<String>,
}

/// The distribution names of `[[parameter]]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DistributionName {
    Uniform,
    LogUniform,
    Normal,
    Lognormal,
}

/// One `[[parameter]]`: a path and a distribution with its parameters (SI units).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    pub path: String,
    pub distribution: DistributionName,
    /// Bounds: the support of `uniform` and `log-uniform`; an optional truncation of
    /// `normal` and `lognormal`.
    #[serde(default)]
    pub low: Option<f64>,
    #[serde(default)]
    pub high: Option<f64>,
    /// `normal`: mean and standard deviation.
    #[serde(default)]
    pub mean: Option<f64>,
    #[serde(default)]
    pub std: Option<f64>,
    /// `lognormal`: median and the standard deviation of ln x.
    #[serde(default)]
    pub median: Option<f64>,
    #[serde(default)]
    pub sigma: Option<f64>,
}

/// A validated parameter.
#[derive(Debug, Clone)]
pub struct Parameter {
    pub path: String,
    pub distribution: Distribution,
    /// The base scenario holds an integer here: draws are rounded to integers.
    pub integer: bool,
}

impl ParameterSpec {
    /// The distribution, with every key it needs present and no key it does not use.
    fn distribution(&self, at: &str) -> Result<Distribution> {
        use DistributionName as N;
        let name = match self.distribution {
            N::Uniform => "uniform",
            N::LogUniform => "log-uniform",
            N::Normal => "normal",
            N::Lognormal => "lognormal",
        };
        let given = [
            ("low", self.low),
            ("high", self.high),
            ("mean", self.mean),
            ("std", self.std),
            ("median", self.median),
            ("sigma", self.sigma),
        ];
        let (needs, may): (&[&str], &[&str]) = match self.distribution {
            N::Uniform | N::LogUniform => (&["low", "high"], &[]),
            N::Normal => (&["mean", "std"], &["low", "high"]),
            N::Lognormal => (&["median", "sigma"], &["low", "high"]),
        };
        for (k, v) in given {
            if v.is_some() && !needs.contains(&k) && !may.contains(&k) {
                return Err(Error::invalid(
                    format!("{at}.{k}"),
                    format!(
                        "not a parameter of `{name}`; it takes {}",
                        needs
                            .iter()
                            .chain(may)
                            .map(|s| format!("`{s}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
            if v.is_none() && needs.contains(&k) {
                return Err(Error::invalid(
                    format!("{at}.{k}"),
                    format!("missing; `{name}` needs {}", needs.join(" and ")),
                ));
            }
        }
        let need = |v: Option<f64>| v.unwrap_or(f64::NAN);
        let d = match self.distribution {
            N::Uniform => Distribution::Uniform {
                low: need(self.low),
                high: need(self.high),
            },
            N::LogUniform => Distribution::LogUniform {
                low: need(self.low),
                high: need(self.high),
            },
            N::Normal => Distribution::Normal {
                mean: need(self.mean),
                std: need(self.std),
                low: self.low.unwrap_or(f64::NEG_INFINITY),
                high: self.high.unwrap_or(f64::INFINITY),
            },
            N::Lognormal => Distribution::LogNormal {
                median: need(self.median),
                sigma: need(self.sigma),
                low: self.low.unwrap_or(0.0),
                high: self.high.unwrap_or(f64::INFINITY),
            },
        };
        d.validate(at)?;
        Ok(d)
    }
}

/// A validated batch, ready to run: run i's scenario is [`BatchPlan::scenario`]`(i)`.
#[derive(Debug, Clone)]
pub struct BatchPlan {
    pub spec: BatchSpec,
    /// The batch file and its base scenario file.
    pub file: PathBuf,
    pub scenario_file: PathBuf,
    pub parameters: Vec<Parameter>,
    /// The master seed.
    pub seed: u64,
    /// The base scenario's tree after its presets, `set` and the master seed.
    pub(super) base_tree: toml::Value,
    base_dir: PathBuf,
    stem: String,
    /// Metric patterns to keep (none: all).
    metric_patterns: Option<Vec<String>>,
}

/// Seeds the parameter generator apart from the road's: run i's parameters come from
/// stream i of ChaCha8 seeded with `seed ^ PARAMETER_SALT`, its road from stream i of
/// ChaCha8 seeded with `seed` ([`crate::scenario::build::rng`]), so adding a parameter
/// never changes the roads. The salt is "ridelab/p" in ASCII.
const PARAMETER_SALT: u64 = 0x7269_6465_6c61_622f;

/// `*` matches any run of characters (dots included); everything else literally.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !name.starts_with(first) || name.len() < first.len() + last.len() || !name.ends_with(last) {
        return false;
    }
    let mut rest = &name[first.len()..name.len() - last.len()];
    for mid in &parts[1..parts.len() - 1] {
        match rest.find(mid) {
            Some(k) => rest = &rest[k + mid.len()..],
            None => return false,
        }
    }
    true
}

impl BatchPlan {
    /// Checks the spec: schema version, run count, every parameter's path and
    /// distribution, and the base scenario with the parameters at their means, built once
    /// so that bad input fails before any simulation. `file` is the batch file.
    pub fn new(spec: BatchSpec, file: &Path) -> Result<Self> {
        let f = file.display().to_string();
        let err = |p: &str, m: String| Error::invalid(p, m).in_file(&f);
        if spec.schema_version != crate::scenario::schema::SCHEMA_VERSION {
            return Err(err("schema_version", "unsupported; allowed: 1".into()));
        }
        if spec.runs == 0 || spec.runs > MAX_RUNS {
            return Err(err(
                "runs",
                format!("{} is out of range; allowed: 1 to {MAX_RUNS}", spec.runs),
            ));
        }
        let scenario_file = beside(file, &spec.scenario);
        let sf = scenario_file.display().to_string();
        let mut tree = read_tree(&scenario_file).map_err(|e| e.in_file(&sf))?;
        expand_preset(&mut tree).map_err(|e| e.in_file(&sf))?;
        for (k, v) in &spec.set {
            apply_override(&mut tree, k, v.clone())
                .map_err(|e| e.within(&format!("set.\"{k}\"")).in_file(&f))?;
        }
        let scenario_seed = match path::get(&tree, "seed").map_err(|e| e.in_file(&sf))? {
            Some(toml::Value::Integer(s)) if *s >= 0 => Some(*s as u64),
            _ => None,
        };
        let seed = spec.seed.or(scenario_seed).unwrap_or(0);
        // The scenario reads a non-negative i64 seed.
        if seed > i64::MAX as u64 {
            return Err(err(
                "seed",
                format!("{seed} is too large; allowed: 0 to {}", i64::MAX),
            ));
        }
        apply_override(&mut tree, "seed", toml::Value::Integer(seed as i64))
            .map_err(|e| e.in_file(&f))?;
        Self::assemble(spec, file, scenario_file, tree, seed)
    }

    /// The plan from its parts: `tree` is the base scenario after its presets, `set` and
    /// the master seed. Checks the parameters and the metric patterns, and builds the
    /// scenario once with every parameter at its mean. Shared by [`BatchPlan::new`] and
    /// [`BatchPlan::from_payload`], so a plan rebuilt on another machine is checked the
    /// same way.
    pub(super) fn assemble(
        spec: BatchSpec,
        file: &Path,
        scenario_file: PathBuf,
        tree: toml::Value,
        seed: u64,
    ) -> Result<Self> {
        let f = file.display().to_string();
        let err = |p: &str, m: String| Error::invalid(p, m).in_file(&f);
        let mut parameters = Vec::new();
        for (k, p) in spec.parameter.iter().enumerate() {
            let at = format!("parameter[{k}]");
            path::parse(&p.path).map_err(|e| err(&format!("{at}.path"), e.to_string()))?;
            if spec.parameter[..k].iter().any(|q| q.path == p.path) {
                return Err(err(
                    &format!("{at}.path"),
                    format!("`{}` is already a parameter", p.path),
                ));
            }
            let distribution = p.distribution(&at).map_err(|e| e.in_file(&f))?;
            let integer = matches!(path::get(&tree, &p.path), Ok(Some(toml::Value::Integer(_))));
            parameters.push(Parameter {
                path: p.path.clone(),
                distribution,
                integer,
            });
        }
        let metric_patterns = match &spec.metrics {
            Some(m) if m.is_empty() => {
                return Err(err(
                    "metrics",
                    "give at least one name or pattern, or leave `metrics` out for all".into(),
                ))
            }
            Some(m) => Some(m.clone()),
            None => None,
        };
        let plan = Self {
            base_dir: scenario_file
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default(),
            stem: scenario_file
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default(),
            spec,
            file: file.to_path_buf(),
            scenario_file,
            parameters,
            seed,
            base_tree: tree,
            metric_patterns,
        };
        // Built once with every parameter at its distribution's mean: a wrong path or a
        // bad fixed value fails here, before any run; a draw outside a value's range
        // later fails only its own run.
        let means: Vec<f64> = plan
            .parameters
            .iter()
            .map(|p| {
                let m = p.distribution.mean();
                if p.integer {
                    m.round()
                } else {
                    m
                }
            })
            .collect();
        plan.build(0, &means, "every parameter at its distribution's mean")?;
        Ok(plan)
    }

    /// The runs' count.
    pub fn runs(&self) -> u64 {
        self.spec.runs
    }

    /// Parameter values of run `run`, in the order of `parameters`: one uniform draw per
    /// parameter from the run's own parameter stream, through each quantile function.
    pub fn draw(&self, run: u64) -> Vec<f64> {
        use rand_core::Rng as _;
        let mut rng = crate::scenario::build::rng(self.seed ^ PARAMETER_SALT, run);
        self.parameters
            .iter()
            .map(|p| {
                // u = (k + 1/2) 2^-53 for the top 53 bits k: strictly inside (0, 1).
                let k = rng.next_u64() >> 11;
                let u = (k as f64 + 0.5) * (1.0 / 9_007_199_254_740_992.0);
                let x = p.distribution.quantile(u);
                if p.integer {
                    x.round()
                } else {
                    x
                }
            })
            .collect()
    }

    /// Run `run`'s scenario: the base with the run's parameters, on random stream `run`
    /// (or 0 with `road = "common"`). Errors name the batch file and the run.
    pub fn scenario(&self, run: u64) -> Result<Scenario> {
        self.scenario_with(run, &self.draw(run))
    }

    /// Run `run`'s scenario with the given parameter values.
    pub fn scenario_with(&self, run: u64, values: &[f64]) -> Result<Scenario> {
        self.build(run, values, &format!("run {run}"))
    }

    /// The scenario on stream `run` with `values`; errors name the file and `label`.
    fn build(&self, run: u64, values: &[f64], label: &str) -> Result<Scenario> {
        let overrides: Vec<(String, toml::Value)> = self
            .parameters
            .iter()
            .zip(values)
            .map(|(p, v)| {
                let value = if p.integer && v.abs() < 9.0e15 {
                    toml::Value::Integer(*v as i64)
                } else {
                    toml::Value::Float(*v)
                };
                (p.path.clone(), value)
            })
            .collect();
        let stream = match self.spec.road {
            RoadStreams::PerRun => run,
            RoadStreams::Common => 0,
        };
        Scenario::from_tree(
            self.base_tree.clone(),
            &self.base_dir,
            &self.stem,
            &overrides,
            stream,
        )
        .and_then(|s| s.recorded_samples().map(|_| s))
        .map_err(|e| {
            e.in_file(&format!(
                "{} ({label}: {})",
                self.file.display(),
                self.parameters
                    .iter()
                    .zip(values)
                    .map(|(p, v)| format!("{}={}", p.path, crate::study::format_number(*v)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
    }

    /// The base scenario's own value at a parameter path (after presets and `set`), if
    /// it holds a number there.
    pub fn base_value(&self, path: &str) -> Option<f64> {
        match path::get(&self.base_tree, path) {
            Ok(Some(toml::Value::Float(v))) => Some(*v),
            Ok(Some(toml::Value::Integer(v))) => Some(*v as f64),
            _ => None,
        }
    }

    /// The base scenario tree with the given parameter values set: run `values` as a
    /// scenario file of its own (e.g. an optimiser's best design).
    pub fn tree_with(&self, values: &[f64]) -> Result<toml::Value> {
        let mut tree = self.base_tree.clone();
        for (p, v) in self.parameters.iter().zip(values) {
            let value = if p.integer && v.abs() < 9.0e15 {
                toml::Value::Integer(*v as i64)
            } else {
                toml::Value::Float(*v)
            };
            apply_override(&mut tree, &p.path, value)?;
        }
        Ok(tree)
    }

    /// Whether a metric is kept.
    pub fn keeps(&self, metric: &str) -> bool {
        match &self.metric_patterns {
            None => true,
            Some(ps) => ps.iter().any(|p| glob_match(p, metric)),
        }
    }

    /// What identifies this batch's results: the spec without its run count and its
    /// presentation, the base scenario after presets and `set`, and the ridelab version.
    /// A journal written under another identity is not resumed. 64-bit FNV-1a, hex.
    pub fn fingerprint(&self) -> String {
        let mut spec = self.spec.clone();
        spec.runs = 0;
        spec.montecarlo = None;
        spec.name = None;
        spec.description = None;
        let text = format!(
            "{}\n{}\n{}",
            serde_json::to_string(&spec).unwrap_or_default(),
            serde_json::to_string(&self.base_tree).unwrap_or_default(),
            env!("CARGO_PKG_VERSION")
        );
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::glob_match;

    #[test]
    fn globs() {
        assert!(glob_match("body.*", "body.heave_acc.wk_rms"));
        assert!(glob_match("*.tire_force.rel_rms", "fl.tire_force.rel_rms"));
        assert!(!glob_match("*.tire_force.rel_rms", "fl.tire_force.rms"));
        assert!(glob_match("a*b*c", "a-b-c"));
        assert!(!glob_match("a*b*c", "a-c"));
        assert!(glob_match("exact", "exact") && !glob_match("exact", "exactly"));
        assert!(!glob_match("ab*ba", "aba"));
    }
}
