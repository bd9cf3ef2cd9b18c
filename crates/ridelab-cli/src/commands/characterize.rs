//! `ridelab characterize DAMPER.toml --out DIR`: force loops of a damper model under a
//! sinusoidal stroke at several command levels (source study 001 Figures 5–6).

use crate::error::{CliError, CliResult};
use crate::figures::write_plot;
use crate::output::{csv, num, OutDir, Staging};
use crate::report::{render_html, Block, PlotSpec, Series};
use ridelab::analysis::{characterize, Loop, SineTest};
use ridelab::scenario::schema::DamperSpec;
use ridelab::scenario::{
    build, deserialize_located, deserialize_located_at, expand_damper_table, read_tree,
};
use ridelab::sim::{Dopri5Settings, Method};
use serde::Deserialize;
use std::path::Path;
use std::time::Instant;

/// A characterisation file (docs/scenarios.md, "Damper characterisation").
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Spec {
    schema_version: i64,
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: Option<String>,
    /// A damper table as in a scenario's `damper` slot (with `preset` or all keys).
    damper: toml::Value,
    test: TestSpec,
    #[serde(default)]
    simulation: Option<SimSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TestSpec {
    /// Hz
    frequency: f64,
    /// m
    amplitude: f64,
    /// Command levels in the damper's command unit.
    commands: Vec<f64>,
    #[serde(default)]
    cycles: Option<f64>,
    /// Hz; default 200 samples per cycle.
    #[serde(default)]
    sample_rate: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SimSpec {
    /// "dopri5" (default) or "rosenbrock".
    #[serde(default)]
    integrator: Option<String>,
    #[serde(default)]
    rtol: Option<f64>,
    #[serde(default)]
    atol: Option<f64>,
    #[serde(default)]
    max_step: Option<f64>,
}

pub fn cmd(file: &Path, out: &OutDir) -> CliResult<()> {
    let f = file.display().to_string();
    let err = |e: ridelab::Error| CliError::new(&f, e);
    let tree = read_tree(file).map_err(err)?;
    let mut spec: Spec = deserialize_located(tree).map_err(err)?;
    if spec.schema_version != ridelab::scenario::schema::SCHEMA_VERSION {
        return Err(err(ridelab::Error::invalid(
            "schema_version",
            "unsupported; allowed: 1",
        )));
    }
    expand_damper_table(&mut spec.damper, "damper").map_err(err)?;
    let dspec: DamperSpec = deserialize_located_at(spec.damper.clone(), "damper").map_err(err)?;
    let damper = build::damper(&dspec, "damper").map_err(err)?;
    let unit = damper.command_unit().map_or("", |u| u.symbol());
    let t = &spec.test;
    let test = SineTest {
        frequency: t.frequency,
        amplitude: t.amplitude,
        cycles: t.cycles.unwrap_or(3.0),
        sample_rate: t.sample_rate.unwrap_or(200.0 * t.frequency),
    };
    // Before the settings: the default max_step is 1/(50 f).
    test.check(&t.commands).map_err(err)?;
    // Reference-grade defaults: the loops are compared with other tools.
    let sim = spec.simulation.as_ref();
    let d = Dopri5Settings {
        rtol: sim.and_then(|s| s.rtol).unwrap_or(1e-9),
        atol: sim.and_then(|s| s.atol).unwrap_or(1e-12),
        max_step: sim
            .and_then(|s| s.max_step)
            .unwrap_or(1.0 / (50.0 * t.frequency.abs().max(1e-9))),
    };
    for (k, v) in [("rtol", d.rtol), ("atol", d.atol), ("max_step", d.max_step)] {
        ridelab::error::require_positive(&format!("simulation.{k}"), v).map_err(err)?;
    }
    let stage = Staging::new(out)?;
    let t0 = Instant::now();
    let method = match sim
        .and_then(|s| s.integrator.as_deref())
        .unwrap_or("dopri5")
    {
        "dopri5" => Method::Dopri5(d),
        "rosenbrock" => Method::Rosenbrock(d),
        other => {
            return Err(err(ridelab::Error::invalid(
                "simulation.integrator",
                format!("unknown integrator `{other}`; allowed: dopri5, rosenbrock"),
            )))
        }
    };
    let loops = characterize(damper.as_ref(), &test, &t.commands, method).map_err(err)?;
    let wall = t0.elapsed().as_secs_f64();
    let header: Vec<String> = ["command", "t", "displacement", "velocity", "force"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut cols: Vec<Vec<Option<f64>>> = vec![Vec::new(); 5];
    for l in &loops {
        for k in 0..l.t.len() {
            cols[0].push(Some(l.command));
            cols[1].push(Some(l.t[k]));
            cols[2].push(Some(l.displacement[k]));
            cols[3].push(Some(l.velocity[k]));
            cols[4].push(Some(l.force[k]));
        }
    }
    stage.write("loops.csv", csv(&header, &cols))?;
    let sum_header: Vec<String> = [
        "command",
        "peak_force",
        "loop_area",
        "equivalent_damping",
        "steps",
        "rejected_steps",
        "rhs_evals",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let sum_cols: Vec<Vec<Option<f64>>> = vec![
        loops.iter().map(|l| Some(l.command)).collect(),
        loops.iter().map(|l| Some(l.peak_force)).collect(),
        loops.iter().map(|l| Some(l.loop_area)).collect(),
        loops.iter().map(|l| Some(l.equivalent_damping)).collect(),
        loops.iter().map(|l| Some(l.stats.steps as f64)).collect(),
        loops
            .iter()
            .map(|l| Some(l.stats.rejected_steps as f64))
            .collect(),
        loops
            .iter()
            .map(|l| Some(l.stats.rhs_evals as f64))
            .collect(),
    ];
    stage.write("summary.csv", csv(&sum_header, &sum_cols))?;
    let series = |x: fn(&Loop) -> &Vec<f64>| -> Vec<Series> {
        loops
            .iter()
            .map(|l| {
                Series::new(
                    format!("{} {unit}", num(l.command)),
                    x(l).clone(),
                    l.force.clone(),
                )
            })
            .collect()
    };
    let mut fd = PlotSpec::new(
        "Force against displacement",
        "displacement [m]",
        "force [N]",
    );
    fd.series = series(|l| &l.displacement);
    let mut fv = PlotSpec::new("Force against velocity", "velocity [m/s]", "force [N]");
    fv.series = series(|l| &l.velocity);
    let svg_fd = write_plot(&stage, "force_displacement", &fd)?;
    let svg_fv = write_plot(&stage, "force_velocity", &fv)?;
    let name = spec.name.clone().unwrap_or_else(|| f.clone());
    let blocks = vec![
        Block::Paragraph(spec.description.clone().unwrap_or_default()),
        Block::KeyValues(vec![
            (
                "damper".into(),
                format!("{} ({})", damper.model_name(), name),
            ),
            (
                "stroke".into(),
                format!(
                    "{} m amplitude at {} Hz, {} cycles, {} samples/s",
                    num(test.amplitude),
                    num(test.frequency),
                    num(test.cycles),
                    num(test.sample_rate)
                ),
            ),
            (
                "integrator".into(),
                format!(
                    "{}, rtol {:e}, atol {:e}, max step {:e} s",
                    if matches!(method, Method::Rosenbrock(_)) {
                        "ROS34PW2"
                    } else {
                        "DOPRI5"
                    },
                    d.rtol,
                    d.atol,
                    d.max_step
                ),
            ),
            (
                "wall time".into(),
                format!("{:.3} ms for {} levels", wall * 1e3, loops.len()),
            ),
            ("generated".into(), crate::commands::run::timestamp()),
        ]),
        Block::Heading("Force against displacement".into()),
        Block::Svg(svg_fd),
        Block::Heading("Force against velocity".into()),
        Block::Svg(svg_fv),
        Block::Heading("Last cycle".into()),
        Block::Table {
            headers: vec![
                format!("command [{unit}]"),
                "peak force [N]".into(),
                "energy per cycle [J]".into(),
                "equivalent damping [N·s/m]".into(),
                "steps".into(),
            ],
            rows: loops
                .iter()
                .map(|l| {
                    vec![
                        num(l.command),
                        format!("{:.2}", l.peak_force),
                        format!("{:.4}", l.loop_area),
                        format!("{:.1}", l.equivalent_damping),
                        l.stats.steps.to_string(),
                    ]
                })
                .collect(),
        },
    ];
    stage.write(
        "report.html",
        render_html(&format!("ridelab characterize: {name}"), &blocks),
    )?;
    let dir = stage.commit()?;
    for l in &loops {
        eprintln!(
            "{name}: command {} {unit}: peak force {:.1} N, {:.3} J per cycle, equivalent damping {:.0} N·s/m ({} steps, {} rejected)",
            num(l.command), l.peak_force, l.loop_area, l.equivalent_damping, l.stats.steps, l.stats.rejected_steps
        );
    }
    eprintln!("wrote {}", dir.display());
    Ok(())
}
