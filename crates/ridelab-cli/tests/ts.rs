//! `ridelab ts build | validate | synthesize` end to end on studies/halfcar-mr-ts/model.toml
//! (the T-S model of the scenario halfcar.toml's vehicle, docs/outputs.md): files and
//! names (the simulator's), the exactness bar of issue 4 (1e-6 of each state's peak)
//! against the simulator itself, the paper variant reported separately, located errors
//! for bad models, and (with the `lmi` feature) the synthesised controller re-checked
//! from controller.json alone.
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
    // The simulator's names: its states (the coil state is the absolute current) and
    // commands.
    let states: Vec<&str> = v["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert!(states.contains(&"front.damper.z") && states.contains(&"rear.damper.i"));
    assert_eq!(
        v["inputs"],
        serde_json::json!(["front.command", "rear.command"])
    );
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
        assert!(header.contains(",ts.front.damper.i,"), "{header}");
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
    // Written to a temporary directory, so the scenario is named by its full path.
    let scenario = root().join("studies/halfcar-mr-ts/halfcar.toml");
    // A 1 s validation: the errors come after the envelope runs, and need no more.
    let text = std::fs::read_to_string(root().join(MODEL))
        .unwrap()
        .replace(
            "scenario = \"halfcar.toml\"",
            &format!("scenario = {:?}", scenario.display().to_string()),
        )
        .replace("duration = 5.0", "duration = 1.0");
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
            text.replace("type = \"vehicle\"", "type = \"quarter-mr\""),
            "model.type: unknown model `quarter-mr`; allowed: vehicle, affine",
        ),
        (
            text.replace("margin = 0.25", "margin = -0.5"),
            "bounds.margin: must be finite and ≥ 0",
        ),
        (
            text.replace(
                "operating_command = 0.965",
                "operating_command = { wheel = 1.0 }",
            ),
            "model.operating_command.\"wheel\": unknown command; allowed: front.command",
        ),
        (
            text.replace("length = 0.22", "length = -0.22"),
            "road.profile.length",
        ),
        (
            text.replace("name = \"sine\"", "name = \"bump-paper\""),
            "tests[1].name: `bump-paper` is reserved",
        ),
        // Issue 9, item 8: every section is checked when the file is read, so `ts validate`
        // (which does not synthesise) refuses a NaN in [synthesis] as `ts synthesize` does.
        (
            text.replace("decay_rate = 0.0", "decay_rate = nan"),
            "synthesis.decay_rate: must be finite and ≥ 0",
        ),
        (
            text.replace(
                "{ output = \"front.travel\", weight = 10.0 }",
                "{ output = \"front.travel\", weight = inf }",
            ),
            "synthesis.performance[2].weight: must be finite and > 0",
        ),
        (
            text.replace("output_rate = 500.0", "output_rate = 1.0"),
            "validation.output_rate: 1 Hz over validation.duration = 1 s gives about 1 samples; allowed: 10 to 10⁷",
        ),
        (
            text.replace(
                "\"vehicle.corner_defaults.damper.gamma\" = 1.5e5",
                "\"vehicle.corner_defaults.damper.gama\" = 1.5e5",
            ),
            "(paper_variant.set): vehicle.corner_defaults.damper.gama: unknown field `gama`",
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

/// Issue 4's Must-show for synthesis, re-checked from controller.json alone (issue 14:
/// its `design_model` holds the vertex systems on the design sectors): X and K_i satisfy
/// the stated LMIs (each Ψ_ii rebuilt here from the vertex matrices, with the performance
/// rows written out by hand from the state names), every closed-loop vertex has H∞ norm
/// ≤ γ (frequency sweep), the unclipped T-S closed loop attains an attenuation no worse
/// than γ on both inputs, and γ is the 8 879 of the hand-derived model to 0.5 %.
#[cfg(feature = "lmi")]
#[test]
fn ts_synthesize_returns_a_verified_controller() {
    use nalgebra::{Complex, DMatrix};
    let out = out_dir("synth");
    ok(&ridelab(&["ts", "synthesize", MODEL, "--out", &out]));
    let dir = Path::new(&out);
    let c = read_json(&dir.join("controller.json"));
    assert_eq!(c["status"], "feasible");
    assert_eq!(c["problem"], "hinf");
    let gamma = c["gamma"].as_f64().unwrap();
    assert!(
        (gamma / 8879.0 - 1.0).abs() < 0.005,
        "γ = {gamma}, not within 0.5 % of 8 879"
    );
    let mat = |v: &Value| {
        let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
        let (r, k) = (rows.len(), rows[0].len());
        DMatrix::from_row_iterator(r, k, rows.into_iter().flatten())
    };
    let x = mat(&c["X"]);
    let gains: Vec<DMatrix<f64>> = c["gains"].as_array().unwrap().iter().map(mat).collect();
    assert_eq!(gains.len(), 16);
    assert_eq!(gains[0].shape(), (2, 12));
    let dm = &c["design_model"];
    assert_eq!(dm["states"], c["states"]);
    assert_eq!(dm["inputs"], c["inputs"]);
    assert_eq!(dm["premises"], c["premises"]);
    let states: Vec<String> = serde_json::from_value(c["states"].clone()).unwrap();
    let ix = |n: &str| states.iter().position(|s| s == n).unwrap();
    // The design sectors: ε stops at −20 1/s (design_bounds).
    let eps = c["premises"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "front.epsilon")
        .unwrap();
    assert_eq!(eps["max"].as_f64(), Some(-20.0));
    // z = (z̈, θ̈, 10 Δ_f, 10 Δ_r): the acceleration rows of A_i and the travel forms
    // Δ_f = z + aθ − z_uf, Δ_r = z − bθ − z_ur (a = b = 1.1 m).
    let weights: Vec<f64> = c["performance"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["weight"].as_f64().unwrap())
        .collect();
    assert_eq!(weights, [1.0, 1.0, 10.0, 10.0]);
    let (heave, pitch) = (ix("body.heave"), ix("body.pitch"));
    let perf_c = |a: &DMatrix<f64>| {
        let mut cz = DMatrix::zeros(4, 12);
        for k in 0..12 {
            cz[(0, k)] = a[(ix("body.heave_vel"), k)];
            cz[(1, k)] = a[(ix("body.pitch_vel"), k)];
        }
        cz[(2, heave)] = 10.0;
        cz[(2, pitch)] = 10.0 * 1.1;
        cz[(2, ix("front.wheel"))] = -10.0;
        cz[(3, heave)] = 10.0;
        cz[(3, pitch)] = -10.0 * 1.1;
        cz[(3, ix("rear.wheel"))] = -10.0;
        cz
    };
    let lam_x = x.clone().symmetric_eigenvalues().min();
    assert!(lam_x > 0.0, "X must be positive definite: {lam_x:e}");
    let rules = dm["rules"].as_array().unwrap();
    assert_eq!(rules.len(), 16);
    let b0 = mat(&rules[0]["B"]);
    for (i, r) in rules.iter().enumerate() {
        let (ra, rb, re) = (mat(&r["A"]), mat(&r["B"]), mat(&r["E"]));
        // B is the same in every rule, so the diagonal blocks are the whole condition.
        assert_eq!(rb, b0);
        let m = &gains[i] * &x;
        let q = &ra * &x + &rb * &m;
        let cz = perf_c(&ra) * &x; // D_i = row of B = 0 for these outputs
        let mut psi = DMatrix::zeros(18, 18);
        psi.view_mut((0, 0), (12, 12))
            .copy_from(&(&q + q.transpose()));
        psi.view_mut((0, 12), (12, 2)).copy_from(&re);
        psi.view_mut((12, 0), (2, 12)).copy_from(&re.transpose());
        psi.view_mut((0, 14), (12, 4)).copy_from(&cz.transpose());
        psi.view_mut((14, 0), (4, 12)).copy_from(&cz);
        for k in 12..18 {
            psi[(k, k)] = -gamma;
        }
        let top = psi.symmetric_eigenvalues().max();
        assert!(top < 0.0, "Ψ_{i}{i}: largest eigenvalue {top:e}");
        // The closed-loop vertex (A_i + B K_i, E, C_i) has H∞ norm ≤ γ: σ_max over a sweep.
        let acl = &ra + &rb * &gains[i];
        let cc = perf_c(&ra);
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
            let e = re.map(|v| Complex::new(v, 0.0));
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
        // Skyhook sits between the two for comfort.
        assert!(
            acc("skyhook@nonlinear") < acc("passive-on@nonlinear"),
            "{case}"
        );
    }
    let csv = std::fs::read_to_string(dir.join("closed_loop.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "case,controller,plant,rms.body.heave_acc,rms.body.pitch_acc,rms.front.travel,rms.rear.travel,attenuation,clip_fraction,outside_sectors"
    );
    assert_eq!(csv.lines().count(), 1 + 2 * 5);
    // Full precision: every r.m.s. in the CSV is closed_loop.json's number, bit for bit.
    for line in csv.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let key = format!("{}@{}", cells[1], cells[2]);
        let json_v = cl[cells[0]][&key]["rms.body.heave_acc"].as_f64().unwrap();
        assert_eq!(cells[3].parse::<f64>().unwrap(), json_v, "{line}");
    }
    // The report shows each test's closed loops.
    let report = std::fs::read_to_string(dir.join("report.html")).unwrap();
    for case in cl.as_object().unwrap().keys().filter(|k| *k != "gamma") {
        for ext in ["svg", "png"] {
            let p = dir.join(format!("plots/closed-loop-{case}.{ext}"));
            assert!(p.exists(), "{}", p.display());
        }
        assert!(report.contains(&format!("Case {case}")), "{case}");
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
