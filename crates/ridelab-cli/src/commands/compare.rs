//! `ridelab compare STUDY.toml --out DIR`: several configurations side by side.

use crate::error::{CliError, CliResult};
use crate::figures::{self, overlay, write_plot};
use crate::output::{OutDir, Staging};
use crate::report::{render_html, Block};
use crate::study::{beside, load, metric_names, run_all, timing_line, RunPlan};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// A comparison study file (docs/scenarios.md, "Comparison studies").
#[derive(Debug, Deserialize)]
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

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    pub metrics: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigSpec {
    pub name: String,
    /// Scenario file, relative to the study file.
    pub scenario: String,
    /// Overrides by parameter path.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Default, Deserialize)]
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

pub fn cmd(file: &Path, out: &OutDir) -> CliResult<()> {
    let f = file.display().to_string();
    let spec: CompareSpec = load(file)?;
    if spec.schema_version != ridelab::scenario::schema::SCHEMA_VERSION {
        return Err(CliError::new(
            &f,
            ridelab::Error::invalid("schema_version", "unsupported; allowed: 1"),
        ));
    }
    if spec.config.is_empty() {
        return Err(CliError::new(
            &f,
            ridelab::Error::invalid("config", "needs at least one [[config]]"),
        ));
    }
    let mut names = std::collections::BTreeSet::new();
    for (k, c) in spec.config.iter().enumerate() {
        if !names.insert(c.name.clone()) {
            return Err(CliError::new(
                &f,
                ridelab::Error::invalid(
                    format!("config[{k}].name"),
                    format!("duplicate configuration name `{}`", c.name),
                ),
            ));
        }
    }
    let base_idx = spec
        .config
        .iter()
        .position(|c| c.name == spec.baseline)
        .ok_or_else(|| {
            let all: Vec<&str> = spec.config.iter().map(|c| c.name.as_str()).collect();
            CliError::new(
                &f,
                ridelab::Error::invalid(
                    "baseline",
                    format!(
                        "unknown configuration `{}`; allowed: {}",
                        spec.baseline,
                        all.join(", ")
                    ),
                ),
            )
        })?;
    let plans: Vec<RunPlan> = spec
        .config
        .iter()
        .map(|c| RunPlan {
            label: c.name.clone(),
            scenario: beside(file, &c.scenario),
            overrides: c.set.iter().map(|(k, v)| (k.clone(), v.clone())).collect(),
        })
        .collect();
    // The scenarios the configurations read are inputs too: --out may not hold them.
    let inputs: Vec<&Path> = plans.iter().map(|p| p.scenario.as_path()).collect();
    let stage = Staging::new(&out.with_inputs(&inputs))?;
    let t0 = Instant::now();
    let results = run_all(&plans)?;
    let wall = t0.elapsed().as_secs_f64();
    let metrics = metric_names(&results);
    let mut header = vec!["config".to_string()];
    header.extend(metrics.iter().cloned());
    header.extend(metrics.iter().map(|m| format!("{m}.change_pct")));
    let base = &results[base_idx].1.metrics;
    let mut text = header.join(",");
    text.push('\n');
    let mut rows = Vec::new();
    for (c, (_, r)) in spec.config.iter().zip(&results) {
        let vals: Vec<Option<f64>> = metrics.iter().map(|m| r.metrics.get(m).copied()).collect();
        let pct: Vec<Option<f64>> = metrics
            .iter()
            .map(|m| change_pct(r.metrics.get(m).copied(), base.get(m).copied()))
            .collect();
        let cells: Vec<String> = vals
            .iter()
            .chain(&pct)
            .map(|v| v.map_or(String::new(), crate::output::num))
            .collect();
        text.push_str(&format!("{},{}\n", csv_field(&c.name), cells.join(",")));
        rows.push((c.name.clone(), vals, pct));
    }
    stage.write("comparison.csv", &text)?;
    let runs: Vec<(String, &ridelab::sim::Recording)> = spec
        .config
        .iter()
        .zip(&results)
        .map(|(c, (_, r))| (c.name.clone(), &r.recording))
        .collect();
    let mut blocks = vec![
        Block::Paragraph(spec.description.clone().unwrap_or_default()),
        Block::KeyValues(vec![
            (
                "study".into(),
                spec.name.clone().unwrap_or_else(|| f.clone()),
            ),
            ("baseline".into(), spec.baseline.clone()),
            ("ridelab version".into(), env!("CARGO_PKG_VERSION").into()),
            ("timing".into(), timing_line(&results, wall)),
            ("generated".into(), crate::commands::run::timestamp()),
        ]),
    ];
    // Headline table: the study's chosen metrics, or the body r.m.s. and Wk metrics.
    let headline: Vec<&String> = match &spec.table {
        Some(t) => {
            if let Some((k, m)) = t
                .metrics
                .iter()
                .enumerate()
                .find(|(_, m)| !metrics.contains(m))
            {
                return Err(CliError::new(
                    &f,
                    ridelab::Error::invalid(
                        format!("table.metrics[{k}]"),
                        format!("no run has metric `{m}` (metrics.json of a run lists the names)"),
                    ),
                ));
            }
            t.metrics.iter().collect()
        }
        None => metrics
            .iter()
            .filter(|m| {
                m.ends_with(".rms") && (m.starts_with("body.") || m.starts_with("seat."))
                    || m.ends_with(".wk_rms")
            })
            .collect(),
    };
    blocks.push(Block::Heading(
        "Metrics, change against the baseline".into(),
    ));
    // One row per metric, one column per configuration (value and change in %).
    blocks.push(Block::Table {
        headers: std::iter::once("metric".to_string())
            .chain(rows.iter().map(|(n, _, _)| n.clone()))
            .collect(),
        rows: headline
            .iter()
            .map(|m| {
                let k = metrics.iter().position(|x| x == *m).unwrap_or(0);
                std::iter::once(m.to_string())
                    .chain(rows.iter().map(|(_, vals, pct)| match (vals[k], pct[k]) {
                        (Some(v), Some(p)) if p != 0.0 => format!("{v:.5} ({p:+.1} %)"),
                        (Some(v), _) => format!("{v:.5}"),
                        _ => String::new(),
                    }))
                    .collect()
            })
            .collect(),
    });
    let plots = match &spec.plots {
        Some(p) if !p.channels.is_empty() => {
            let mut v = Vec::new();
            for ch in &p.channels {
                if let Some(s) = overlay(ch, std::slice::from_ref(ch), &runs) {
                    v.push((ch.clone(), write_plot(&stage, &ch.replace('.', "_"), &s)?));
                }
            }
            v
        }
        _ => figures::standard_plots(&stage, &runs)?,
    };
    for (title, svg) in plots {
        blocks.push(Block::Heading(title));
        blocks.push(Block::Svg(svg));
    }
    for (c, (s, r)) in spec.config.iter().zip(&results) {
        blocks.push(Block::Heading(format!("Configuration `{}`", c.name)));
        blocks.push(Block::Paragraph(crate::commands::run::summary_line(
            &s.name, r,
        )));
        blocks.push(Block::Pre(s.as_run_toml()));
    }
    stage.write(
        "report.html",
        render_html(
            &format!("ridelab compare: {}", spec.name.clone().unwrap_or_default()),
            &blocks,
        ),
    )?;
    let dir = stage.commit()?;
    for (c, (_, r)) in spec.config.iter().zip(&results) {
        eprintln!("{}", crate::commands::run::summary_line(&c.name, r));
    }
    eprintln!("{}", timing_line(&results, wall));
    eprintln!("wrote {}", dir.display());
    Ok(())
}

/// Quotes a CSV field if it needs it.
pub fn csv_field(s: &str) -> String {
    if s.contains(',') || s.contains('"') || s.contains('\n') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
