//! `ridelab ts build | validate` on a scenario's vehicle (`[model] type = "vehicle"`):
//! the T-S model derived from the simulator's own plant (`ridelab::ts`), validated
//! against that plant through the ordinary Runner (and the paper variant, when the file
//! has one, as `<test>-paper`). Outputs: docs/outputs.md, in the simulator's names.

use super::ts::{figure, premise_figure, ValidationOutputs};
use crate::error::{CliError, CliResult};
use crate::figures::write_figure;
use crate::output::{json, num, OutDir, Staging};
use crate::report::Block;
use ridelab::ts::study::VehicleTsStudy;
use std::path::Path;
use std::time::Instant;

fn load(f: &str, file: &Path, tree: toml::Value) -> CliResult<VehicleTsStudy> {
    VehicleTsStudy::load(tree, file).map_err(|e| CliError::new(f, e))
}

pub fn build(f: &str, file: &Path, tree: toml::Value, out: &OutDir) -> CliResult<()> {
    let study = load(f, file, tree)?;
    let stage = Staging::new(out)?;
    stage.write("ts_model.json", json(&study.system.to_json()))?;
    let dir = stage.commit()?;
    eprintln!(
        "{} rules over {} premises; wrote {}",
        study.system.rules.len(),
        study.system.premises.len(),
        dir.join("ts_model.json").display()
    );
    Ok(())
}

pub fn validate(f: &str, file: &Path, tree: toml::Value, out: &OutDir) -> CliResult<()> {
    let study = load(f, file, tree)?;
    let t0 = Instant::now();
    let cases = ridelab::study::ts::validate_vehicle(&study).map_err(|e| CliError::new(f, e))?;
    let v = &study.spec.validation;
    let runs: Vec<_> = cases
        .into_iter()
        .map(|(name, run, paper)| {
            let sectors = match (&study.paper, paper) {
                (Some(p), true) => &p.system.premises,
                _ => &study.system.premises,
            };
            (name, run, sectors)
        })
        .collect();
    let wall = t0.elapsed().as_secs_f64();
    let stage = Staging::new(out)?;
    let mut outputs = ValidationOutputs::default();
    let mut blocks = vec![Block::Paragraph(
        study.spec.description.clone().unwrap_or_default(),
    )];
    for (case, run, sectors) in &runs {
        outputs.add(&stage, case, run)?;
        let svg = write_figure(&stage, &format!("validation-{case}"), &figure(case, run))?;
        blocks.push(Block::Heading(format!("Case {case}")));
        blocks.push(Block::Svg(svg));
        let svg = write_figure(
            &stage,
            &format!("premises-{case}"),
            &premise_figure(case, run, sectors),
        )?;
        blocks.push(Block::Svg(svg));
    }
    let sim_time = v.duration * runs.len() as f64 * 2.0;
    blocks.insert(
        1,
        Block::KeyValues(vec![
            ("model".into(), f.to_string()),
            ("scenario".into(), study.spec.model.scenario.clone()),
            (
                "operating command".into(),
                study
                    .command0
                    .iter()
                    .map(|v| num(*v))
                    .collect::<Vec<_>>()
                    .join(", "),
            ),
            (
                "premises".into(),
                super::ts::sectors_text(&study.system.premises),
            ),
            (
                "wall time".into(),
                format!(
                    "{:.3} s for {} runs of {} s (real-time factor {:.1})",
                    wall,
                    runs.len() * 2,
                    num(v.duration),
                    sim_time / wall.max(1e-12)
                ),
            ),
            ("generated".into(), crate::commands::run::timestamp()),
        ]),
    );
    let title = study.spec.name.clone().unwrap_or_else(|| f.to_string());
    outputs.finish(stage, &title, blocks, 2)
}
