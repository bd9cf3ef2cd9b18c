//! `ridelab optimize STUDY.toml --out DIR`: minimise a metric expression (CMA-ES,
//! Nelder–Mead) or find a Pareto front (NSGA-II) over parameter paths with bounds,
//! subject to metric constraints; every evaluation journaled beside DIR so that a killed
//! optimisation continues when the same command runs again (docs/outputs.md,
//! "Optimisation").

use crate::error::{CliError, CliResult};
use crate::figures::write_plot;
use crate::output::{json, num, OutDir, Staging};
use crate::report::plot::{PlotSpec, Series};
use crate::report::{render_html, Block};
use crate::study::{load, progress};
use ridelab::study::batch::{self, BatchResult};
use ridelab::study::optimize::plan::Scale;
use ridelab::study::optimize::{
    optimize, OptimizeOptions, OptimizePlan, OptimizeResult, OptimizeSpec,
};
use serde_json::{json, Value};
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// The objective columns' names.
fn objective_names(plan: &OptimizePlan) -> Vec<String> {
    if plan.objectives.len() == 1 {
        vec!["objective".into()]
    } else {
        (0..plan.objectives.len())
            .map(|k| format!("objective_{k}"))
            .collect()
    }
}

/// The unit of an objective that is a single metric; "" for a compound expression.
fn objective_unit(plan: &OptimizePlan, evals: &BatchResult, k: usize) -> String {
    use ridelab::study::optimize::expr::Expr;
    match &plan.objectives[k].1 {
        Expr::Metric(m) => evals
            .metrics
            .iter()
            .find(|(n, _)| n == m)
            .map(|(_, u)| u.clone())
            .unwrap_or_default(),
        _ => String::new(),
    }
}

/// The evaluations table with the objectives and the violation appended as columns.
fn with_scores(plan: &OptimizePlan, r: &OptimizeResult) -> BatchResult {
    let mut t = r.evaluations.clone();
    for (k, name) in objective_names(plan).into_iter().enumerate() {
        t.metrics
            .push((name, objective_unit(plan, &r.evaluations, k)));
    }
    t.metrics.push(("violation".into(), "1".into()));
    for (row, f) in t.rows.iter_mut().zip(&r.fitness) {
        if let Some(m) = &mut row.metrics {
            m.extend(
                f.objectives
                    .iter()
                    .map(|v| Some(*v).filter(|v| v.is_finite())),
            );
            m.push(Some(f.violation).filter(|v| v.is_finite()));
        }
    }
    t
}

/// One evaluation for optimization.json.
fn evaluation_json(plan: &OptimizePlan, r: &OptimizeResult, row: usize) -> Value {
    let rec = &r.evaluations.rows[row];
    let f = &r.fitness[row];
    json!({
        "evaluation": rec.run,
        "parameters": plan.spec.parameter.iter().zip(&rec.params).map(|(p, v)| (p.path.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "objectives": f.objectives.iter().map(|v| if v.is_finite() { json!(v) } else { Value::Null }).collect::<Vec<_>>(),
        "violation": if f.violation.is_finite() { json!(f.violation) } else { Value::Null },
        "feasible": f.feasible(),
        "error": rec.error,
        "metrics": r.metrics_of(row),
    })
}

pub fn cmd(file: &Path, out: &OutDir, threads: Option<usize>) -> CliResult<()> {
    if let Some(n) = threads {
        if n == 0 {
            return Err(CliError::plain("--threads: allowed: 1 or more"));
        }
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
    }
    let spec: OptimizeSpec = load(file)?;
    let plan = OptimizePlan::new(spec, file)?;
    let stage = Staging::new(&out.with_inputs(&[plan.batch.scenario_file.as_path()]))?;
    let journal = stage.sibling("journal");
    let budget = plan.spec.optimize.max_evaluations;
    let pb = progress(budget as usize);
    let stop = AtomicBool::new(false);
    let on_progress = |used: u64, _b: u64, best: Option<f64>, g: u64| {
        pb.set_position(used);
        if let Some(b) = best {
            pb.set_message(format!("generation {g}, best {}", num(b)));
        }
    };
    let t0 = std::time::Instant::now();
    let result = optimize(
        &plan,
        &OptimizeOptions {
            journal: Some(&journal),
            stop: &stop,
            on_progress: &on_progress,
            evaluate: None,
        },
    )?;
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let evals = &result.evaluations;
    let table = with_scores(&plan, &result);
    let meta = batch::table::parquet_metadata(&plan.batch);
    stage.write("evaluations.csv", batch::table::to_csv(&table))?;
    stage.write(
        "evaluations.parquet",
        batch::table::to_parquet(&table, &meta)?,
    )?;

    // Convergence: each evaluation's first objective and the best so far.
    let mut conv = String::from("evaluation,objective,feasible,best_so_far\n");
    let (mut cx, mut cy, mut bx, mut by) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut best_so_far: Option<f64> = None;
    for (k, (row, f)) in evals.rows.iter().zip(&result.fitness).enumerate() {
        if Some(k) == result.baseline {
            continue;
        }
        let v = f.objectives[0];
        if f.feasible() && v.is_finite() {
            best_so_far = Some(best_so_far.map_or(v, |b: f64| b.min(v)));
            cx.push(row.run as f64 + 1.0);
            cy.push(v);
        }
        if let Some(b) = best_so_far {
            bx.push(row.run as f64 + 1.0);
            by.push(b);
        }
        conv += &format!(
            "{},{},{},{}\n",
            row.run,
            if v.is_finite() { num(v) } else { String::new() },
            f.feasible(),
            best_so_far.map(num).unwrap_or_default()
        );
    }
    stage.write("convergence.csv", conv)?;

    let single = plan.objectives.len() == 1;
    let best_json = result.best.map(|b| evaluation_json(&plan, &result, b));
    let doc = json!({
        "ridelab_version": env!("CARGO_PKG_VERSION"),
        "name": plan.spec.name,
        "study": file.display().to_string(),
        "scenario": plan.batch.scenario_file.display().to_string(),
        "method": plan.spec.optimize.method,
        "objectives": plan.objectives.iter().map(|(t, _)| t.clone()).collect::<Vec<_>>(),
        "constraints": plan.constraints.iter().map(|c| c.text.clone()).collect::<Vec<_>>(),
        "parameters": plan.spec.parameter,
        "seed": plan.batch.seed,
        "road": match plan.spec.road { batch::RoadStreams::PerRun => "per-run", batch::RoadStreams::Common => "common" },
        "max_evaluations": budget,
        "evaluations": evals.rows.len() - usize::from(result.baseline.is_some()),
        "failed": evals.failed(),
        "generations": result.generations,
        "termination": result.termination,
        "fingerprint": plan.fingerprint(),
        "best": best_json,
        "baseline": result.baseline.map(|b| evaluation_json(&plan, &result, b)),
        "front": if single { Value::Null } else {
            Value::Array(result.front.iter().map(|&k| evaluation_json(&plan, &result, k)).collect())
        },
        "wall_time_s": wall,
    });
    stage.write("optimization.json", json(&doc))?;
    if let (true, Some(b)) = (single, result.best) {
        let tree = plan.batch.tree_with(&evals.rows[b].params)?;
        let body =
            toml::to_string(&tree).map_err(|e| CliError::plain(format!("best.toml: {e}")))?;
        stage.write(
            "best.toml",
            format!(
                "# The best design of `ridelab optimize {}` (evaluation {}, objective {} = {}).\n# Run it: ridelab run best.toml --out best\n{body}",
                file.display(),
                evals.rows[b].run,
                plan.objectives[0].0,
                num(result.fitness[b].objectives[0])
            ),
        )?;
    }
    if !single {
        let mut csv = String::from("evaluation");
        for p in &plan.spec.parameter {
            csv += &format!(",{}", batch::table::csv_field(&p.path));
        }
        for (t, _) in &plan.objectives {
            csv += &format!(",\"{}\"", t.replace('"', "\"\""));
        }
        csv += "\n";
        for &k in &result.front {
            csv += &evals.rows[k].run.to_string();
            for v in &evals.rows[k].params {
                csv += &format!(",{}", num(*v));
            }
            for v in &result.fitness[k].objectives {
                csv += &format!(",{}", num(*v));
            }
            csv += "\n";
        }
        stage.write("pareto.csv", csv)?;
    }

    let blocks = report(&stage, &plan, &result, (cx, cy, bx, by), wall)?;
    stage.write(
        "report.html",
        render_html(
            &format!(
                "ridelab optimize: {}",
                plan.spec.name.clone().unwrap_or_default()
            ),
            &blocks,
        ),
    )?;
    let dir = stage.commit()?;
    let _ = std::fs::remove_file(&journal);
    let sim: f64 = evals.rows.iter().map(|r| r.simulated_s).sum();
    eprintln!(
        "{} evaluations{} ({} failed, {} from the journal), {} generations: {}; {:.1} s simulated in {wall:.3} s wall (aggregate real-time factor {:.0} on {} threads)",
        evals.rows.len() - usize::from(result.baseline.is_some()),
        if result.baseline.is_some() { " and the baseline" } else { "" },
        evals.failed(),
        evals.resumed,
        result.generations,
        result.termination,
        sim,
        sim / wall.max(1e-12),
        rayon::current_num_threads()
    );
    if let (true, Some(b)) = (single, result.best) {
        eprintln!(
            "best: {} = {} at {}",
            plan.objectives[0].0,
            num(result.fitness[b].objectives[0]),
            plan.spec
                .parameter
                .iter()
                .zip(&evals.rows[b].params)
                .map(|(p, v)| format!("{} = {}", p.path, num(*v)))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    eprintln!("wrote {}", dir.display());
    Ok(())
}

type Convergence = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn report(
    stage: &Staging,
    plan: &OptimizePlan,
    r: &OptimizeResult,
    (cx, cy, bx, by): Convergence,
    wall: f64,
) -> CliResult<Vec<Block>> {
    let evals = &r.evaluations;
    let mut blocks = vec![
        Block::Paragraph(plan.spec.description.clone().unwrap_or_default()),
        Block::KeyValues(vec![
            ("study".into(), plan.batch.file.display().to_string()),
            (
                "base scenario".into(),
                plan.batch.scenario_file.display().to_string(),
            ),
            ("method".into(), format!("{:?}", plan.spec.optimize.method)),
            (
                "objectives".into(),
                plan.objectives
                    .iter()
                    .map(|(t, _)| t.clone())
                    .collect::<Vec<_>>()
                    .join("; "),
            ),
            (
                "constraints".into(),
                if plan.constraints.is_empty() {
                    "none".into()
                } else {
                    plan.constraints
                        .iter()
                        .map(|c| c.text.clone())
                        .collect::<Vec<_>>()
                        .join("; ")
                },
            ),
            (
                "evaluations".into(),
                format!(
                    "{} of {} ({} failed)",
                    evals.rows.len() - usize::from(r.baseline.is_some()),
                    plan.spec.optimize.max_evaluations,
                    evals.failed()
                ),
            ),
            ("termination".into(), r.termination.clone()),
            ("seed".into(), plan.batch.seed.to_string()),
            ("wall time".into(), format!("{wall:.2} s")),
            ("generated".into(), crate::commands::run::timestamp()),
        ]),
    ];
    let obj_label = |k: usize| {
        let u = objective_unit(plan, evals, k);
        if u.is_empty() {
            plan.objectives[k].0.clone()
        } else {
            format!("{} [{u}]", plan.objectives[k].0)
        }
    };
    let mut table = |title: &str, rows: Vec<usize>| {
        let mut headers = vec!["design".into(), "evaluation".into()];
        headers.extend(plan.spec.parameter.iter().map(|p| p.path.clone()));
        headers.extend((0..plan.objectives.len()).map(obj_label));
        headers.push("feasible".into());
        blocks.push(Block::Heading(title.into()));
        blocks.push(Block::Table {
            headers,
            rows: rows
                .iter()
                .map(|&k| {
                    let mut row = vec![
                        if Some(k) == r.baseline {
                            "baseline".to_string()
                        } else if Some(k) == r.best {
                            "best".into()
                        } else {
                            String::new()
                        },
                        evals.rows[k].run.to_string(),
                    ];
                    row.extend(evals.rows[k].params.iter().map(|v| num(*v)));
                    row.extend(r.fitness[k].objectives.iter().map(|v| num(*v)));
                    row.push(r.fitness[k].feasible().to_string());
                    row
                })
                .collect(),
        });
    };
    let single = plan.objectives.len() == 1;
    if single {
        let rows: Vec<usize> = r.best.into_iter().chain(r.baseline).collect();
        table("Best design", rows);
    } else {
        let rows: Vec<usize> = r.front.iter().copied().chain(r.baseline).collect();
        table("Pareto front (non-dominated feasible evaluations)", rows);
    }
    if cx.len() >= 2 {
        let spec = PlotSpec::new("objective per evaluation", "evaluation [1]", obj_label(0))
            .with_series(Series::points("feasible evaluations", cx, cy))
            .with_series(Series::new("best so far", bx, by));
        blocks.push(Block::Heading("Convergence".into()));
        blocks.push(Block::Svg(write_plot(stage, "convergence", &spec)?));
    }
    let feasible: Vec<usize> = (0..evals.rows.len())
        .filter(|&k| {
            Some(k) != r.baseline
                && r.fitness[k].feasible()
                && r.fitness[k].objectives.iter().all(|v| v.is_finite())
        })
        .collect();
    if single && plan.spec.parameter.len() <= 3 {
        // The objective against each variable: the landscape the optimiser saw.
        for (k, p) in plan.spec.parameter.iter().enumerate() {
            let x: Vec<f64> = feasible.iter().map(|&j| evals.rows[j].params[k]).collect();
            let y: Vec<f64> = feasible
                .iter()
                .map(|&j| r.fitness[j].objectives[0])
                .collect();
            if x.len() < 2 {
                continue;
            }
            let mut spec = PlotSpec::new(
                format!("{} against {}", plan.objectives[0].0, p.path),
                p.path.clone(),
                obj_label(0),
            )
            .with_series(Series::points("evaluations", x, y));
            if p.scale == Scale::Log {
                spec = spec.with_x_axis(crate::report::plot::Axis::Log10);
            }
            if let Some(b) = r.best {
                spec = spec.with_series(Series::points(
                    "best",
                    vec![evals.rows[b].params[k]],
                    vec![r.fitness[b].objectives[0]],
                ));
            }
            if let Some(b) = r.baseline {
                if r.fitness[b].objectives[0].is_finite() {
                    spec = spec.with_series(Series::points(
                        "baseline",
                        vec![evals.rows[b].params[k]],
                        vec![r.fitness[b].objectives[0]],
                    ));
                }
            }
            blocks.push(Block::Svg(write_plot(
                stage,
                &format!("objective_vs_{}", p.path.replace(['.', '/'], "_")),
                &spec,
            )?));
        }
    }
    if !single {
        // Objective 0 against 1: every feasible evaluation, the front in bands of the
        // colour metric (the third objective, else the first constraint's metric).
        let color: Option<(String, Vec<f64>)> = if plan.objectives.len() == 3 {
            Some((
                plan.objectives[2].0.clone(),
                r.front
                    .iter()
                    .map(|&k| r.fitness[k].objectives[2])
                    .collect(),
            ))
        } else {
            plan.constraints
                .first()
                .and_then(|c| c.metrics().first().cloned())
                .map(|m| {
                    let v = r
                        .front
                        .iter()
                        .map(|&k| r.metrics_of(k).get(&m).copied().unwrap_or(f64::NAN))
                        .collect();
                    (m, v)
                })
        };
        let mut spec =
            PlotSpec::new("Pareto front", obj_label(0), obj_label(1)).with_series(Series::points(
                "feasible evaluations",
                feasible
                    .iter()
                    .map(|&k| r.fitness[k].objectives[0])
                    .collect(),
                feasible
                    .iter()
                    .map(|&k| r.fitness[k].objectives[1])
                    .collect(),
            ));
        match color {
            Some((name, values))
                if r.front.len() >= 3 && values.iter().filter(|v| v.is_finite()).count() >= 3 =>
            {
                let mut sorted: Vec<f64> =
                    values.iter().copied().filter(|v| v.is_finite()).collect();
                sorted.sort_by(f64::total_cmp);
                let cut = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
                let (c1, c2) = (cut(1.0 / 3.0), cut(2.0 / 3.0));
                // Band edges to four significant digits: a legend, not a table.
                let num = |v: f64| format!("{}", format!("{v:.3e}").parse::<f64>().unwrap_or(v));
                for (label, lo, hi) in [
                    (
                        format!("front, {name} <= {}", num(c1)),
                        f64::NEG_INFINITY,
                        c1,
                    ),
                    (
                        format!("front, {name} in ({}, {}]", num(c1), num(c2)),
                        c1,
                        c2,
                    ),
                    (format!("front, {name} > {}", num(c2)), c2, f64::INFINITY),
                ] {
                    let pick: Vec<usize> = r
                        .front
                        .iter()
                        .zip(&values)
                        .filter(|(_, v)| **v > lo && **v <= hi)
                        .map(|(k, _)| *k)
                        .collect();
                    if !pick.is_empty() {
                        spec = spec.with_series(Series::points(
                            label,
                            pick.iter().map(|&k| r.fitness[k].objectives[0]).collect(),
                            pick.iter().map(|&k| r.fitness[k].objectives[1]).collect(),
                        ));
                    }
                }
            }
            _ => {
                spec = spec.with_series(Series::points(
                    "front",
                    r.front
                        .iter()
                        .map(|&k| r.fitness[k].objectives[0])
                        .collect(),
                    r.front
                        .iter()
                        .map(|&k| r.fitness[k].objectives[1])
                        .collect(),
                ));
            }
        }
        if let Some(b) = r.baseline {
            let f = &r.fitness[b];
            if f.objectives.iter().all(|v| v.is_finite()) {
                spec = spec.with_series(Series::points(
                    "baseline (the base scenario's design)",
                    vec![f.objectives[0]],
                    vec![f.objectives[1]],
                ));
            }
        }
        // Nothing feasible (or only a baseline): no plot rather than an empty one.
        spec.series.retain(|s| !s.x.is_empty());
        if !feasible.is_empty() {
            blocks.push(Block::Heading("Pareto front".into()));
            blocks.push(Block::Svg(write_plot(stage, "pareto", &spec)?));
        } else {
            blocks.push(Block::Paragraph(
                "No evaluation met every constraint: there is no front.".into(),
            ));
        }
    }
    Ok(blocks)
}
