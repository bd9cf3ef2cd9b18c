//! `ridelab ts synthesize MODEL.toml --out DIR`: a PDC controller by LMIs on a vehicle's
//! T-S model (library `study::ts_synthesize`), then its closed loops on every test road,
//! written as docs/outputs.md says. Models written in TOML (`type = "affine"`) go to
//! `ts_affine`.

use super::ts::{controller_json, parse_file, write_controller, Overrides};
use crate::error::{CliError, CliResult};
use crate::output::{json, num, OutDir, Staging};
use crate::report::{render_html, Block};
use ridelab::study::ts_synthesize::{synthesize as run_synthesis, TsSynthesis};
use ridelab::ts::study::VehicleTsStudy;
use serde_json::{json, Map, Value};
use std::path::Path;

pub fn synthesize(file: &Path, out: &OutDir, sets: &Overrides) -> CliResult<()> {
    if let Some((f, tree)) = super::ts::vehicle_study(file, sets)? {
        let study = VehicleTsStudy::load(tree, file).map_err(|e| CliError::new(&f, e))?;
        return vehicle(&f, &study, out);
    }
    let (f, spec, _) = parse_file(file, sets)?;
    super::ts_affine::synthesize(&f, &spec, out)
}

/// A closed-loop table: its headers, its rows as shown (report, terminal: r.m.s. to 5
/// decimals, fractions to 3), the same rows at full precision (closed_loop.csv) and the
/// closed_loop.json document.
type ClosedLoopTable = (
    Vec<String>,
    Vec<Vec<String>>,
    Vec<Vec<String>>,
    Map<String, Value>,
);

/// The closed-loop table: one row per (case, controller, plant).
fn closed_loop_table(s: &TsSynthesis) -> ClosedLoopTable {
    let mut headers: Vec<String> = vec!["case".into(), "controller".into(), "plant".into()];
    headers.extend(
        s.spec
            .performance
            .iter()
            .map(|p| format!("rms.{}", p.output)),
    );
    headers.extend(["attenuation", "clip_fraction", "outside_sectors"].map(String::from));
    let mut rows = Vec::new();
    let mut full_rows = Vec::new();
    let mut doc = Map::new();
    for (case, runs) in &s.closed_loops {
        let mut per = Map::new();
        for r in runs {
            let mut entry = Map::new();
            let mut row = vec![case.clone(), r.controller.clone(), r.plant.as_str().into()];
            let mut full = row.clone();
            for (name, v) in &r.rms {
                entry.insert(format!("rms.{name}"), json!(v));
                row.push(format!("{v:.5}"));
                full.push(num(*v));
            }
            entry.insert("attenuation".into(), json!(r.attenuation));
            entry.insert("clip_fraction".into(), json!(r.clip_fraction));
            entry.insert("outside_sectors_fraction".into(), json!(r.outside_fraction));
            entry.insert(
                "sector_exits".into(),
                Value::Array(
                    r.exits
                        .iter()
                        .map(|(t, e)| json!({"premise": e.premise, "first_exit_t": t, "largest_value": e.value, "largest_distance": e.by}))
                        .collect(),
                ),
            );
            row.push(r.attenuation.map_or(String::new(), |a| format!("{a:.2}")));
            row.push(r.clip_fraction.map_or(String::new(), |c| format!("{c:.3}")));
            row.push(format!("{:.3}", r.outside_fraction));
            full.push(r.attenuation.map_or(String::new(), num));
            full.push(r.clip_fraction.map_or(String::new(), num));
            full.push(num(r.outside_fraction));
            full_rows.push(full);
            per.insert(
                format!("{}@{}", r.controller, r.plant.as_str()),
                Value::Object(entry),
            );
            rows.push(row);
        }
        doc.insert(case.clone(), Value::Object(per));
    }
    (headers, rows, full_rows, doc)
}

fn vehicle(f: &str, study: &VehicleTsStudy, out: &OutDir) -> CliResult<()> {
    let err = |e: ridelab::Error| CliError::new(f, e);
    let s = run_synthesis(study).map_err(err)?;
    let d = &s.design;
    let worst = d.largest_lmi_eigenvalue().unwrap_or(f64::NAN);
    let controller = controller_json(&s.system, d, &s.spec, s.input_limit);
    let stage = write_controller(Staging::new(out)?, f, &controller, d)?;
    let (headers, table, full_table, mut doc) = closed_loop_table(&s);
    doc.insert("gamma".into(), json!(d.gamma));
    let field = ridelab::study::batch::table::csv_field;
    let line = |r: &[String]| r.iter().map(|c| field(c)).collect::<Vec<_>>().join(",");
    let mut csv_text = line(&headers) + "\n";
    for r in &full_table {
        csv_text.push_str(&line(r));
        csv_text.push('\n');
    }
    stage.write("closed_loop.csv", csv_text)?;
    stage.write("closed_loop.json", json(&Value::Object(doc)))?;
    let gamma = d.gamma;
    let blocks = vec![
        Block::Paragraph(study.spec.description.clone().unwrap_or_default()),
        Block::KeyValues(vec![
            ("model".into(), f.to_string()),
            ("scenario".into(), study.spec.model.scenario.clone()),
            ("problem".into(), s.spec.problem.as_str().into()),
            (
                "status".into(),
                format!(
                    "{} (solver {})",
                    d.status.as_str(),
                    d.solver_status.as_str()
                ),
            ),
            ("gamma".into(), gamma.map_or("—".into(), num)),
            (
                "design sectors".into(),
                super::ts::sectors_text(&s.system.premises),
            ),
            (
                "LMIs".into(),
                format!(
                    "{} LMIs, {} variables, largest eigenvalue {:.3e} (strict blocks must be < 0)",
                    d.n_lmis, d.n_vars, worst
                ),
            ),
            (
                "solve".into(),
                format!("{} iterations, {:.3} s", d.iterations, d.solve_time),
            ),
            ("generated".into(), crate::commands::run::timestamp()),
        ]),
        Block::Heading("Closed loop".into()),
        Block::Table {
            headers: headers.clone(),
            rows: table.clone(),
        },
    ];
    let mut blocks = blocks;
    // Each test's closed loops, every controller on every plant, one panel per
    // performance output (plots/closed-loop-<case>.{svg,png}).
    let outputs: Vec<&str> = s
        .spec
        .performance
        .iter()
        .map(|p| p.output.as_str())
        .collect();
    for (case, loops) in &s.closed_loops {
        let runs: Vec<(String, &ridelab::sim::Recording)> = loops
            .iter()
            .map(|l| {
                (
                    format!("{}@{}", l.controller, l.plant.as_str()),
                    &l.recording,
                )
            })
            .collect();
        if let Some(fig) =
            crate::figures::panels(&format!("Closed loops on {case}"), &outputs, &runs)
        {
            let svg = crate::figures::write_figure(&stage, &format!("closed-loop-{case}"), &fig)?;
            blocks.push(Block::Heading(format!("Case {case}")));
            blocks.push(Block::Svg(svg));
        }
    }
    stage.write(
        "report.html",
        render_html(
            &format!(
                "ridelab ts synthesize: {}",
                study.spec.name.clone().unwrap_or_else(|| f.to_string())
            ),
            &blocks,
        ),
    )?;
    let dir = stage.commit()?;
    eprintln!(
        "{}: γ = {}, {} LMIs, largest eigenvalue {:.3e}",
        d.status.as_str(),
        gamma.map_or("—".into(), num),
        d.n_lmis,
        worst
    );
    eprint!("{}", aligned(&headers, &table));
    eprintln!("wrote {}", dir.display());
    Ok(())
}

/// A table for the terminal: the header and the rows, each column padded to its widest
/// cell, two spaces apart.
pub fn aligned(headers: &[String], rows: &[Vec<String>]) -> String {
    let cols = headers.len();
    let width = |j: usize| {
        rows.iter()
            .filter_map(|r| r.get(j))
            .chain(std::iter::once(&headers[j]))
            .map(|c| c.chars().count())
            .max()
            .unwrap_or(0)
    };
    let widths: Vec<usize> = (0..cols).map(width).collect();
    let mut out = String::new();
    for r in std::iter::once(headers).chain(rows.iter().map(Vec::as_slice)) {
        let cells: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:<w$}"))
            .collect();
        out.push_str(cells.join("  ").trim_end());
        out.push('\n');
    }
    out
}
