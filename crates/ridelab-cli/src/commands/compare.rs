//! `ridelab compare STUDY.toml --out DIR`: several configurations side by side.

use crate::error::{CliError, CliResult};
use crate::figures::{self, overlay, write_plot};
use crate::output::{OutDir, Staging};
use crate::report::{render_html, Block};
use crate::study::{load, progress, timing_line};
use ridelab::study::ComparePlan;
use std::path::Path;

pub use ridelab::study::compare::{change_pct, CompareSpec, ConfigSpec, PlotsSpec, TableSpec};

pub fn cmd(file: &Path, out: &OutDir) -> CliResult<()> {
    let f = file.display().to_string();
    let spec: CompareSpec = load(file)?;
    let plan = ComparePlan::new(spec, file)?;
    // The scenarios the configurations read are inputs too: --out may not hold them.
    let inputs: Vec<&Path> = plan.plans.iter().map(|p| p.scenario.as_path()).collect();
    let stage = Staging::new(&out.with_inputs(&inputs))?;
    let pb = progress(plan.plans.len());
    let cmp = plan.run(&|| pb.inc(1))?;
    pb.finish_and_clear();
    let (spec, results, metrics) = (&cmp.plan.spec, &cmp.runs, &cmp.metrics);
    let (base_idx, wall) = (cmp.plan.baseline, cmp.wall_time_s);
    let mut header = vec!["config".to_string()];
    header.extend(metrics.iter().cloned());
    header.extend(metrics.iter().map(|m| format!("{m}.change_pct")));
    let base = &results[base_idx].1.metrics;
    let mut text = header.join(",");
    text.push('\n');
    let mut rows = Vec::new();
    for (c, (_, r)) in spec.config.iter().zip(results.iter()) {
        let vals: Vec<Option<f64>> = metrics.iter().map(|m| r.metrics.get(m)).collect();
        let pct: Vec<Option<f64>> = metrics
            .iter()
            .map(|m| change_pct(r.metrics.get(m), base.get(m)))
            .collect();
        let cells: Vec<String> = vals
            .iter()
            .chain(&pct)
            .map(|v| v.map_or(String::new(), crate::output::num))
            .collect();
        text.push_str(&format!(
            "{},{}\n",
            ridelab::study::batch::table::csv_field(&c.name),
            cells.join(",")
        ));
        rows.push((c.name.clone(), vals, pct));
    }
    stage.write("comparison.csv", &text)?;
    let runs: Vec<(String, &ridelab::sim::Recording)> = spec
        .config
        .iter()
        .zip(results.iter())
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
            ("timing".into(), timing_line(results, wall)),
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
    let with_scenarios: Vec<(
        String,
        &ridelab::scenario::Scenario,
        &ridelab::sim::Recording,
    )> = spec
        .config
        .iter()
        .zip(results.iter())
        .map(|(c, (s, r))| (c.name.clone(), s, &r.recording))
        .collect();
    let psd = super::compare_psd::write(&stage, &with_scenarios)?;
    for (title, svg) in plots.into_iter().chain(psd) {
        blocks.push(Block::Heading(title));
        blocks.push(Block::Svg(svg));
    }
    for (c, (s, r)) in spec.config.iter().zip(results.iter()) {
        blocks.push(Block::Heading(format!("Configuration `{}`", c.name)));
        blocks.push(Block::Paragraph(crate::commands::run::summary_line(
            &s.name,
            r.recording.duration,
            r.wall_time_s,
            &r.recording.stats,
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
    for (c, (_, r)) in spec.config.iter().zip(results.iter()) {
        eprintln!(
            "{}",
            crate::commands::run::summary_line(
                &c.name,
                r.recording.duration,
                r.wall_time_s,
                &r.recording.stats
            )
        );
    }
    eprintln!("{}", timing_line(results, wall));
    eprintln!("wrote {}", dir.display());
    Ok(())
}
