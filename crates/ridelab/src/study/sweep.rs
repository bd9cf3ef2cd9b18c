//! Sweep: parameter variations of one scenario, on a grid (every combination) or one at a
//! time, one run per row (docs/scenarios.md, "Sweeps").

use super::plan::{metric_names, run_all, RunPlan};
use super::run::RunResult;
use super::{beside, format_number};
use crate::error::{Error, Result};
use crate::scenario::{apply_override, expand_preset, path, read_tree, Scenario};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A sweep file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    pub schema_version: i64,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    /// Base scenario, relative to the sweep file.
    pub scenario: String,
    /// "grid" (every combination, default) or "one-at-a-time" (each parameter alone,
    /// the others at their base values).
    #[serde(default)]
    pub mode: Option<String>,
    /// Fixed overrides by parameter path, applied to every run before the parameters
    /// (e.g. the controller whose gains are swept).
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    pub parameter: Vec<ParameterSpec>,
    #[serde(default)]
    pub plots: Option<SweepPlotsSpec>,
}

/// `[plots]` of a sweep.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepPlotsSpec {
    /// Channels overlaid over all runs, one plot each; their `rms`, `wk_rms` and `peak`
    /// are also plotted against each parameter.
    #[serde(default)]
    pub channels: Vec<String>,
    /// More metrics plotted against each parameter, by name (e.g.
    /// `corner_mean.body_vel.rms`).
    #[serde(default)]
    pub metrics: Vec<String>,
    /// Values marked by vertical lines on the plots against a parameter (named designs,
    /// baselines), besides the base scenario's value.
    #[serde(default)]
    pub mark: Vec<MarkSpec>,
}

/// `[[plots.mark]]`: a labelled value of one swept parameter.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkSpec {
    /// The swept parameter's path (default: the first `[[parameter]]`).
    #[serde(default)]
    pub parameter: Option<String>,
    /// The value, in the parameter's SI unit.
    pub value: f64,
    pub label: String,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Parameter path (docs/scenarios.md).
    pub path: String,
    /// Absolute values (SI).
    #[serde(default)]
    pub values: Option<Vec<f64>>,
    /// Multiples of the base scenario's value.
    #[serde(default)]
    pub factors: Option<Vec<f64>>,
}

/// One varied parameter: its path, its values, and its value in the base scenario.
#[derive(Debug, Clone)]
pub struct Axis {
    pub path: String,
    pub values: Vec<f64>,
    pub base: Option<f64>,
    /// The sweep file's key that lists the values: `parameter[k].values` or
    /// `parameter[k].factors` (value `j` is at `KEY[j]`).
    pub key: String,
}

/// A validated sweep, ready to run.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    pub spec: SweepSpec,
    /// The base scenario file.
    pub scenario: PathBuf,
    pub axes: Vec<Axis>,
    /// Per run: the (axis index, value) pairs it sets; other axes keep their base value.
    pub rows: Vec<Vec<(usize, f64)>>,
    pub plans: Vec<RunPlan>,
}

/// The value to set: an integer where the base scenario has an integer and the value is
/// whole (e.g. a seed), a float otherwise.
fn value_like(base: &toml::Value, p: &str, v: f64) -> toml::Value {
    match path::get(base, p) {
        Ok(Some(toml::Value::Integer(_))) if v.fract() == 0.0 && v.abs() < 9.0e15 => {
            toml::Value::Integer(v as i64)
        }
        _ => toml::Value::Float(v),
    }
}

impl SweepPlan {
    /// Checks the spec against its base scenario (every path must exist where `factors`
    /// scale it, every value finite) and lays out the runs; `file` is the sweep file.
    pub fn new(spec: SweepSpec, file: &Path) -> Result<Self> {
        let f = file.display().to_string();
        let err = |p: String, m: String| Error::invalid(p, m).in_file(&f);
        if spec.schema_version != crate::scenario::schema::SCHEMA_VERSION {
            return Err(err(
                "schema_version".into(),
                "unsupported; allowed: 1".into(),
            ));
        }
        if spec.parameter.is_empty() {
            return Err(err(
                "parameter".into(),
                "needs at least one [[parameter]]".into(),
            ));
        }
        let scen = beside(file, &spec.scenario);
        let sf = scen.display().to_string();
        let mut base_tree = read_tree(&scen).map_err(|e| e.in_file(&sf))?;
        expand_preset(&mut base_tree).map_err(|e| e.in_file(&sf))?;
        for (k, v) in &spec.set {
            apply_override(&mut base_tree, k, v.clone()).map_err(|e| e.in_file(&f))?;
        }
        let mut axes = Vec::new();
        for (k, p) in spec.parameter.iter().enumerate() {
            let at = format!("parameter[{k}]");
            path::parse(&p.path).map_err(|e| err(format!("{at}.path"), e.to_string()))?;
            let base = path::get(&base_tree, &p.path)
                .map_err(|e| err(format!("{at}.path"), e.to_string()))?
                .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)));
            let values = match (&p.values, &p.factors) {
                (Some(v), None) => v.clone(),
                (None, Some(fs)) => {
                    let b = base.ok_or_else(|| err(format!("{at}.factors"), format!("the base scenario has no numeric value at `{}` to scale; give `values`", p.path)))?;
                    fs.iter().map(|x| x * b).collect()
                }
                _ => return Err(err(at, "give exactly one of `values` or `factors`".into())),
            };
            // The key the user wrote: `values`, or `factors` (whose product with the base
            // value is the value run).
            let key = if p.values.is_some() {
                "values"
            } else {
                "factors"
            };
            if values.is_empty() {
                return Err(err(
                    format!("{at}.{key}"),
                    "needs one or more finite numbers".into(),
                ));
            }
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                let given = p
                    .values
                    .as_ref()
                    .or(p.factors.as_ref())
                    .map_or(f64::NAN, |v| v[i]);
                return Err(err(
                    format!("{at}.{key}[{i}]"),
                    if key == "factors" && given.is_finite() {
                        format!(
                            "{given} × the base value {} is not a finite number",
                            base.unwrap_or(f64::NAN)
                        )
                    } else {
                        format!("must be a finite number, got {given}")
                    },
                ));
            }
            axes.push(Axis {
                path: p.path.clone(),
                values,
                base,
                key: format!("{at}.{key}"),
            });
        }
        for (i, m) in spec.plots.iter().flat_map(|p| p.mark.iter()).enumerate() {
            let at = format!("plots.mark[{i}]");
            if let Some(p) = &m.parameter {
                if !axes.iter().any(|a| &a.path == p) {
                    let swept: Vec<&str> = axes.iter().map(|a| a.path.as_str()).collect();
                    return Err(err(
                        format!("{at}.parameter"),
                        format!("`{p}` is not swept; allowed: {}", swept.join(", ")),
                    ));
                }
            }
            if !m.value.is_finite() {
                return Err(err(format!("{at}.value"), "must be a finite number".into()));
            }
            if m.label.trim().is_empty() {
                return Err(err(format!("{at}.label"), "must not be empty".into()));
            }
        }
        // Per run: the (axis, value index) pairs it sets.
        let mut picks: Vec<Vec<(usize, usize)>> = Vec::new();
        match spec.mode.as_deref().unwrap_or("grid") {
            "grid" => {
                picks.push(Vec::new());
                for (k, a) in axes.iter().enumerate() {
                    picks = picks
                        .into_iter()
                        .flat_map(|r| {
                            (0..a.values.len()).map(move |j| {
                                let mut r2 = r.clone();
                                r2.push((k, j));
                                r2
                            })
                        })
                        .collect();
                }
            }
            "one-at-a-time" => {
                for (k, a) in axes.iter().enumerate() {
                    for j in 0..a.values.len() {
                        picks.push(vec![(k, j)]);
                    }
                }
            }
            other => {
                return Err(err(
                    "mode".into(),
                    format!("unknown mode `{other}`; allowed: grid, one-at-a-time"),
                ))
            }
        }
        let rows: Vec<Vec<(usize, f64)>> = picks
            .iter()
            .map(|r| r.iter().map(|&(k, j)| (k, axes[k].values[j])).collect())
            .collect();
        let plans = rows
            .iter()
            .zip(&picks)
            .enumerate()
            .map(|(i, (r, pick))| RunPlan {
                label: r
                    .iter()
                    .map(|(k, v)| format!("{}={}", axes[*k].path, format_number(*v)))
                    .collect::<Vec<_>>()
                    .join(", ")
                    + &format!(" (run {i})"),
                origin: Some((
                    file.to_path_buf(),
                    pick.iter()
                        .map(|&(k, j)| format!("{}[{j}]", axes[k].key))
                        .collect::<Vec<_>>()
                        .join(", "),
                )),
                scenario: scen.clone(),
                overrides: spec
                    .set
                    .iter()
                    .map(|(k, v)| (k.clone(), v.clone()))
                    .chain(r.iter().map(|(k, v)| {
                        (
                            axes[*k].path.clone(),
                            value_like(&base_tree, &axes[*k].path, *v),
                        )
                    }))
                    .collect(),
            })
            .collect();
        Ok(Self {
            spec,
            scenario: scen,
            axes,
            rows,
            plans,
        })
    }

    /// The value of axis `k` in run `i`: the run's own, or the base scenario's.
    pub fn value(&self, i: usize, k: usize) -> Option<f64> {
        self.rows[i]
            .iter()
            .find(|(j, _)| *j == k)
            .map(|(_, v)| *v)
            .or(self.axes[k].base)
    }

    /// Builds every run, then runs them in parallel (`on_done` after each).
    pub fn run(self, on_done: &(dyn Fn() + Sync)) -> Result<Sweep> {
        let t0 = Instant::now();
        let runs = run_all(&self.plans, on_done)?;
        let wall_time_s = t0.elapsed().as_secs_f64();
        let metrics = metric_names(&runs);
        Ok(Sweep {
            plan: self,
            runs,
            metrics,
            wall_time_s,
        })
    }
}

/// The finished sweep: every run's scenario and result, in row order.
pub struct Sweep {
    pub plan: SweepPlan,
    pub runs: Vec<(Scenario, RunResult)>,
    /// Every metric of any run, sorted.
    pub metrics: Vec<String>,
    pub wall_time_s: f64,
}
