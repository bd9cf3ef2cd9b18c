//! `ridelab ts synthesize MODEL.toml --out DIR`: a PDC controller by LMIs (library
//! `lmi::pdc`), then closed-loop runs on the T-S model (unclipped: where the guarantee
//! applies) and on the nonlinear model (commands clipped to the current range), compared
//! with passive-off, passive-on and skyhook on every test input.

use super::ts::{controller_json, load, parse_file, problem, write_controller, Overrides};
use crate::error::{CliError, CliResult};
use crate::output::{json, num, OutDir, Staging};
use crate::report::{render_html, Block};
use ridelab::control::{Controller, PdcController};
use ridelab::fuzzy::takagi_sugeno::build as build_ts;
use ridelab::fuzzy::ts_closed_loop::{run, Experiment, FixedCurrent, SkyhookOnOff, CHANNELS};
use ridelab::fuzzy::ts_spec::override_bounds;
use ridelab::fuzzy::ts_validation::validate;
use ridelab::lmi::pdc::InputBound;
use ridelab::lmi::{synthesize as solve, PdcSpec, SdpSettings};
use ridelab::Error;
use serde_json::{json, Map, Value};
use std::path::Path;

pub fn synthesize(file: &Path, out: &OutDir, sets: &Overrides) -> CliResult<()> {
    if let Some((f, tree)) = super::ts::vehicle_study(file, sets)? {
        // The file is checked first, so that its own errors come before this one.
        ridelab::ts::study::VehicleTsStudy::load(tree, file).map_err(|e| CliError::new(&f, e))?;
        return Err(CliError::new(
            &f,
            ridelab::Error::Unsupported(
                "ts synthesize: PDC synthesis on a scenario's vehicle (model.type = \"vehicle\") is not built yet; the half-car study (model.type = \"halfcar-mr\") has it".into(),
            ),
        ));
    }
    let (f, spec) = parse_file(file, sets)?;
    if spec.model_type().map_err(|e| CliError::new(&f, e))? == "affine" {
        return super::ts_affine::synthesize(&f, &spec, out);
    }
    let l = load(file, sets)?;
    let f = l.file.clone();
    let err = |e: Error| CliError::new(&f, e);
    let Some(syn) = l.spec.synthesis.clone() else {
        return Err(err(Error::invalid(
            "synthesis",
            "is required for `ts synthesize` (problem, performance, ...)",
        )));
    };
    let problem = problem(&syn.problem).map_err(err)?;
    let rate = syn.sample_rate.unwrap_or(1000.0);
    let duration = l.spec.validation.duration;
    if !(rate.is_finite() && rate * duration >= 10.0 && rate <= 1e6) {
        return Err(err(Error::invalid(
            "synthesis.sample_rate",
            format!(
                "must give at least 10 samples over the {duration} s run and at most 10⁶ Hz, got {rate}"
            ),
        )));
    }
    let dt = 1.0 / rate;
    // Closed-loop attenuation is measured on the recorded channels, so the performance
    // outputs must be among them.
    let mut weights = [0.0; 4];
    for (k, p) in syn.performance.iter().enumerate() {
        match CHANNELS[..4].iter().position(|c| *c == p.output) {
            Some(j) => weights[j] = p.weight,
            None => {
                return Err(err(Error::invalid(
                    format!("synthesis.performance[{k}].output"),
                    format!(
                        "unknown output `{}`; allowed: {}",
                        p.output,
                        CHANNELS[..4].join(", ")
                    ),
                )))
            }
        }
    }
    // The design model: the validated sectors, with `design_bounds` replacing some.
    let names = l.model.premise_names();
    let mut design = l.model.clone();
    override_bounds(
        &names,
        &mut design.bounds,
        &syn.design_bounds,
        "synthesis.design_bounds",
    )
    .map_err(err)?;
    let ts = build_ts(&design).map_err(err)?;
    let performance = syn.performance(&design, &ts).map_err(err)?;
    // State scale and input-bound points: each state's peak over the passive test runs.
    let tests = l.spec.test_inputs().map_err(err)?;
    let v = &l.spec.validation;
    let mut peaks = [0.0f64; 12];
    for (_, input) in &tests {
        let r = validate(&l.model, &l.ts, input, v.duration, 200.0).map_err(err)?;
        for (k, p) in peaks.iter_mut().enumerate() {
            *p = r.nonlinear[k].iter().fold(*p, |a, x| a.max(x.abs()));
        }
    }
    // A state the tests never move keeps its own unit as scale.
    let peaks: Vec<f64> = peaks
        .iter()
        .map(|&p| if p > 1e-12 { p } else { 1.0 })
        .collect();
    let (lo, hi) = design.current_range;
    let i0 = design.nominal_current;
    let limit = (hi - i0).min(i0 - lo);
    if syn.input_bound && limit <= 0.0 {
        return Err(err(Error::invalid(
            "model.nominal_current",
            format!(
                "is at an end of the current range [{lo}, {hi}] A, so input_bound leaves no \
                 command; allowed: strictly inside the range"
            ),
        )));
    }
    let input_bound = syn.input_bound.then(|| InputBound {
        limit,
        points: (0..12)
            .map(|k| {
                let mut p = vec![0.0; 12];
                p[k] = peaks[k];
                p
            })
            .collect(),
    });
    let spec = PdcSpec {
        problem,
        decay_rate: syn.decay_rate,
        performance,
        input_bound,
        margin: None,
        state_scale: Some(peaks.clone()),
        fixed_gamma: None,
        refine_gamma: syn.refine_gamma.unwrap_or(true),
        settings: SdpSettings::default(),
    };
    let d = solve(&ts, &spec).map_err(err)?;
    let worst = d.largest_lmi_eigenvalue().unwrap_or(f64::NAN);
    let controller = controller_json(&ts, &d, &syn, syn.input_bound.then_some(limit));
    let stage = write_controller(Staging::new(out)?, &f, &controller, &d)?;
    // Closed loops.
    let clip = vec![(lo - i0, hi - i0); 2];
    let mut table = Vec::new();
    let mut doc = Map::new();
    // The PDC law, with the command range clamped (the damper) or only counted (T-S plant).
    let pdc = |clamp: bool| {
        PdcController::new(
            "pdc",
            design.clone(),
            ts.clone(),
            d.gains.clone(),
            dt,
            Some(clip.clone()),
            clamp,
        )
        .map_err(err)
    };
    for (case, input) in &tests {
        let mut per = Map::new();
        let mut runs: Vec<(String, &str, Box<dyn Controller>, bool)> = vec![
            (
                "passive-off".into(),
                "nonlinear",
                Box::new(FixedCurrent::new("passive-off", &design, lo)),
                false,
            ),
            (
                "passive-on".into(),
                "nonlinear",
                Box::new(FixedCurrent::new("passive-on", &design, hi)),
                false,
            ),
            (
                "skyhook".into(),
                "nonlinear",
                Box::new(SkyhookOnOff::new(design.clone(), dt)),
                false,
            ),
            ("pdc".into(), "nonlinear", Box::new(pdc(true)?), false),
            ("pdc".into(), "ts", Box::new(pdc(false)?), true),
        ];
        for (label, plant, ctl, on_ts) in runs.iter_mut() {
            let ex = Experiment {
                input,
                duration: v.duration,
                output_rate: v.output_rate,
                weights,
            };
            let r = run(&design, on_ts.then_some(&ts), &ts, ctl.as_mut(), &ex).map_err(err)?;
            let clip_fraction = r
                .report
                .iter()
                .find(|(k, _)| k == "clip_fraction")
                .map(|x| x.1);
            let key = format!("{label}@{plant}");
            per.insert(
                key.clone(),
                json!({
                    "rms.body.heave_acc": r.rms[0], "rms.body.pitch_acc": r.rms[1],
                    "rms.front.travel": r.rms[2], "rms.rear.travel": r.rms[3],
                    "attenuation": r.attenuation, "clip_fraction": clip_fraction,
                    "outside_sectors_fraction": r.outside_fraction,
                    "sector_exits": r.exits.iter().map(|(t, e)| json!({"premise": e.premise, "first_exit_t": t, "largest_value": e.value, "largest_distance": e.by})).collect::<Vec<_>>(),
                }),
            );
            table.push(vec![
                case.clone(),
                label.clone(),
                plant.to_string(),
                format!("{:.4}", r.rms[0]),
                format!("{:.4}", r.rms[1]),
                format!("{:.5}", r.rms[2]),
                format!("{:.5}", r.rms[3]),
                r.attenuation.map_or("".into(), |a| format!("{a:.2}")),
                clip_fraction.map_or("".into(), |c| format!("{:.3}", c)),
                format!("{:.3}", r.outside_fraction),
            ]);
        }
        doc.insert(case.clone(), Value::Object(per));
    }
    let gamma = d.gamma;
    doc.insert("gamma".into(), json!(gamma));
    let headers = [
        "case",
        "controller",
        "plant",
        "rms.body.heave_acc",
        "rms.body.pitch_acc",
        "rms.front.travel",
        "rms.rear.travel",
        "attenuation",
        "clip_fraction",
        "outside_sectors",
    ];
    let mut csv_text = headers.join(",") + "\n";
    for r in &table {
        csv_text.push_str(&r.join(","));
        csv_text.push('\n');
    }
    stage.write("closed_loop.csv", csv_text)?;
    stage.write("closed_loop.json", json(&Value::Object(doc)))?;
    let blocks = vec![
        Block::Paragraph(l.spec.description.clone().unwrap_or_default()),
        Block::KeyValues(vec![
            ("problem".into(), syn.problem.clone()),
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
            headers: headers.iter().map(|s| s.to_string()).collect(),
            rows: table.clone(),
        },
    ];
    stage.write(
        "report.html",
        render_html(
            &format!(
                "ridelab ts synthesize: {}",
                l.spec.name.clone().unwrap_or_else(|| f.clone())
            ),
            &blocks,
        ),
    )?;
    let dir = stage.commit()?;
    println!(
        "{}: γ = {}, {} LMIs, largest eigenvalue {:.3e}",
        d.status.as_str(),
        gamma.map_or("—".into(), num),
        d.n_lmis,
        worst
    );
    for r in &table {
        println!("{}", r.join("  "));
    }
    println!("wrote {}", dir.display());
    Ok(())
}
