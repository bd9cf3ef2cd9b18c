//! `ridelab sweep SWEEP.toml --out DIR`: parameter variations in parallel, one table row
//! per run, overlay plots.

use crate::error::{CliError, CliResult};
use crate::figures::{overlay, write_plot};
use crate::output::{num, OutDir, Staging};
use crate::report::{render_html, Block};
use crate::study::{beside, load, metric_names, run_all, timing_line, RunPlan};
use ridelab::scenario::{expand_preset, path, read_tree};
use serde::Deserialize;
use std::path::Path;
use std::time::Instant;

/// A sweep file (docs/scenarios.md, "Sweeps").
#[derive(Debug, Deserialize)]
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
    pub set: std::collections::BTreeMap<String, toml::Value>,
    pub parameter: Vec<ParameterSpec>,
    #[serde(default)]
    pub plots: Option<crate::commands::compare::PlotsSpec>,
}

#[derive(Debug, Deserialize)]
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

pub fn cmd(file: &Path, out: &OutDir) -> CliResult<()> {
    let f = file.display().to_string();
    let spec: SweepSpec = load(file)?;
    let err = |p: String, m: String| CliError::new(&f, ridelab::Error::invalid(p, m));
    if spec.schema_version != ridelab::scenario::schema::SCHEMA_VERSION {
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
    let mut base_tree =
        read_tree(&scen).map_err(|e| CliError::new(scen.display().to_string(), e))?;
    expand_preset(&mut base_tree).map_err(|e| CliError::new(scen.display().to_string(), e))?;
    for (k, v) in &spec.set {
        ridelab::scenario::apply_override(&mut base_tree, k, v.clone())
            .map_err(|e| CliError::new(&f, e))?;
    }
    // Values per parameter.
    let mut axes: Vec<(String, Vec<f64>, Option<f64>)> = Vec::new();
    for (k, p) in spec.parameter.iter().enumerate() {
        let at = format!("parameter[{k}]");
        path::parse(&p.path).map_err(|e| err(format!("{at}.path"), e.to_string()))?;
        let base = path::get(&base_tree, &p.path)
            .map_err(|e| err(format!("{at}.path"), e.to_string()))?
            .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)));
        let vals = match (&p.values, &p.factors) {
            (Some(v), None) => v.clone(),
            (None, Some(fs)) => {
                let b = base.ok_or_else(|| err(format!("{at}.factors"), format!("the base scenario has no numeric value at `{}` to scale; give `values`", p.path)))?;
                fs.iter().map(|x| x * b).collect()
            }
            _ => return Err(err(at, "give exactly one of `values` or `factors`".into())),
        };
        if vals.is_empty() || vals.iter().any(|v| !v.is_finite()) {
            return Err(err(
                format!("{at}.values"),
                "needs one or more finite numbers".into(),
            ));
        }
        axes.push((p.path.clone(), vals, base));
    }
    // The runs: rows of (path, value) assignments.
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::new();
    match spec.mode.as_deref().unwrap_or("grid") {
        "grid" => {
            rows.push(Vec::new());
            for (k, (_, vals, _)) in axes.iter().enumerate() {
                rows = rows
                    .into_iter()
                    .flat_map(|r| {
                        vals.iter().map(move |v| {
                            let mut r2 = r.clone();
                            r2.push((k, *v));
                            r2
                        })
                    })
                    .collect();
            }
        }
        "one-at-a-time" => {
            for (k, (_, vals, _)) in axes.iter().enumerate() {
                for v in vals {
                    rows.push(vec![(k, *v)]);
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
    let plans: Vec<RunPlan> =
        rows.iter()
            .enumerate()
            .map(|(i, r)| RunPlan {
                label: r
                    .iter()
                    .map(|(k, v)| format!("{}={}", axes[*k].0, num(*v)))
                    .collect::<Vec<_>>()
                    .join(", ")
                    .to_string()
                    + &format!(" (run {i})"),
                scenario: scen.clone(),
                overrides: spec
                    .set
                    .iter()
                    .map(|(k, v)| (k.clone(), v.clone()))
                    .chain(r.iter().map(|(k, v)| {
                        (axes[*k].0.clone(), value_like(&base_tree, &axes[*k].0, *v))
                    }))
                    .collect(),
            })
            .collect();
    // The base scenario is an input too: --out may not hold it.
    let stage = Staging::new(&out.with_inputs(&[scen.as_path()]))?;
    let t0 = Instant::now();
    let results = run_all(&plans)?;
    let wall = t0.elapsed().as_secs_f64();
    let metrics = metric_names(&results);
    let mut header = vec!["run".to_string()];
    header.extend(axes.iter().map(|a| a.0.clone()));
    header.extend(metrics.iter().cloned());
    let mut text = header.join(",") + "\n";
    for (i, (r, (_, res))) in rows.iter().zip(&results).enumerate() {
        let mut cells = vec![i.to_string()];
        for (k, (_, _, base)) in axes.iter().enumerate() {
            let v = r.iter().find(|(j, _)| *j == k).map(|(_, v)| *v).or(*base);
            cells.push(v.map_or(String::new(), num));
        }
        for m in &metrics {
            cells.push(res.metrics.get(m).map_or(String::new(), |v| num(*v)));
        }
        text += &(cells.join(",") + "\n");
    }
    stage.write("results.csv", &text)?;
    let runs: Vec<(String, &ridelab::sim::Recording)> = rows
        .iter()
        .zip(&results)
        .map(|(r, (_, res))| {
            (
                r.iter()
                    .map(|(k, v)| format!("{}={}", short(&axes[*k].0), num(*v)))
                    .collect::<Vec<_>>()
                    .join(" "),
                &res.recording,
            )
        })
        .collect();
    let channels = match &spec.plots {
        Some(p) if !p.channels.is_empty() => p.channels.clone(),
        _ => vec!["body.heave".to_string(), "body.heave_acc".to_string()],
    };
    let mut blocks = vec![
        Block::Paragraph(spec.description.clone().unwrap_or_default()),
        Block::KeyValues(vec![
            (
                "sweep".into(),
                spec.name.clone().unwrap_or_else(|| f.clone()),
            ),
            ("base scenario".into(), scen.display().to_string()),
            ("ridelab version".into(), env!("CARGO_PKG_VERSION").into()),
            ("timing".into(), timing_line(&results, wall)),
            ("generated".into(), crate::commands::run::timestamp()),
        ]),
    ];
    for ch in &channels {
        if let Some(s) = overlay(ch, std::slice::from_ref(ch), &runs) {
            let svg = write_plot(&stage, &format!("overlay_{}", ch.replace('.', "_")), &s)?;
            blocks.push(Block::Heading(ch.clone()));
            blocks.push(Block::Svg(svg));
        }
    }
    let key: Vec<&String> = metrics
        .iter()
        .filter(|m| channels.iter().any(|c| m.starts_with(&format!("{c}."))))
        .collect();
    blocks.push(Block::Heading("Results".into()));
    blocks.push(Block::Table {
        headers: std::iter::once("run".to_string())
            .chain(axes.iter().map(|a| a.0.clone()))
            .chain(key.iter().map(|m| m.to_string()))
            .collect(),
        rows: rows
            .iter()
            .zip(&results)
            .enumerate()
            .map(|(i, (r, (_, res)))| {
                let mut c = vec![i.to_string()];
                for (k, (_, _, base)) in axes.iter().enumerate() {
                    c.push(
                        r.iter()
                            .find(|(j, _)| *j == k)
                            .map(|(_, v)| *v)
                            .or(*base)
                            .map_or(String::new(), num),
                    );
                }
                c.extend(key.iter().map(|m| {
                    res.metrics
                        .get(*m)
                        .map_or(String::new(), |v| format!("{v:.6}"))
                }));
                c
            })
            .collect(),
    });
    stage.write(
        "report.html",
        render_html(
            &format!("ridelab sweep: {}", spec.name.clone().unwrap_or_default()),
            &blocks,
        ),
    )?;
    let dir = stage.commit()?;
    eprintln!("{}", timing_line(&results, wall));
    eprintln!("wrote {}", dir.display());
    Ok(())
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

/// The last key of a path, for legends.
fn short(p: &str) -> String {
    let parts: Vec<&str> = p.split('.').collect();
    parts
        .iter()
        .rev()
        .take(2)
        .rev()
        .cloned()
        .collect::<Vec<_>>()
        .join(".")
}
