//! `ridelab ts validate | synthesize` for a model written in the study file
//! (`[model] type = "affine"`, fuzzy/affine_model.rs): free responses from the tests'
//! initial states, and a PDC design whose closed loop is checked against its Lyapunov
//! decay bound V(x(t)) ≤ e^{−2αt} V(x(0)) along the T-S and the nonlinear motion.

use super::ts::{controller_json, write_controller, ValidationOutputs};
use crate::error::{CliError, CliResult};
use crate::figures::write_figure;
use crate::output::{json, num, OutDir, Staging};
use crate::report::{render_html, Block, Figure, PlotSpec, Series};
use nalgebra::{DMatrix, DVector};
use ridelab::fuzzy::affine_model::AffineModel;
use ridelab::fuzzy::takagi_sugeno::{build as build_ts, TsModel, TsSystem};
use ridelab::fuzzy::ts_spec::{override_bounds, TsStudySpec};
use ridelab::fuzzy::ts_validation::{free_response, validate_affine};
use ridelab::lmi::pdc::InputBound;
use ridelab::lmi::{synthesize as solve, PdcSpec, SdpSettings};
use ridelab::Error;
use serde_json::{json, Map, Value};

fn states_figure(title: &str, t: &[f64], names: &[String], runs: &[(&str, &[Vec<f64>])]) -> Figure {
    Figure {
        title: title.to_string(),
        panels: names
            .iter()
            .enumerate()
            .take(6)
            .map(|(k, n)| {
                let mut p = PlotSpec::new(n.clone(), "time [s]", n.clone());
                p.series = runs
                    .iter()
                    .map(|(label, d)| Series::new(*label, t.to_vec(), d[k].clone()))
                    .collect();
                p
            })
            .collect(),
    }
}

/// `tree` is the study file's tree, where a failed run looks for its likely cause.
pub fn validate(f: &str, spec: &TsStudySpec, tree: &toml::Value, out: &OutDir) -> CliResult<()> {
    let err = |e: Error| CliError::new(f, e);
    let model = spec.affine_model().map_err(err)?;
    let ts = build_ts(&model).map_err(err)?;
    let v = &spec.validation;
    spec.check_validation().map_err(err)?;
    let tests = spec.initial_tests(model.states().len()).map_err(err)?;
    let stage = Staging::new(out)?;
    let mut outputs = ValidationOutputs::default();
    let mut blocks = vec![Block::Paragraph(
        spec.description.clone().unwrap_or_default(),
    )];
    for (case, x0) in &tests {
        let run = validate_affine(&model, &ts, x0, v.duration, v.output_rate)
            .map_err(|e| err(ridelab::scenario::suspect::likely_cause(e, &[tree])))?;
        outputs.add(&stage, case, &run)?;
        let fig = states_figure(
            &format!("{case}: nonlinear and T-S models"),
            &run.t,
            &run.names,
            &[("nonlinear", &run.nonlinear), ("T-S", &run.ts)],
        );
        let svg = write_figure(&stage, &format!("validation-{case}"), &fig)?;
        blocks.push(Block::Heading(format!("Case {case}")));
        blocks.push(Block::Svg(svg));
    }
    let title = spec.name.clone().unwrap_or_else(|| f.to_string());
    outputs.finish(stage, &title, blocks, 1)
}

/// V(x) = xᵀ P x along a closed-loop run; the largest V(t) / (e^{−2αt} V(0)).
fn decay_ratio(t: &[f64], data: &[Vec<f64>], p: &DMatrix<f64>, alpha: f64) -> (f64, f64, f64) {
    let v = |k: usize| {
        let x = DVector::from_iterator(data.len(), data.iter().map(|c| c[k]));
        (x.transpose() * p * &x)[(0, 0)]
    };
    let v0 = v(0);
    let mut worst = 0.0f64;
    for (k, &tk) in t.iter().enumerate() {
        worst = worst.max(v(k) / (v0 * (-2.0 * alpha * tk).exp()).max(1e-300));
    }
    (v0, v(t.len() - 1), worst)
}

pub fn synthesize(f: &str, spec: &TsStudySpec, out: &OutDir) -> CliResult<()> {
    let err = |e: Error| CliError::new(f, e);
    let Some(syn) = spec.synthesis.clone() else {
        return Err(err(Error::invalid(
            "synthesis",
            "is required for `ts synthesize`",
        )));
    };
    let problem = syn.problem;
    let mut model: AffineModel = spec.affine_model().map_err(err)?;
    spec.check_validation().map_err(err)?;
    if let Some((j, u)) = model.premise_on_input() {
        return Err(err(Error::invalid(
            format!("model.premise[{j}].product"),
            format!(
                "uses the input `{u}`; a PDC law u = Σ h_j K_j x needs premises of the state only"
            ),
        )));
    }
    let names: Vec<String> = model
        .premise_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let name_refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let mut bounds = model.bounds();
    override_bounds(
        &name_refs,
        &mut bounds,
        &syn.design_bounds,
        "synthesis.design_bounds",
    )
    .map_err(err)?;
    model.set_bounds(&bounds);
    let ts: TsSystem = build_ts(&model).map_err(err)?;
    let n = model.states().len();
    let tests = spec.initial_tests(n).map_err(err)?;
    let performance = syn.performance(&model, &ts).map_err(err)?;
    let input_bound = if syn.input_bound {
        let limit = syn.input_limit.ok_or_else(|| {
            err(Error::invalid(
                "synthesis.input_limit",
                "is required with input_bound = true for an affine model",
            ))
        })?;
        Some(InputBound {
            limit,
            points: tests.iter().map(|t| t.1.clone()).collect(),
        })
    } else {
        None
    };
    let pdc = PdcSpec {
        problem,
        decay_rate: syn.decay_rate,
        performance,
        input_bound,
        margin: None,
        state_scale: syn.state_scale.clone(),
        fixed_gamma: None,
        refine_gamma: syn.refine_gamma.unwrap_or(true),
        settings: SdpSettings::default(),
    };
    let d = solve(&ts, &pdc).map_err(err)?;
    let worst = d.largest_lmi_eigenvalue().unwrap_or(f64::NAN);
    let controller = controller_json(
        &ts,
        &d,
        &syn,
        if syn.input_bound {
            syn.input_limit
        } else {
            None
        },
    );
    let stage = write_controller(Staging::new(out)?, f, &controller, &d)?;
    let p = d.p.clone().unwrap_or_else(|| DMatrix::identity(n, n));
    let alpha = syn.decay_rate;
    let law = |x: &[f64]| -> Vec<f64> {
        let (h, _) = ts.memberships(&model.premise_values(x, &[]));
        let xv = DVector::from_column_slice(x);
        let mut u = DVector::zeros(ts.inputs.len());
        for (hj, k) in h.iter().zip(&d.gains) {
            u += k * &xv * *hj;
        }
        u.iter().copied().collect()
    };
    let nw = model.disturbances().len();
    let w = vec![0.0; nw];
    let v = &spec.validation;
    let mut doc = Map::new();
    let mut rows = Vec::new();
    let mut figures = Vec::new();
    for (case, x0) in &tests {
        let mut per = Map::new();
        let mut recs = Vec::new();
        let ts_f = |x: &[f64]| {
            let u = law(x);
            ts.rhs(&model.premise_values(x, &u), x, &u, &w)
        };
        let nl_f = |x: &[f64]| model.rhs(x, &law(x), &w);
        for (label, fun) in [
            ("pdc@ts", &ts_f as &(dyn Fn(&[f64]) -> Vec<f64> + Sync)),
            ("pdc@nonlinear", &nl_f),
        ] {
            let rec =
                free_response(fun, &model.states(), x0, v.duration, v.output_rate).map_err(err)?;
            let (v0, vt, ratio) = decay_ratio(&rec.t, &rec.data, &p, alpha);
            per.insert(
                label.into(),
                json!({"V0": v0, "V_end": vt, "largest_V_over_bound": ratio}),
            );
            rows.push(vec![
                case.clone(),
                label.to_string(),
                format!("{v0:.4e}"),
                format!("{vt:.4e}"),
                format!("{ratio:.6}"),
            ]);
            recs.push(rec);
        }
        doc.insert(case.clone(), Value::Object(per));
        if let [on_ts, on_nl] = recs.as_slice() {
            let fig = states_figure(
                &format!("{case}: the PDC loop on the T-S and on the nonlinear model"),
                &on_ts.t,
                &model.states(),
                &[
                    ("PDC on T-S", &on_ts.data),
                    ("PDC on nonlinear", &on_nl.data),
                ],
            );
            let svg = write_figure(&stage, &format!("closed-loop-{case}"), &fig)?;
            figures.push((case.clone(), svg));
        }
    }
    doc.insert("gamma".into(), json!(d.gamma));
    doc.insert("decay_rate".into(), json!(alpha));
    stage.write("closed_loop.json", json(&Value::Object(doc)))?;
    let title = spec.name.clone().unwrap_or_else(|| f.to_string());
    let mut blocks = vec![
        Block::Paragraph(spec.description.clone().unwrap_or_default()),
        Block::KeyValues(vec![
            (
                "status".into(),
                format!(
                    "{} (solver {})",
                    d.status.as_str(),
                    d.solver_status.as_str()
                ),
            ),
            ("gamma".into(), d.gamma.map_or("—".into(), num)),
            (
                "LMIs".into(),
                format!(
                    "{} LMIs, largest eigenvalue {:.3e} (strict blocks must be < 0)",
                    d.n_lmis, worst
                ),
            ),
        ]),
        Block::Heading("Closed loop: V(x(t)) against e^(−2αt) V(x(0))".into()),
        Block::Table {
            headers: vec![
                "case".into(),
                "run".into(),
                "V(0)".into(),
                "V(end)".into(),
                "largest V / bound (≤ 1)".into(),
            ],
            rows: rows.clone(),
        },
    ];
    for (case, svg) in figures {
        blocks.push(Block::Heading(format!("Case {case}")));
        blocks.push(Block::Svg(svg));
    }
    stage.write(
        "report.html",
        render_html(&format!("ridelab ts synthesize: {title}"), &blocks),
    )?;
    let dir = stage.commit()?;
    eprintln!(
        "{}: {} LMIs, largest eigenvalue {:.3e}",
        d.status.as_str(),
        d.n_lmis,
        worst
    );
    let headers: Vec<String> = ["case", "run", "V(0)", "V(end)", "largest V / bound (≤ 1)"]
        .map(String::from)
        .to_vec();
    eprint!("{}", super::ts_synthesize::aligned(&headers, &rows));
    eprintln!("wrote {}", dir.display());
    Ok(())
}
