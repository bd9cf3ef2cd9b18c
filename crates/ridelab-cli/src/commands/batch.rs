//! `ridelab batch BATCH.toml --out DIR` and `ridelab montecarlo BATCH.toml --out DIR`:
//! many runs with drawn parameters, journaled beside DIR (`.<name>.journal`) so that a
//! killed batch continues where it stopped when the same command is run again.
//!
//! Both write `batch.csv`, `batch.parquet` and `batch.json`; `montecarlo` adds
//! `montecarlo.json`, `statistics.csv`, histogram, empirical-CDF and convergence plots and
//! report.html (docs/outputs.md, "Batches and Monte Carlo").

use crate::error::{CliError, CliResult};
use crate::figures::write_plot;
use crate::output::{json, num, OutDir, Staging};
use crate::report::plot::{PlotSpec, Series};
use crate::report::{render_html, Block};
use crate::study::{load, progress};
use ridelab::study::batch::statistics::{self, Summary};
use ridelab::study::batch::{self, BatchOptions, BatchPlan, BatchResult, BatchSpec};
use serde_json::json;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// What a batch command writes beyond the tables.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Batch,
    MonteCarlo,
}

/// The batch file's description of run i's parameters, for batch.json.
fn parameters_json(plan: &BatchPlan) -> serde_json::Value {
    serde_json::Value::Array(
        plan.spec
            .parameter
            .iter()
            .zip(&plan.parameters)
            .map(|(spec, p)| {
                let mut v = serde_json::to_value(spec).unwrap_or(serde_json::Value::Null);
                if let Some(o) = v.as_object_mut() {
                    o.retain(|_, x| !x.is_null());
                    o.insert("integer".into(), json!(p.integer));
                    o.insert("distribution_mean".into(), json!(p.distribution.mean()));
                }
                v
            })
            .collect(),
    )
}

pub fn cmd(file: &Path, out: &OutDir, kind: Kind, threads: Option<usize>) -> CliResult<()> {
    if let Some(n) = threads {
        if n == 0 {
            return Err(CliError::plain("--threads: allowed: 1 or more"));
        }
        // Only fails if a pool was already built, which this process never does first.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
    }
    let spec: BatchSpec = load(file)?;
    let plan = BatchPlan::new(spec, file)?;
    let stage = Staging::new(&out.with_inputs(&[plan.scenario_file.as_path()]))?;
    let journal = stage.sibling("journal");
    let pb = progress(plan.runs() as usize);
    let stop = AtomicBool::new(false);
    let on_done = |n: u64, _total: u64| pb.set_position(n);
    let result = batch::run(
        &plan,
        &BatchOptions {
            journal: Some(&journal),
            stop: &stop,
            on_done: &on_done,
        },
    )?;
    pb.finish_and_clear();
    if !result.complete {
        return Err(CliError::plain(format!(
            "{}: stopped after {} of {} runs; run the same command again to continue from {}",
            file.display(),
            result.rows.len(),
            plan.runs(),
            journal.display()
        )));
    }
    let meta = batch::table::parquet_metadata(&plan);
    stage.write("batch.csv", batch::table::to_csv(&result))?;
    stage.write("batch.parquet", batch::table::to_parquet(&result, &meta)?)?;
    let summary = json!({
        "ridelab_version": env!("CARGO_PKG_VERSION"),
        "name": plan.spec.name,
        "batch": file.display().to_string(),
        "scenario": plan.scenario_file.display().to_string(),
        "runs": plan.runs(),
        "ok": result.rows.len() - result.failed(),
        "failed": result.failed(),
        "seed": plan.seed,
        "road": match plan.spec.road { batch::RoadStreams::PerRun => "per-run", batch::RoadStreams::Common => "common" },
        "fingerprint": plan.fingerprint(),
        "parameters": parameters_json(&plan),
        "metrics": result.metrics.iter().map(|(n, u)| json!({"name": n, "unit": u})).collect::<Vec<_>>(),
        "row_group_rows": batch::table::ROW_GROUP_ROWS,
    });
    stage.write("batch.json", json(&summary))?;
    if kind == Kind::MonteCarlo {
        write_statistics(&stage, &plan, &result)?;
    }
    let dir = stage.commit()?;
    // The output is complete: the journal has served its purpose.
    let _ = std::fs::remove_file(&journal);
    eprintln!("{}", timing_line(&result));
    eprintln!("wrote {}", dir.display());
    Ok(())
}

/// One line on what ran: runs, failures, resumed rows and the aggregate real-time factor.
fn timing_line(r: &BatchResult) -> String {
    let resumed = if r.resumed > 0 {
        format!(", {} resumed from the journal", r.resumed)
    } else {
        String::new()
    };
    format!(
        "{} runs ({} failed){resumed}; {} run now: {:.1} s simulated in {:.3} s wall (aggregate real-time factor {:.0} on {} threads)",
        r.rows.len(),
        r.failed(),
        r.ran,
        r.simulated_s,
        r.wall_time_s,
        r.real_time_factor(),
        rayon::current_num_threads()
    )
}

/// The metrics to plot: the `[montecarlo] plots`, else up to four of the kept metrics,
/// the ride-comfort and road-holding ones first.
fn plotted(plan: &BatchPlan, result: &BatchResult) -> CliResult<Vec<usize>> {
    let names: Vec<&str> = result.metrics.iter().map(|(n, _)| n.as_str()).collect();
    if let Some(mc) = &plan.spec.montecarlo {
        if !mc.plots.is_empty() {
            return mc
                .plots
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    names.iter().position(|n| n == p).ok_or_else(|| {
                        CliError::plain(format!(
                            "{}: montecarlo.plots[{k}]: `{p}` is not a kept metric; allowed: {}",
                            plan.file.display(),
                            names.join(", ")
                        ))
                    })
                })
                .collect();
        }
    }
    let rank = |n: &str| {
        if n.ends_with("heave_acc.wk_rms") {
            0
        } else if n.ends_with("tire_force.rel_rms") {
            1
        } else if n.ends_with("travel.peak") {
            2
        } else {
            3
        }
    };
    let mut order: Vec<usize> = (0..names.len()).collect();
    order.sort_by_key(|&k| (rank(names[k]), k));
    order.truncate(4);
    Ok(order)
}

/// A file-name-safe form of a metric name.
fn slug(name: &str) -> String {
    name.replace(['.', '/', ' '], "_")
}

fn write_statistics(stage: &Staging, plan: &BatchPlan, result: &BatchResult) -> CliResult<()> {
    let mut stats = serde_json::Map::new();
    let mut csv = String::from("metric,unit,n,mean,std,sem,mean_ci95_low,mean_ci95_high,min");
    for p in statistics::PERCENTILES {
        csv += &format!(",p{}", num(p));
    }
    csv += ",max\n";
    let summaries: Vec<Option<Summary>> = (0..result.metrics.len())
        .map(|k| statistics::summarize(&result.metric_values(k)))
        .collect();
    for ((name, unit), s) in result.metrics.iter().zip(&summaries) {
        let Some(s) = s else { continue };
        let mut v = serde_json::to_value(s).unwrap_or(serde_json::Value::Null);
        if let Some(o) = v.as_object_mut() {
            o.insert("unit".into(), json!(unit));
            o.insert(
                "percentiles".into(),
                serde_json::Value::Object(
                    s.percentiles
                        .iter()
                        .map(|(p, x)| (format!("p{}", num(*p)), json!(x)))
                        .collect(),
                ),
            );
        }
        stats.insert(name.clone(), v);
        csv += &format!(
            "{name},{unit},{},{},{},{},{},{},{}",
            s.n,
            num(s.mean),
            num(s.std),
            num(s.sem),
            num(s.mean_ci95[0]),
            num(s.mean_ci95[1]),
            num(s.min)
        );
        for (_, x) in &s.percentiles {
            csv += &format!(",{}", num(*x));
        }
        csv += &format!(",{}\n", num(s.max));
    }
    stage.write(
        "montecarlo.json",
        json(&json!({
            "runs": plan.runs(),
            "ok": result.rows.len() - result.failed(),
            "failed": result.failed(),
            "confidence": 0.95,
            "metrics": stats,
        })),
    )?;
    stage.write("statistics.csv", csv)?;

    let mut blocks = vec![
        Block::Paragraph(plan.spec.description.clone().unwrap_or_default()),
        Block::KeyValues(vec![
            (
                "batch".into(),
                plan.spec
                    .name
                    .clone()
                    .unwrap_or_else(|| plan.file.display().to_string()),
            ),
            (
                "base scenario".into(),
                plan.scenario_file.display().to_string(),
            ),
            ("runs".into(), plan.runs().to_string()),
            ("failed runs".into(), result.failed().to_string()),
            ("master seed".into(), plan.seed.to_string()),
            ("ridelab version".into(), env!("CARGO_PKG_VERSION").into()),
            ("generated".into(), crate::commands::run::timestamp()),
        ]),
        Block::Heading("Parameters".into()),
        Block::Table {
            headers: vec![
                "path".into(),
                "distribution".into(),
                "mean of the distribution".into(),
            ],
            rows: plan
                .parameters
                .iter()
                .map(|p| {
                    vec![
                        p.path.clone(),
                        format!("{:?}", p.distribution),
                        num(p.distribution.mean()),
                    ]
                })
                .collect(),
        },
    ];
    for k in plotted(plan, result)? {
        let (name, unit) = &result.metrics[k];
        let values = result.metric_values(k);
        if values.len() < 2 {
            continue;
        }
        let axis = format!("{name} [{unit}]");
        // Histogram as its outline: a step line over the bin edges.
        let (edges, counts) = statistics::histogram(&values);
        let (mut hx, mut hy) = (vec![edges[0]], vec![0.0]);
        for (i, c) in counts.iter().enumerate() {
            hx.extend([edges[i], edges[i + 1]]);
            hy.extend([*c as f64, *c as f64]);
        }
        hx.push(edges[edges.len() - 1]);
        hy.push(0.0);
        let hist = PlotSpec::new(
            format!("{name}: histogram ({} runs)", values.len()),
            axis.clone(),
            "runs per bin [1]",
        )
        .with_series(Series::new("runs", hx, hy));
        // Empirical CDF, at most 2000 points.
        let mut sorted = values.clone();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let step = n.div_ceil(2000).max(1);
        let (ex, ey): (Vec<f64>, Vec<f64>) = (0..n)
            .step_by(step)
            .chain(std::iter::once(n - 1))
            .map(|i| (sorted[i], (i + 1) as f64 / n as f64))
            .unzip();
        let ecdf = PlotSpec::new(
            format!("{name}: empirical CDF"),
            axis.clone(),
            "fraction of runs [1]",
        )
        .with_series(Series::new("empirical CDF", ex, ey));
        let conv = statistics::convergence(&values, 200);
        let nx: Vec<f64> = conv.iter().map(|c| c.0 as f64).collect();
        let convergence =
            PlotSpec::new(format!("{name}: mean against run count"), "runs [1]", axis)
                .with_x_axis(crate::report::plot::Axis::Log10)
                .with_series(Series::new(
                    "mean",
                    nx.clone(),
                    conv.iter().map(|c| c.1).collect(),
                ))
                .with_series(Series::new(
                    "95 % CI low",
                    nx.clone(),
                    conv.iter().map(|c| c.2).collect(),
                ))
                .with_series(Series::new(
                    "95 % CI high",
                    nx,
                    conv.iter().map(|c| c.3).collect(),
                ));
        blocks.push(Block::Heading(name.clone()));
        if let Some(s) = &summaries[k] {
            blocks.push(Block::KeyValues(vec![
                (
                    "mean".into(),
                    format!(
                        "{} {unit} (95 % CI {} to {})",
                        num(s.mean),
                        num(s.mean_ci95[0]),
                        num(s.mean_ci95[1])
                    ),
                ),
                ("std".into(), format!("{} {unit}", num(s.std))),
                (
                    "median".into(),
                    format!(
                        "{} {unit}",
                        num(statistics::percentile_sorted(&sorted, 50.0))
                    ),
                ),
            ]));
        }
        for (tag, spec) in [
            ("histogram", hist),
            ("ecdf", ecdf),
            ("convergence", convergence),
        ] {
            if spec.series.iter().all(|s| s.x.len() >= 2) {
                blocks.push(Block::Svg(write_plot(
                    stage,
                    &format!("{tag}_{}", slug(name)),
                    &spec,
                )?));
            }
        }
    }
    blocks.push(Block::Heading("Statistics".into()));
    blocks.push(Block::Table {
        headers: vec![
            "metric".into(),
            "unit".into(),
            "n".into(),
            "mean".into(),
            "std".into(),
            "95 % CI of the mean".into(),
            "p5".into(),
            "p50".into(),
            "p95".into(),
        ],
        rows: result
            .metrics
            .iter()
            .zip(&summaries)
            .filter_map(|((n, u), s)| {
                let s = s.as_ref()?;
                let p = |l: f64| {
                    s.percentiles
                        .iter()
                        .find(|(q, _)| *q == l)
                        .map_or(String::new(), |(_, x)| format!("{x:.6}"))
                };
                Some(vec![
                    n.clone(),
                    u.clone(),
                    s.n.to_string(),
                    format!("{:.6}", s.mean),
                    format!("{:.6}", s.std),
                    format!("{:.6} to {:.6}", s.mean_ci95[0], s.mean_ci95[1]),
                    p(5.0),
                    p(50.0),
                    p(95.0),
                ])
            })
            .collect(),
    });
    stage.write(
        "report.html",
        render_html(
            &format!(
                "ridelab montecarlo: {}",
                plan.spec.name.clone().unwrap_or_default()
            ),
            &blocks,
        ),
    )?;
    Ok(())
}
