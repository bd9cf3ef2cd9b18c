//! `ridelab ts build | validate | synthesize` end to end on studies/halfcar-mr-ts/model.toml
//! (docs/outputs.md): files and names, the exactness bar of issue 4 (1e-6 of each state's
//! peak), the paper variant reported separately, located errors for bad models, and (with
//! the `lmi` feature) the synthesised controller re-checked from controller.json.
#![allow(clippy::unwrap_used)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const MODEL: &str = "studies/halfcar-mr-ts/model.toml";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn ridelab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ridelab"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

fn out_dir(test: &str) -> String {
    let p = std::env::temp_dir().join(format!("ridelab-ts-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p.display().to_string()
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn ts_build_writes_sixteen_rules() {
    let out = out_dir("build");
    ok(&ridelab(&["ts", "build", MODEL, "--out", &out]));
    let v = read_json(&Path::new(&out).join("ts_model.json"));
    assert_eq!(v["rules"].as_array().unwrap().len(), 16);
    let names: Vec<&str> = v["premises"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "front.force_per_amp",
            "front.epsilon",
            "rear.force_per_amp",
            "rear.epsilon"
        ]
    );
    for p in v["premises"].as_array().unwrap() {
        assert!(p["min"].as_f64().unwrap() < p["max"].as_f64().unwrap());
    }
    // The Bouc-Wen premise cannot be positive when γ ≥ |β|: the sector stops at 0.
    assert_eq!(v["premises"][1]["max"].as_f64(), Some(0.0));
}

#[test]
fn ts_validate_meets_the_exactness_bar_and_reports_the_paper_variant() {
    let out = out_dir("validate");
    ok(&ridelab(&["ts", "validate", MODEL, "--out", &out]));
    let dir = Path::new(&out);
    let v = read_json(&dir.join("validation.json"));
    for case in ["bump", "sine"] {
        let per = v[case].as_object().unwrap();
        assert_eq!(per.len(), 14, "12 states and 2 accelerations");
        for (state, e) in per {
            let rel = e["max_rel_error"].as_f64().unwrap();
            assert!(rel <= 1e-6, "{case} {state}: {rel:e}");
            assert!(e["peak"].as_f64().unwrap() > 0.0, "{case} {state}");
        }
        let header = std::fs::read_to_string(dir.join(format!("validation-{case}.csv")))
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string();
        assert!(header.starts_with("t,nonlinear.body.heave,"), "{header}");
        assert!(header.contains(",ts.front.current_offset,"), "{header}");
        assert!(dir.join(format!("plots/validation-{case}.svg")).exists());
        assert!(dir.join(format!("plots/premises-{case}.png")).exists());
        // The paper variant (no coil lag, changed constants) is reported on its own and
        // its error is not at integrator level.
        let paper = v[format!("{case}-paper")].as_object().unwrap();
        assert_eq!(paper.len(), 12, "10 states and 2 accelerations");
        let worst = paper
            .values()
            .map(|e| e["max_rel_error"].as_f64().unwrap())
            .fold(0.0, f64::max);
        assert!(worst > 1e-3, "{case}-paper: {worst:e}");
    }
    let exits = read_json(&dir.join("sector_exits.json"));
    assert_eq!(exits["bump"].as_array().unwrap().len(), 0);
    assert!(dir.join("report.html").exists());
}

/// Bad models get one located message naming the file and the key path.
#[test]
fn bad_t_s_models_are_rejected_with_located_messages() {
    let text = std::fs::read_to_string(root().join(MODEL)).unwrap();
    let cases = [
        (
            text.replace(
                "margin = 0.25",
                "margin = 0.25\ngiven = { \"front.epsilon\" = [0.0, -10.0] }",
            ),
            "bounds.given.\"front.epsilon\": must be [min, max] with min < max",
        ),
        (
            text.replace(
                "margin = 0.25",
                "margin = 0.25\ngiven = { \"front.speed\" = [0.0, 1.0] }",
            ),
            "bounds.given.\"front.speed\": unknown premise; allowed: front.force_per_amp",
        ),
        (
            text.replace("type = \"halfcar-mr\"", "type = \"quarter-mr\""),
            "model.type: unknown model `quarter-mr`; allowed: halfcar-mr",
        ),
        (
            text.replace("premises = \"force-per-ampere\"", "premises = \"voltage\""),
            "model.premises: unknown premise set `voltage`",
        ),
        (
            text.replace("[model]", "[model]\ncurrent_range = [1.75, 0.18]"),
            "model.current_range: must be [min, max] A with 0 ≤ min < max",
        ),
        (
            text.replace("width = 0.25", "width = -0.25"),
            "tests[0].width",
        ),
        (
            text.replace("name = \"sine\"", "name = \"bump-paper\""),
            "tests[1].name: `bump-paper` is reserved",
        ),
        (
            text.replace("output_rate = 500.0", "output_rate = 1.0"),
            "validation.output_rate: gives 5 samples over the duration; allowed: 10 to 10⁷",
        ),
    ];
    let dir = std::env::temp_dir().join(format!("ridelab-ts-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (k, (t, want)) in cases.iter().enumerate() {
        let f = dir.join(format!("bad{k}.toml"));
        std::fs::write(&f, t).unwrap();
        let out = dir.join(format!("out{k}"));
        let o = ridelab(&[
            "ts",
            "validate",
            f.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "case {k} accepted");
        assert!(err.contains(want), "case {k}: {err}");
        assert!(
            err.contains(&format!("bad{k}.toml")),
            "case {k} names the file: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "case {k}: no partial output");
    }
}

/// Issue 4's Must-show for synthesis: X and K_i from controller.json satisfy the stated LMIs
/// (each Ψ_ii rebuilt here from the vertex matrices, with the performance rows written out
/// by hand), every closed-loop vertex has H∞ norm ≤ γ (frequency sweep), and the unclipped
/// T-S closed loop attains an attenuation no worse than γ on both inputs.
#[cfg(feature = "lmi")]
#[test]
fn ts_synthesize_returns_a_verified_controller() {
    use nalgebra::{Complex, DMatrix};
    use ridelab::fuzzy::halfcar_mr::HalfCarMr;
    use ridelab::fuzzy::takagi_sugeno::build;
    use ridelab::fuzzy::ts_spec::parse;
    let out = out_dir("synth");
    ok(&ridelab(&["ts", "synthesize", MODEL, "--out", &out]));
    let dir = Path::new(&out);
    let c = read_json(&dir.join("controller.json"));
    assert_eq!(c["status"], "feasible");
    assert_eq!(c["problem"], "hinf");
    let gamma = c["gamma"].as_f64().unwrap();
    let mat = |v: &Value| {
        let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
        let (r, k) = (rows.len(), rows[0].len());
        DMatrix::from_row_iterator(r, k, rows.into_iter().flatten())
    };
    let x = mat(&c["X"]);
    let gains: Vec<DMatrix<f64>> = c["gains"].as_array().unwrap().iter().map(mat).collect();
    assert_eq!(gains.len(), 16);
    assert_eq!(gains[0].shape(), (2, 12));
    // The vertex systems at the design sectors controller.json lists.
    let spec = parse(ridelab::scenario::read_tree(&root().join(MODEL)).unwrap()).unwrap();
    let base = spec.base_model().unwrap();
    let mut bounds = base.bounds;
    for (j, p) in c["premises"].as_array().unwrap().iter().enumerate() {
        bounds[j] = (p["min"].as_f64().unwrap(), p["max"].as_f64().unwrap());
    }
    let design = HalfCarMr { bounds, ..base };
    let ts = build(&design).unwrap();
    // z = (z̈, θ̈, 10 Δ_f, 10 Δ_r): the acceleration rows of A_i and the travel forms.
    let weights: Vec<f64> = c["performance"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["weight"].as_f64().unwrap())
        .collect();
    assert_eq!(weights, [1.0, 1.0, 10.0, 10.0]);
    let perf_c = |a: &DMatrix<f64>| {
        let mut cz = DMatrix::zeros(4, 12);
        for k in 0..12 {
            cz[(0, k)] = a[(4, k)];
            cz[(1, k)] = a[(5, k)];
        }
        cz[(2, 0)] = 10.0;
        cz[(2, 1)] = 10.0 * design.a;
        cz[(2, 2)] = -10.0;
        cz[(3, 0)] = 10.0;
        cz[(3, 1)] = -10.0 * design.b;
        cz[(3, 3)] = -10.0;
        cz
    };
    let lam_x = x.clone().symmetric_eigenvalues().min();
    assert!(lam_x > 0.0, "X must be positive definite: {lam_x:e}");
    for (i, r) in ts.rules.iter().enumerate() {
        // B is the same in every rule, so the diagonal blocks are the whole condition.
        assert_eq!(r.b, ts.rules[0].b);
        let m = &gains[i] * &x;
        let q = &r.a * &x + &r.b * &m;
        let cz = perf_c(&r.a) * &x; // D_i = row of B = 0 for these outputs
        let mut psi = DMatrix::zeros(18, 18);
        psi.view_mut((0, 0), (12, 12))
            .copy_from(&(&q + q.transpose()));
        psi.view_mut((0, 12), (12, 2)).copy_from(&r.e);
        psi.view_mut((12, 0), (2, 12)).copy_from(&r.e.transpose());
        psi.view_mut((0, 14), (12, 4)).copy_from(&cz.transpose());
        psi.view_mut((14, 0), (4, 12)).copy_from(&cz);
        for k in 12..18 {
            psi[(k, k)] = -gamma;
        }
        let top = psi.symmetric_eigenvalues().max();
        assert!(top < 0.0, "Ψ_{i}{i}: largest eigenvalue {top:e}");
        // The closed-loop vertex (A_i + B K_i, E, C_i) has H∞ norm ≤ γ: σ_max over a sweep.
        let acl = &r.a + &r.b * &gains[i];
        let cc = perf_c(&r.a);
        let mut peak = 0.0f64;
        for k in 0..=300 {
            let w = 10f64.powf(-1.0 + 5.0 * k as f64 / 300.0); // 0.1 to 10⁴ rad/s
            let jw = DMatrix::<Complex<f64>>::from_fn(12, 12, |p, q| {
                let d = if p == q {
                    Complex::new(0.0, w)
                } else {
                    Complex::new(0.0, 0.0)
                };
                d - Complex::new(acl[(p, q)], 0.0)
            });
            let e = r.e.map(|v| Complex::new(v, 0.0));
            let g = cc.map(|v| Complex::new(v, 0.0)) * jw.lu().solve(&e).unwrap();
            peak = peak.max(g.singular_values().max());
        }
        assert!(peak <= gamma, "vertex {i}: H∞ norm ≥ {peak} > γ {gamma}");
    }
    let cl = read_json(&dir.join("closed_loop.json"));
    for case in ["bump", "sine"] {
        let att = cl[case]["pdc@ts"]["attenuation"].as_f64().unwrap();
        assert!(att <= gamma, "{case}: attenuation {att} > γ {gamma}");
        let outside = cl[case]["pdc@nonlinear"]["outside_sectors_fraction"]
            .as_f64()
            .unwrap();
        assert!((0.0..=1.0).contains(&outside), "{case}: {outside}");
        // At rest ε = 0 lies outside the design sector (ε ≤ −20 1/s): reported, with its exit.
        let exits = cl[case]["pdc@nonlinear"]["sector_exits"]
            .as_array()
            .unwrap();
        assert!(
            exits.iter().any(|e| e["premise"] == "front.epsilon"),
            "{case}"
        );
        let clip = cl[case]["pdc@nonlinear"]["clip_fraction"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&clip), "{case}: clip fraction {clip}");
        // A stiffer damper passes more of the road to the body: passive-on above passive-off.
        let acc = |k: &str| cl[case][k]["rms.body.heave_acc"].as_f64().unwrap();
        assert!(
            acc("passive-on@nonlinear") > acc("passive-off@nonlinear"),
            "{case}"
        );
    }
}

const AFFINE: &str = "studies/ts-affine-example/model.toml";

/// A T-S model written in the TOML file: 4 rules, exact inside its sectors, and (with
/// `lmi`) a PDC law under which V = xᵀPx decays at least like e^{−2αt} on both models.
#[test]
fn affine_model_written_in_toml_builds_and_validates() {
    let out = out_dir("affine-build");
    ok(&ridelab(&["ts", "build", AFFINE, "--out", &out]));
    let v = read_json(&Path::new(&out).join("ts_model.json"));
    assert_eq!(v["rules"].as_array().unwrap().len(), 4);
    // Rule 0b11: x² and |v| at their maxima: ∂v̇/∂x = 1 − 4, ∂v̇/∂v = −0.1·3.
    assert_eq!(v["rules"][3]["A"][1][0].as_f64(), Some(-3.0));
    assert!((v["rules"][3]["A"][1][1].as_f64().unwrap() + 0.3).abs() < 1e-15);
    let out = out_dir("affine-validate");
    ok(&ridelab(&["ts", "validate", AFFINE, "--out", &out]));
    let v = read_json(&Path::new(&out).join("validation.json"));
    for case in ["right", "left-moving"] {
        for (state, e) in v[case].as_object().unwrap() {
            let rel = e["max_rel_error"].as_f64().unwrap();
            assert!(rel <= 1e-6, "{case} {state}: {rel:e}");
        }
    }
    // A premise naming an unknown state is a located error.
    let text = std::fs::read_to_string(root().join(AFFINE)).unwrap();
    let bad = text.replace("product = [\"x\", \"x\"]", "product = [\"x\", \"y\"]");
    let dir = std::env::temp_dir().join(format!("ridelab-ts-affine-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.toml");
    std::fs::write(&f, bad).unwrap();
    let o = ridelab(&[
        "ts",
        "build",
        f.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        e.contains("model.premise[0].product[1]: unknown state or input `y`; allowed: x, v, u"),
        "{e}"
    );
}

#[cfg(feature = "lmi")]
#[test]
fn affine_model_gets_a_pdc_law_that_meets_its_decay_bound() {
    let out = out_dir("affine-synth");
    ok(&ridelab(&["ts", "synthesize", AFFINE, "--out", &out]));
    let c = read_json(&Path::new(&out).join("controller.json"));
    assert_eq!(c["status"], "feasible");
    assert_eq!(c["gains"].as_array().unwrap().len(), 4);
    let cl = read_json(&Path::new(&out).join("closed_loop.json"));
    for case in ["right", "left-moving"] {
        for run in ["pdc@ts", "pdc@nonlinear"] {
            let r = &cl[case][run];
            assert!(
                r["largest_V_over_bound"].as_f64().unwrap() <= 1.0 + 1e-6,
                "{case} {run}"
            );
            // Input-bound points: the initial states lie in the ellipsoid xᵀPx ≤ 1.
            assert!(r["V0"].as_f64().unwrap() <= 1.0 + 1e-6, "{case} {run}");
            assert!(r["V_end"].as_f64().unwrap() < 1e-3 * r["V0"].as_f64().unwrap());
        }
    }
}

/// An infeasible design is reported as such, never as a controller: a decay rate above the
/// slowest mode the current cannot reach (about 0.13 1/s) cannot be had.
#[cfg(feature = "lmi")]
#[test]
fn infeasible_synthesis_is_a_status_not_a_controller() {
    let out = out_dir("infeasible");
    let o = ridelab(&[
        "ts",
        "synthesize",
        MODEL,
        "--out",
        &out,
        "--set",
        "synthesis.problem=\"stabilisation\"",
        "--set",
        "synthesis.decay_rate=0.5",
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("synthesis: no controller: infeasible"), "{e}");
    let c = read_json(&Path::new(&out).join("controller.json"));
    assert_eq!(c["status"], "infeasible");
    assert_eq!(c["gains"].as_array().unwrap().len(), 0);
    assert!(c["X"].is_null() && c["P"].is_null());
    assert!(!Path::new(&out).join("closed_loop.csv").exists());
}

const VEHICLE: &str = "studies/halfcar-mr-ts/vehicle-ts.toml";

/// `[model] type = "vehicle"`: the T-S model of halfcar.toml's vehicle, in the
/// simulator's state names, meets the same 1e-6 exactness bar against the simulator
/// itself on both tests, and its vertex systems are the hand-derived model's (the same
/// 16 rules; tests/ts_from_vehicle.rs checks them entry by entry).
#[test]
fn ts_on_a_scenarios_vehicle_builds_and_validates_in_the_simulators_names() {
    let out = out_dir("vehicle-build");
    ok(&ridelab(&["ts", "build", VEHICLE, "--out", &out]));
    let m = read_json(&Path::new(&out).join("ts_model.json"));
    assert_eq!(m["rules"].as_array().unwrap().len(), 16);
    let states: Vec<&str> = m["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert!(states.contains(&"front.damper.z") && states.contains(&"rear.damper.i"));
    assert_eq!(
        m["inputs"],
        serde_json::json!(["front.command", "rear.command"])
    );
    let out = out_dir("vehicle-validate");
    ok(&ridelab(&["ts", "validate", VEHICLE, "--out", &out]));
    let v = read_json(&Path::new(&out).join("validation.json"));
    for case in ["bump", "sine"] {
        let per = v[case].as_object().unwrap();
        assert!(per.contains_key("body.heave_acc") && per.contains_key("front.damper.i"));
        for (state, e) in per {
            let rel = e["max_rel_error"].as_f64().unwrap();
            assert!(rel < 1e-6, "{case}/{state}: {rel}");
            assert!(
                e["peak"].as_f64().unwrap() > 0.0,
                "{case}/{state} never moves"
            );
        }
        let csv = std::fs::read_to_string(Path::new(&out).join(format!("validation-{case}.csv")))
            .unwrap();
        let header = csv.lines().next().unwrap();
        assert!(
            header.contains("nonlinear.front.damper.z") && header.contains("ts.front.damper.z")
        );
    }
    let exits = read_json(&Path::new(&out).join("sector_exits.json"));
    assert_eq!(exits["bump"], serde_json::json!([]));
    // Synthesis on this path is refused by name, with no output.
    let out = out_dir("vehicle-synth");
    let o = ridelab(&["ts", "synthesize", VEHICLE, "--out", &out]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("not built yet"), "{e}");
    assert!(!Path::new(&out).exists());
    // Errors are located: an unknown command name in the operating command.
    let out = out_dir("vehicle-bad");
    let o = ridelab(&[
        "ts",
        "validate",
        VEHICLE,
        "--out",
        &out,
        "--set",
        "model.operating_command={ wheel = 1.0 }",
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("model.operating_command") && e.contains("front.command"),
        "{e}"
    );
}
