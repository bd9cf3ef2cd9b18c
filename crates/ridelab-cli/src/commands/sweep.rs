//! `ridelab sweep SWEEP.toml --out DIR`: parameter variations in parallel, one table row
//! per run, overlay plots.

use crate::error::CliResult;
use crate::figures::{overlay, write_plot};
use crate::output::{num, OutDir, Staging};
use crate::report::plot::{Axis, PlotSpec, Series};
use crate::report::{render_html, Block};
use crate::study::{load, progress, timing_line};
use ridelab::study::SweepPlan;
use std::path::Path;

pub use ridelab::study::sweep::{ParameterSpec, SweepSpec};

pub fn cmd(file: &Path, out: &OutDir) -> CliResult<()> {
    let f = file.display().to_string();
    let spec: SweepSpec = load(file)?;
    let plan = SweepPlan::new(spec, file)?;
    // The base scenario is an input too: --out may not hold it.
    let stage = Staging::new(&out.with_inputs(&[plan.scenario.as_path()]))?;
    let pb = progress(plan.plans.len());
    let sweep = plan.run(&|| pb.inc(1))?;
    pb.finish_and_clear();
    let plan = &sweep.plan;
    let (spec, results, metrics, wall) =
        (&plan.spec, &sweep.runs, &sweep.metrics, sweep.wall_time_s);
    let (axes, rows, scen) = (&plan.axes, &plan.rows, &plan.scenario);
    let mut header = vec!["run".to_string()];
    header.extend(axes.iter().map(|a| a.path.clone()));
    header.extend(metrics.iter().cloned());
    let mut text = header
        .iter()
        .map(|h| ridelab::study::batch::table::csv_field(h))
        .collect::<Vec<_>>()
        .join(",")
        + "\n";
    for (i, (_, res)) in results.iter().enumerate() {
        let mut cells = vec![i.to_string()];
        for k in 0..axes.len() {
            cells.push(plan.value(i, k).map_or(String::new(), num));
        }
        for m in metrics {
            cells.push(res.metrics.get(m).map_or(String::new(), num));
        }
        text += &(cells.join(",") + "\n");
    }
    stage.write("results.csv", &text)?;
    let runs: Vec<(String, &ridelab::sim::Recording)> = rows
        .iter()
        .zip(results.iter())
        .map(|(r, (_, res))| {
            (
                r.iter()
                    .map(|(k, v)| format!("{}={}", short(&axes[*k].path), num(*v)))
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
            ("timing".into(), timing_line(results, wall)),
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
    // Metric names are known only once the runs are done: a name no run has is reported
    // and skipped rather than thrown away with the whole sweep.
    let extra: &[String] = spec.plots.as_ref().map_or(&[], |p| p.metrics.as_slice());
    let mut plotted: Vec<&String> = key
        .iter()
        .copied()
        .filter(|m| m.ends_with(".rms") || m.ends_with(".wk_rms") || m.ends_with(".peak"))
        .collect();
    for (i, m) in extra.iter().enumerate() {
        if !metrics.contains(m) {
            eprintln!(
                "warning: {f}: plots.metrics[{i}]: no run has the metric `{m}` (names as in metrics.json); not plotted"
            );
        } else if !plotted.contains(&m) {
            plotted.push(m);
        }
    }
    let marks: &[ridelab::study::sweep::MarkSpec] =
        spec.plots.as_ref().map_or(&[], |p| p.mark.as_slice());
    blocks.push(Block::Heading("Metrics against each parameter".into()));
    for (k, axis) in axes.iter().enumerate() {
        let axis_marks: Vec<(f64, &str)> = marks
            .iter()
            .filter(|m| m.parameter.as_deref().unwrap_or(&axes[0].path) == axis.path)
            .map(|m| (m.value, m.label.as_str()))
            .collect();
        for m in &plotted {
            if let Some(spec) = metric_against(plan, results, k, m, &axis_marks) {
                let name = format!(
                    "metric_{}_vs_{}",
                    m.replace('.', "_"),
                    axis.path.replace('.', "_")
                );
                blocks.push(Block::Svg(write_plot(&stage, &name, &spec)?));
            }
        }
    }
    blocks.push(Block::Heading("Results".into()));
    blocks.push(Block::Table {
        headers: std::iter::once("run".to_string())
            .chain(axes.iter().map(|a| a.path.clone()))
            .chain(key.iter().map(|m| m.to_string()))
            .collect(),
        rows: results
            .iter()
            .enumerate()
            .map(|(i, (_, res))| {
                let mut c = vec![i.to_string()];
                for k in 0..axes.len() {
                    c.push(plan.value(i, k).map_or(String::new(), num));
                }
                c.extend(key.iter().map(|m| {
                    res.metrics
                        .get(m)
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
    eprintln!("{}", timing_line(results, wall));
    eprintln!("wrote {}", dir.display());
    Ok(())
}

/// `metric` against parameter `k`: one line per combination of the other parameters'
/// values (at most eight; one line in a one-at-a-time sweep), the base scenario's value
/// and the `[[plots.mark]]` values of this parameter marked by vertical lines, a log x
/// axis where the values span more than a decade.
fn metric_against(
    plan: &ridelab::study::SweepPlan,
    results: &[(ridelab::scenario::Scenario, ridelab::study::RunResult)],
    k: usize,
    metric: &str,
    marks: &[(f64, &str)],
) -> Option<PlotSpec> {
    use std::collections::BTreeMap;
    let axes = &plan.axes;
    // Rows that set parameter k, grouped by the values of the other parameters they set.
    let mut groups: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for (i, row) in plan.rows.iter().enumerate() {
        let Some(&(_, x)) = row.iter().find(|(j, _)| *j == k) else {
            continue;
        };
        let Some(y) = results[i].1.metrics.get(metric) else {
            continue;
        };
        let label = row
            .iter()
            .filter(|(j, _)| *j != k)
            .map(|(j, v)| format!("{}={}", short(&axes[*j].path), num(*v)))
            .collect::<Vec<_>>()
            .join(" ");
        groups.entry(label).or_default().push((x, y));
    }
    let xs: Vec<f64> = groups.values().flatten().map(|p| p.0).collect();
    if groups.is_empty() || groups.len() > 8 || xs.len() < 2 {
        return None;
    }
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    if hi <= lo {
        return None;
    }
    let log = lo > 0.0 && hi / lo > 10.0;
    let unit = results
        .iter()
        .find_map(|(_, r)| r.metrics.unit(metric).map(str::to_string))
        .unwrap_or_default();
    let mut spec = PlotSpec::new(
        format!("{metric} against {}", axes[k].path),
        format!("{} [SI]", axes[k].path),
        format!("{metric} [{unit}]"),
    );
    if log {
        spec = spec.with_x_axis(Axis::Log10);
    }
    let (ylo, yhi) = groups
        .values()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    for (label, mut pts) in groups {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let label = if label.is_empty() {
            metric.to_string()
        } else {
            label
        };
        spec = spec.with_series(Series::new(
            label,
            pts.iter().map(|p| p.0).collect(),
            pts.iter().map(|p| p.1).collect(),
        ));
    }
    if let Some(b) = axes[k]
        .base
        .filter(|b| *b >= lo && *b <= hi && (!log || *b > 0.0))
    {
        spec = spec.with_series(Series::new(
            format!("base scenario ({})", num(b)),
            vec![b, b],
            vec![ylo, yhi],
        ));
    }
    for &(v, label) in marks {
        if v >= lo && v <= hi && (!log || v > 0.0) {
            spec = spec.with_series(Series::new(
                format!("{label} ({})", num(v)),
                vec![v, v],
                vec![ylo, yhi],
            ));
        }
    }
    Some(spec)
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
