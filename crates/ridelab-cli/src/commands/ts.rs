//! `ridelab ts build | validate | synthesize MODEL.toml --out DIR` (docs/takagi-sugeno.md,
//! docs/outputs.md): the T-S model of a scenario's vehicle (`ts_vehicle`) or of a model
//! written in TOML (`ts_affine`), its validation against the nonlinear model on the test
//! inputs, and PDC synthesis by LMIs with closed-loop comparisons. This file holds what
//! both write the same way.

use crate::error::{CliError, CliResult};
use crate::output::{csv, json, num, OutDir, Staging};
use crate::report::{render_html, Block, Figure, PlotSpec, Series};
use ridelab::fuzzy::takagi_sugeno::{build as build_ts, TsSystem};
use ridelab::fuzzy::ts_spec::{parse, TsStudySpec};
use ridelab::fuzzy::ts_validation::ValidationRun;
use ridelab::scenario::read_tree;
use serde_json::{json, Map, Value};
use std::path::Path;

/// `--set PATH=VALUE` overrides, applied to the file's tree before it is read.
pub type Overrides = [(String, toml::Value)];

/// The file's name and its tree with the overrides applied, if it is a study on a
/// scenario's vehicle (`[model] type = "vehicle"`, handled by `ts_vehicle`).
pub(crate) fn vehicle_study(
    file: &Path,
    sets: &Overrides,
) -> CliResult<Option<(String, toml::Value)>> {
    let f = file.display().to_string();
    let err = |e: ridelab::Error| CliError::new(&f, e);
    let mut tree = read_tree(file).map_err(err)?;
    for (path, value) in sets {
        ridelab::scenario::path::set(&mut tree, path, value.clone()).map_err(err)?;
    }
    Ok(ridelab::ts::study::is_vehicle_study(&tree).then_some((f, tree)))
}

/// The file's name (for messages), its parsed study spec and its tree, with the overrides
/// applied (the tree is where a failed run looks for its likely cause).
pub(crate) fn parse_file(
    file: &Path,
    sets: &Overrides,
) -> CliResult<(String, TsStudySpec, toml::Value)> {
    let f = file.display().to_string();
    let err = |e: ridelab::Error| CliError::new(&f, e);
    let mut tree = read_tree(file).map_err(err)?;
    for (path, value) in sets {
        ridelab::scenario::path::set(&mut tree, path, value.clone()).map_err(err)?;
    }
    let spec = parse(tree.clone()).map_err(err)?;
    Ok((f, spec, tree))
}

pub fn build(file: &Path, out: &OutDir, sets: &Overrides) -> CliResult<()> {
    if let Some((f, tree)) = vehicle_study(file, sets)? {
        return super::ts_vehicle::build(&f, file, tree, out);
    }
    let (f, spec, _) = parse_file(file, sets)?;
    let err = |e: ridelab::Error| CliError::new(&f, e);
    let model = spec.affine_model().map_err(err)?;
    let ts = build_ts(&model).map_err(err)?;
    let stage = Staging::new(out)?;
    stage.write("ts_model.json", json(&ts.to_json()))?;
    let dir = stage.commit()?;
    eprintln!(
        "{} rules over {} premises; wrote {}",
        ts.rules.len(),
        ts.premises.len(),
        dir.join("ts_model.json").display()
    );
    Ok(())
}

/// Error statistics of one channel (validation.json).
pub(crate) fn errors(nl: &[f64], ts: &[f64]) -> Value {
    let e = ridelab::study::ts::ChannelError::of(nl, ts);
    json!({"peak": e.peak, "max_abs_error": e.max_abs_error, "rms_abs_error": e.rms_abs_error,
           "max_rel_error": e.max_rel_error, "rms_rel_error": e.rms_rel_error})
}

/// What `ts validate` writes per case (`validation-<case>.csv`) and collects for
/// `validation.json`, `sector_exits.json` and the report's summary table.
#[derive(Default)]
pub(crate) struct ValidationOutputs {
    doc: Map<String, Value>,
    exits: Map<String, Value>,
    /// case, largest error / peak, premises outside their sectors
    rows: Vec<Vec<String>>,
}

impl ValidationOutputs {
    pub fn add(&mut self, stage: &Staging, case: &str, run: &ValidationRun) -> CliResult<()> {
        let mut header = vec!["t".to_string()];
        header.extend(run.names.iter().map(|n| format!("nonlinear.{n}")));
        header.extend(run.names.iter().map(|n| format!("ts.{n}")));
        let mut cols: Vec<Vec<Option<f64>>> = vec![run.t.iter().map(|v| Some(*v)).collect()];
        for d in run.nonlinear.iter().chain(&run.ts) {
            cols.push(d.iter().map(|v| v.is_finite().then_some(*v)).collect());
        }
        stage.write(&format!("validation-{case}.csv"), csv(&header, &cols))?;
        let mut per = Map::new();
        let mut worst = 0.0f64;
        for (k, n) in run.names.iter().enumerate() {
            let e = errors(&run.nonlinear[k], &run.ts[k]);
            worst = worst.max(e["max_rel_error"].as_f64().unwrap_or(f64::INFINITY));
            per.insert(n.clone(), e);
        }
        self.doc.insert(case.to_string(), Value::Object(per));
        self.exits.insert(
            case.to_string(),
            Value::Array(
                run.exits
                    .iter()
                    .map(|(t, e)| json!({"premise": e.premise, "first_exit_t": t, "largest_value": e.value, "largest_distance": e.by}))
                    .collect(),
            ),
        );
        let outside = if run.exits.is_empty() {
            "none".to_string()
        } else {
            run.exits
                .iter()
                .map(|(t, e)| format!("{} at {:.3} s (by {:.4e})", e.premise, t, e.by))
                .collect::<Vec<_>>()
                .join("; ")
        };
        self.rows
            .push(vec![case.to_string(), format!("{worst:.3e}"), outside]);
        Ok(())
    }

    /// Writes `validation.json`, `sector_exits.json` and `report.html` (`blocks` with the
    /// summary table inserted at `table_at`), commits the output and prints the summary.
    pub fn finish(
        self,
        stage: Staging,
        title: &str,
        mut blocks: Vec<Block>,
        table_at: usize,
    ) -> CliResult<()> {
        stage.write("validation.json", json(&Value::Object(self.doc)))?;
        stage.write("sector_exits.json", json(&Value::Object(self.exits)))?;
        blocks.insert(
            table_at.min(blocks.len()),
            Block::Table {
                headers: vec![
                    "case".into(),
                    "largest error / peak".into(),
                    "premises outside their sectors".into(),
                ],
                rows: self.rows.clone(),
            },
        );
        stage.write(
            "report.html",
            render_html(&format!("ridelab ts validate: {title}"), &blocks),
        )?;
        let dir = stage.commit()?;
        for r in &self.rows {
            eprintln!(
                "{}: largest error / peak {}; outside sectors: {}",
                r[0], r[1], r[2]
            );
        }
        eprintln!("wrote {}", dir.display());
        Ok(())
    }
}

/// The `controller.json` document (docs/outputs.md) of a design.
pub(crate) fn controller_json(
    ts: &TsSystem,
    d: &ridelab::lmi::PdcDesign,
    syn: &ridelab::fuzzy::ts_spec::SynthesisSpec,
    input_limit: Option<f64>,
) -> Value {
    use ridelab::linalg::matrix_rows;
    let mats = |m: &Option<nalgebra::DMatrix<f64>>| m.as_ref().map(matrix_rows);
    json!({
        "states": ts.states,
        "inputs": ts.inputs,
        "gains": d.gains.iter().map(matrix_rows).collect::<Vec<_>>(),
        "X": mats(&d.x),
        "P": mats(&d.p),
        "gamma": d.gamma,
        "status": d.status.as_str(),
        "solver_status": d.solver_status.as_str(),
        "problem": syn.problem.as_str(),
        "decay_rate": syn.decay_rate,
        "performance": syn.performance.iter().map(|p| json!({"output": p.output, "weight": p.weight})).collect::<Vec<_>>(),
        "input_bound": input_limit,
        "premises": ts.premises.iter().map(|p| json!({"name": p.name, "min": p.min, "max": p.max})).collect::<Vec<_>>(),
        "design_model": ts.to_json(),
        "lmis": d.n_lmis,
        "variables": d.n_vars,
        "largest_lmi_eigenvalue": d.largest_lmi_eigenvalue(),
        "gamma_lower": d.gamma_lower,
        "refinement_solves": d.refinement_solves,
        "margin": d.margin,
        "iterations": d.iterations,
        "solve_time": d.solve_time,
    })
}

/// Writes controller.json; when the design is not a verified controller, commits the output
/// (controller.json records why) and returns the error that says so.
pub(crate) fn write_controller(
    stage: Staging,
    file: &str,
    controller: &Value,
    d: &ridelab::lmi::PdcDesign,
) -> CliResult<Staging> {
    stage.write("controller.json", json(controller))?;
    if d.status == ridelab::lmi::pdc::PdcStatus::Feasible {
        return Ok(stage);
    }
    stage.commit()?;
    Err(CliError::new(
        file,
        ridelab::Error::invalid(
            "synthesis",
            format!(
                "no controller: {} (solver: {}); controller.json records the status",
                d.status.as_str(),
                d.solver_status.as_str()
            ),
        ),
    ))
}

/// The premises and their sectors for a report line: `name ∈ [min, max], …`.
pub(crate) fn sectors_text(premises: &[ridelab::fuzzy::takagi_sugeno::Premise]) -> String {
    premises
        .iter()
        .map(|p| format!("{} ∈ [{}, {}]", p.name, num(p.min), num(p.max)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Each premise along the nonlinear motion with its sector's ends (where the T-S model is
/// exact).
pub(crate) fn premise_figure(
    case: &str,
    run: &ValidationRun,
    sectors: &[ridelab::fuzzy::takagi_sugeno::Premise],
) -> Figure {
    let (t0, t1) = (
        run.t.first().copied().unwrap_or(0.0),
        run.t.last().copied().unwrap_or(0.0),
    );
    Figure {
        title: format!("{case}: premises and their sectors"),
        panels: run
            .premise_names
            .iter()
            .zip(&run.premises)
            .zip(sectors)
            .map(|((name, values), p)| {
                let mut plot = PlotSpec::new(name.clone(), "time [s]", name.clone());
                plot.series = vec![
                    Series::new("along the motion", run.t.clone(), values.clone()),
                    Series::new("sector min", vec![t0, t1], vec![p.min, p.min]),
                    Series::new("sector max", vec![t0, t1], vec![p.max, p.max]),
                ];
                plot
            })
            .collect(),
    }
}

/// The variables of the paper's Figures 4–6, nonlinear against T-S, for any vehicle:
/// each body motion (heave, pitch, roll) and its acceleration, then each wheel's
/// displacement (for study 000's half car: chassis displacement and acceleration, pitch
/// angle and acceleration, front and rear tyre displacement).
pub(crate) fn figure(case: &str, run: &ValidationRun) -> Figure {
    let mut panels: Vec<(String, String)> = Vec::new();
    for (q, what, unit) in [
        ("heave", "chassis displacement", "m"),
        ("pitch", "pitch angle", "rad"),
        ("roll", "roll angle", "rad"),
    ] {
        panels.push((format!("body.{q}"), format!("{what} [{unit}]")));
        panels.push((
            format!("body.{q}_acc"),
            format!(
                "{} acceleration [{unit}/s²]",
                what.split(' ').next().unwrap_or(q)
            ),
        ));
    }
    for n in &run.names {
        if let Some(corner) = n.strip_suffix(".wheel") {
            panels.push((n.clone(), format!("{corner} tyre displacement [m]")));
        }
    }
    Figure {
        title: format!("{case}: nonlinear and T-S models"),
        panels: panels
            .iter()
            .filter_map(|(ch, label)| {
                let k = run.names.iter().position(|n| n == ch)?;
                let mut p = PlotSpec::new(ch.as_str(), "time [s]", label.as_str());
                p.series = vec![
                    Series::new("nonlinear", run.t.clone(), run.nonlinear[k].clone()),
                    Series::new("T-S", run.t.clone(), run.ts[k].clone()),
                ];
                Some(p)
            })
            .collect(),
    }
}

pub fn validate(file: &Path, out: &OutDir, sets: &Overrides) -> CliResult<()> {
    if let Some((f, tree)) = vehicle_study(file, sets)? {
        return super::ts_vehicle::validate(&f, file, tree, out);
    }
    let (f, spec, tree) = parse_file(file, sets)?;
    super::ts_affine::validate(&f, &spec, &tree, out)
}

pub use super::ts_synthesize::synthesize;
