//! LQR design against SciPy's solve_continuous_are (tests/fixtures/lqr/).

mod common;
use common::*;
use nalgebra::DMatrix;
use ridelab::sim::Plant;

fn mat(v: &serde_json::Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v
        .as_array()
        .expect("rows")
        .iter()
        .map(|r| {
            r.as_array()
                .expect("row")
                .iter()
                .map(|x| x.as_f64().expect("num"))
                .collect()
        })
        .collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn quarter_car_lqr_matches_scipy() {
    let j: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("lqr/quarter_lqr.json")).expect("fixture"),
    )
    .expect("json");
    let s = ridelab::scenario::Scenario::from_file(
        &repo_root().join("studies/active-quarter-car/lqr.toml"),
        &[],
    )
    .expect("scenario");
    let w = s
        .spec
        .design
        .as_ref()
        .and_then(|d| d.lqr.as_ref())
        .expect("weights");
    let d = ridelab::scenario::lqr_design(&s.model, w).expect("design");
    assert_eq!(
        d.states,
        [
            "body.heave",
            "wheel.wheel",
            "body.heave_vel",
            "wheel.wheel_vel"
        ]
    );
    for (name, ours) in [
        ("A", &d.a),
        ("B", &d.b),
        ("Q", &d.q),
        ("R", &d.r),
        ("N", &d.n),
    ] {
        let e = rel(ours, &mat(&j[name]));
        assert!(e < 1e-9, "{name}: {e:e}");
    }
    let (ek, ep) = (
        rel(&d.solution.k, &mat(&j["K"])),
        rel(&d.solution.p, &mat(&j["P"])),
    );
    assert!(ek < 1e-8 && ep < 1e-8, "K {ek:e}, P {ep:e}");
    assert!(
        d.solution.residual < 1e-12,
        "residual {:e}",
        d.solution.residual
    );
    assert!(d
        .solution
        .closed_loop_eigenvalues
        .iter()
        .all(|l| l.re < 0.0));
}

/// An output weight keyed by a channel name (it holds a dot) is addressable by a quoted
/// key in a parameter path: raising the travel weight raises Q and changes the gain, and
/// the unquoted path is a different (nested) key that the weights table refuses.
#[test]
fn lqr_output_weights_are_addressable_by_quoted_path() {
    let file = repo_root().join("studies/active-quarter-car/lqr.toml");
    let base = ridelab::scenario::Scenario::from_file(&file, &[]).expect("scenario");
    let heavy = ridelab::scenario::Scenario::from_file(
        &file,
        &[(
            "design.lqr.outputs.\"wheel.travel\"".to_string(),
            toml::Value::Float(1.0e7),
        )],
    )
    .expect("quoted path");
    let lqr = |s: &ridelab::scenario::Scenario| {
        s.design
            .as_ref()
            .and_then(|d| d.lqr())
            .expect("LQR")
            .clone()
    };
    let (b, h) = (lqr(&base), lqr(&heavy));
    assert!(
        h.q.norm() > 10.0 * b.q.norm(),
        "{} vs {}",
        h.q.norm(),
        b.q.norm()
    );
    assert!(rel(&h.solution.k, &b.solution.k) > 1e-3);
    let dotted = ridelab::scenario::Scenario::from_file(
        &file,
        &[(
            "design.lqr.outputs.wheel.travel".to_string(),
            toml::Value::Float(1.0e7),
        )],
    );
    assert!(
        dotted.is_err(),
        "an unquoted path names a nested table, not the channel"
    );
}

#[test]
fn lqr_controller_runs_and_beats_passive_on_body_motion() {
    let active = ridelab::scenario::Scenario::from_file(
        &repo_root().join("studies/active-quarter-car/lqr.toml"),
        &[],
    )
    .expect("scenario");
    let rec = active.run().expect("run");
    let passive = scenario(&format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[road]\nspeed = 30.0\nprofile = {}\n[simulation]\nduration = 4.0\noutput_rate = 1000.0\n",
        bump_hole_a(3.0)
    ))
    .run()
    .expect("passive");
    let rms = |r: &ridelab::sim::Recording, c: &str| {
        ridelab::metrics::summary::rms(r.channel(c).expect("channel"))
    };
    assert!(rms(&rec, "body.heave") < 0.6 * rms(&passive, "body.heave"));
    assert!(rms(&rec, "body.heave_acc") < rms(&passive, "body.heave_acc"));
    let f = rec.channel("wheel.actuator_force").expect("force");
    assert!(f.iter().all(|v| v.abs() <= 10000.0), "saturation respected");
}

#[test]
fn bad_lqr_weights_are_located() {
    let base = std::fs::read_to_string(repo_root().join("studies/active-quarter-car/lqr.toml"))
        .expect("file");
    let err = |from: &str, to: &str| scenario_err(&base.replace(from, to)).to_string();
    assert!(err("\"wheel.travel\" = 1.0e4", "\"wheel.travel\" = -1.0")
        .contains("design.lqr.outputs.wheel.travel: must be a finite number >= 0"));
    assert!(err("\"wheel.travel\" = 1.0e4", "\"wheel.speed\" = 1.0")
        .contains("design.lqr.outputs.wheel.speed: unknown output channel"));
    // No input weight and no output that depends on the force: R is singular.
    assert!(err("outputs = { \"body.heave_acc\" = 1.0, \"wheel.travel\" = 1.0e4, \"wheel.tire_force\" = 1.0e-6 }\ninput_weight = 1.0e-6", "outputs = { \"wheel.travel\" = 1.0e4 }\ninput_weight = 0.0").contains("design.lqr.input_weight: is 0, and the output weights leave R"));
    // Weights spanning more decades than a Riccati solve can hold: the extreme one is
    // named, with the span.
    let wide = err("\"wheel.travel\" = 1.0e4", "\"wheel.travel\" = 1.0e300");
    assert!(
        wide.contains("design.lqr.outputs.wheel.travel: ")
            && wide.contains("the weights span 1e-6 (design.lqr.input_weight) to 1e300"),
        "{wide}"
    );
    assert!(err("[design.lqr]", "[design.nope]").contains("design"));
    // An actuator-free car cannot take an LQR.
    let no_act = base.replace(
        "[vehicle.corner_defaults]\nactuator = { max_force = 10000.0 }\n",
        "",
    );
    assert!(scenario_err(&no_act)
        .to_string()
        .contains("LQR needs actuators"));
}

fn pid_run(extra: &str) -> ridelab::sim::Recording {
    let base = std::fs::read_to_string(repo_root().join("studies/active-quarter-car/pid.toml"))
        .expect("file");
    scenario(&base.replace("anti_windup = true", extra))
        .run()
        .expect("run")
}

#[test]
fn study002_pid_regulates_the_body_and_respects_saturation() {
    let rec = pid_run("anti_windup = true");
    let passive = scenario(&format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[road]\nspeed = 30.0\nprofile = {}\n[simulation]\nduration = 4.0\noutput_rate = 1000.0\n",
        bump_hole_a(3.0)
    ))
    .run()
    .expect("passive");
    let rms = |r: &ridelab::sim::Recording, c: &str| {
        ridelab::metrics::summary::rms(r.channel(c).expect("channel"))
    };
    assert!(
        rms(&rec, "body.heave") < rms(&passive, "body.heave"),
        "PID lowers the body displacement error"
    );
    let f = rec.channel("wheel.actuator_force").expect("force");
    assert!(f.iter().all(|v| v.abs() <= 10000.0 + 1e-9));
}

/// Anti-windup: with a small force limit the integrator of the plain PID winds up and
/// the body overshoots after the disturbance; conditional integration recovers faster.
#[test]
fn pid_anti_windup_limits_the_overshoot() {
    let small = |aw: &str| {
        let base = std::fs::read_to_string(repo_root().join("studies/active-quarter-car/pid.toml"))
            .expect("file");
        let text = base.replace("anti_windup = true", aw).replace(
            "max_force = 10000.0       # N, the study's saturation",
            "max_force = 1500.0",
        );
        scenario(&text).run().expect("run")
    };
    let with = small("anti_windup = true");
    let without = small("anti_windup = false");
    let late = |r: &ridelab::sim::Recording| {
        let z = r.channel("body.heave").expect("heave");
        ridelab::metrics::summary::rms(&z[1500..])
    };
    assert!(
        late(&with) < late(&without),
        "after the bump-and-hole: {} (anti-windup) vs {} (none)",
        late(&with),
        late(&without)
    );
}

#[test]
fn bad_pid_input_is_located() {
    let base = std::fs::read_to_string(repo_root().join("studies/active-quarter-car/pid.toml"))
        .expect("file");
    assert!(
        scenario_err(&base.replace("measured = \"body.heave\"", "measured = \"body.height\""))
            .to_string()
            .contains("control.measured: unknown channel `body.height`")
    );
    assert!(scenario_err(&base.replace("kd = 5332.03", "kd = -1.0"))
        .to_string()
        .contains("control.kd: must be a finite number >= 0"));
    assert!(
        scenario_err(&base.replace("derivative_filter = 628.3", "derivative_filter = 0.0"))
            .to_string()
            .contains("control.derivative_filter")
    );
}

#[test]
fn actuator_lag_follows_its_first_order_response_and_records_energy() {
    // 5 Hz force loop: τ = 1/(2π·5) s. A 1000 N step command at t = 0.1 s.
    let s = scenario("schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[vehicle.corner_defaults]\nactuator = { max_force = 5000.0, bandwidth = 5.0 }\n[road]\nspeed = 20.0\n[control]\ntype = \"open-loop\"\nsample_time = 0.001\ncommands = { wheel = { t = [0.0999, 0.1], value = [0.0, 1000.0] } }\n[simulation]\nduration = 0.5\noutput_rate = 1000.0\nrtol = 1e-10\natol = 1e-12\n");
    assert!(s
        .model
        .state_names()
        .iter()
        .any(|n| n == "wheel.actuator.force"));
    let rec = s.run().expect("run");
    let f = rec.channel("wheel.actuator_force").expect("force");
    let tau = 1.0 / (2.0 * std::f64::consts::PI * 5.0);
    for k in [150usize, 200, 300, 450] {
        let t = rec.t[k];
        let want = 1000.0 * (1.0 - (-(t - 0.1) / tau).exp());
        assert!(
            (f[k] - want).abs() < 1e-6 * 1000.0,
            "t = {t}: {} vs {want}",
            f[k]
        );
    }
    assert!(f[50] == 0.0);
    // The energy metric integrates the recorded power.
    let loads: Vec<(String, f64)> = vec![("wheel".into(), s.model.static_tire_loads()[0])];
    let m = ridelab::metrics::summary::summarize(&rec, &loads).expect("metrics");
    let p = rec.channel("wheel.actuator_power").expect("power");
    let e: f64 = p.windows(2).map(|w| 0.5 * (w[0] + w[1]) * 0.001).sum();
    assert!((m["wheel.actuator_power.energy"] - e).abs() < 1e-12 && e != 0.0);
}

fn active_case(file: &str, road: &str) -> ridelab::sim::Recording {
    let dir = repo_root().join("studies/active-quarter-car");
    let tree = ridelab::scenario::read_tree(&dir.join(file)).expect("file");
    let mut set: Vec<(String, toml::Value)> = Vec::new();
    match road {
        "sine" => set.push((
            "road.profile".into(),
            ridelab::scenario::parse_text(
                "type = \"sine\"\nstart = 3.0\namplitude = 0.05\nwavelength = 20.0",
            )
            .expect("toml"),
        )),
        "random" => {
            set.push((
                "road.profile".into(),
                ridelab::scenario::parse_text(
                    "type = \"iso8608\"\nclass = \"D\"\nn_min = 0.011\nn_max = 2.83",
                )
                .expect("toml"),
            ));
            set.push(("seed".into(), toml::Value::Integer(2026)));
            set.push(("simulation.duration".into(), toml::Value::Float(10.0)));
        }
        _ => {}
    }
    ridelab::scenario::Scenario::from_tree(tree, &dir, file, &set, 0)
        .expect("scenario")
        .run()
        .expect("run")
}

/// Issue 5's claim: the trained network beats the study's PID on r.m.s. body
/// displacement on all three roads, stays stable and within the actuator's limit.
#[test]
fn trained_nn_beats_the_study_pid_on_every_road() {
    for road in ["bump-hole", "sine", "random"] {
        let nn = active_case("nn.toml", road);
        let pid = active_case("pid.toml", road);
        let rms = |r: &ridelab::sim::Recording| {
            ridelab::metrics::summary::rms(r.channel("body.heave").expect("z"))
        };
        assert!(
            rms(&nn) < rms(&pid),
            "{road}: NN {} vs PID {}",
            rms(&nn),
            rms(&pid)
        );
        assert!(nn
            .channel("wheel.actuator_force")
            .expect("f")
            .iter()
            .all(|f| f.abs() <= 10000.0));
    }
}

/// The shipped network is centred: on a flat road (the car at rest) it commands exactly
/// 0 N at every sample; the same weights without centring push the body at t = 0.
#[test]
fn trained_nn_applies_no_force_at_rest() {
    let path = repo_root().join("studies/active-quarter-car/nn.toml");
    let flat = [(
        "road.profile".to_string(),
        toml::Value::Table({
            let mut t = toml::Table::new();
            t.insert("type".into(), "flat".into());
            t
        }),
    )];
    let s = ridelab::scenario::Scenario::from_file(&path, &flat).expect("nn");
    let rec = s.run().expect("run");
    let f = rec.channel("wheel.actuator_force").expect("force");
    assert!(f.iter().all(|v| *v == 0.0), "force at rest {:?}", &f[..3]);
    let text =
        std::fs::read_to_string(repo_root().join("studies/active-quarter-car/nn-weights.json"))
            .expect("weights");
    let mut spec: ridelab::control::MlpSpec = serde_json::from_str(&text).expect("spec");
    assert!(spec.centred);
    spec.centred = false;
    let raw = spec.output_scale * spec.forward(&[0.0; 5], &mut Vec::new(), &mut Vec::new());
    assert!(raw.abs() > 1.0, "the biases alone give {raw} N at rest");
}

/// Out of sample (compare-unseen-*.toml): on a class C road at 20 m/s and on a 3.75 Hz
/// sine, neither used in training, the network still holds the body displacement closer
/// to zero than the study's PID and than passive (the README's table).
#[test]
fn trained_nn_beats_the_pid_out_of_sample() {
    for (road, set) in [
        (
            "class C, 20 m/s",
            vec![
                (
                    "road.profile",
                    "{ type = \"iso8608\", class = \"C\", n_min = 0.011, n_max = 2.83 }",
                ),
                ("road.speed", "20.0"),
                ("seed", "11"),
                ("simulation.duration", "10.0"),
            ],
        ),
        (
            "3.75 Hz sine",
            vec![(
                "road.profile",
                "{ type = \"sine\", start = 3.0, amplitude = 0.02, wavelength = 8.0 }",
            )],
        ),
    ] {
        let set = overrides(set.iter().copied());
        let run = |file: &str, extra: &[(String, toml::Value)]| {
            let mut o = set.clone();
            o.extend_from_slice(extra);
            ridelab::scenario::Scenario::from_file(
                &repo_root().join("studies/active-quarter-car").join(file),
                &o,
            )
            .expect("scenario")
            .run()
            .expect("run")
        };
        let rms = |r: &ridelab::sim::Recording| {
            ridelab::metrics::summary::rms(r.channel("body.heave").expect("z"))
        };
        let passive_control = {
            let mut t = toml::Table::new();
            t.insert("type".into(), "passive".into());
            vec![("control".to_string(), toml::Value::Table(t))]
        };
        let (nn, pid, passive) = (
            rms(&run("nn.toml", &[])),
            rms(&run("pid.toml", &[])),
            rms(&run("pid.toml", &passive_control)),
        );
        assert!(
            nn < 0.5 * pid && nn < 0.3 * passive,
            "{road}: NN {nn}, PID {pid}, passive {passive}"
        );
    }
}

#[test]
fn bad_nn_weights_are_located() {
    let dir = std::env::temp_dir().join(format!("ridelab-nn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let good =
        std::fs::read_to_string(repo_root().join("studies/active-quarter-car/nn-weights.json"))
            .expect("weights");
    let scen = |weights: &str| {
        std::fs::write(dir.join("w.json"), weights).expect("write");
        format!(
            "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[vehicle.corner_defaults]\nactuator = {{ max_force = 10000.0 }}\n[road]\nspeed = 30.0\n[control]\ntype = \"nn\"\nsample_time = 0.001\nweights = \"{}\"\n[simulation]\nduration = 1.0\n",
            dir.join("w.json").display()
        )
    };
    assert!(
        scenario_err(&scen(&good.replacen("\"tanh\"", "\"relu\"", 1)))
            .to_string()
            .contains("unknown `relu`; allowed: tanh, linear")
    );
    assert!(scenario_err(&scen(&good.replacen(
        "\"body.heave_vel\"",
        "\"body.speed\"",
        1
    )))
    .to_string()
    .contains("the network reads channel `body.speed`"));
    assert!(scenario_err(&scen("{}"))
        .to_string()
        .contains("control.weights"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn zero_order_hold_discretisation_is_exact_for_a_scalar_system() {
    let (ad, bd) = ridelab::control::mpc::c2d(
        &DMatrix::from_element(1, 1, -2.0),
        &DMatrix::from_element(1, 1, 1.0),
        0.1,
    );
    let e = (-0.2f64).exp();
    assert!((ad[(0, 0)] - e).abs() < 1e-14);
    assert!((bd[(0, 0)] - (1.0 - e) / 2.0).abs() < 1e-14);
}

/// MPC on the quarter car (short run): the actuator limit is hard, the travel slack is
/// reported and non-negative, every QP is solved, and the prediction model reproduces
/// the discrete dynamics.
#[test]
fn mpc_respects_its_limits_and_reports_its_slack() {
    let base = std::fs::read_to_string(repo_root().join("studies/active-quarter-car/mpc.toml"))
        .expect("file");
    let text = base
        .replace("duration = 4.0", "duration = 0.6")
        .replace("horizon = 20", "horizon = 10")
        .replace("max_force = 10000.0     # N, hard", "max_force = 3000.0")
        .replace("travel_max = 0.10       # m, soft", "travel_max = 0.05");
    let s = scenario(&text);
    let (rec, report) = s.run_with_report().expect("run");
    let f = rec.channel("wheel.actuator_force").expect("force");
    assert!(f.iter().all(|v| v.abs() <= 3000.0 + 1e-9), "hard limit");
    assert!(
        f.iter().any(|v| v.abs() > 2999.0),
        "the limit is reached on this road"
    );
    let get = |k: &str| {
        report
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| *v)
            .unwrap_or(f64::NAN)
    };
    assert_eq!(get("failures"), 0.0);
    assert!(get("solves") >= 120.0);
    assert!(get("max_travel_slack_m") >= 0.0);
    assert!(get("mean_solve_time_s") > 0.0);
    // Φ x0 + Γ U against stepping x⁺ = A_d x + B_d u.
    let m = match &s.design {
        Some(ridelab::design::Design::Mpc(m)) => m.as_ref().clone(),
        _ => panic!("no MPC model"),
    };
    let mpc = ridelab::control::Mpc::new(m.clone(), None).expect("mpc");
    let x0 = [0.01, -0.002, 0.1, 0.3];
    let u: Vec<f64> = (0..10).map(|k| 100.0 * k as f64).collect();
    let pred = mpc.predict(&x0, &u, &[]);
    let mut x = nalgebra::DVector::from_column_slice(&x0);
    for k in 0..10 {
        x = &m.ad * &x + &m.bd * u[k];
        for i in 0..4 {
            assert!((pred[4 * k + i] - x[i]).abs() < 1e-9 * (1.0 + x[i].abs()));
        }
    }
}

/// LQG with a good filter is close to the full-state LQR it is built on, stays stable with
/// noisy measurements, and its estimate tracks the true state.
#[test]
fn lqg_approaches_the_lqr_and_tracks_the_state() {
    let lqg = ridelab::scenario::Scenario::from_file(
        &repo_root().join("studies/active-quarter-car/lqg.toml"),
        &[],
    )
    .expect("lqg");
    let (rec, report) = lqg.run_with_report().expect("run");
    let lqr = ridelab::scenario::Scenario::from_file(
        &repo_root().join("studies/active-quarter-car/lqr.toml"),
        &[],
    )
    .expect("lqr")
    .run()
    .expect("run");
    let rms = |r: &ridelab::sim::Recording, c: &str| {
        ridelab::metrics::summary::rms(r.channel(c).expect("channel"))
    };
    for c in ["body.heave", "body.heave_acc", "wheel.travel"] {
        let (a, b) = (rms(&rec, c), rms(&lqr, c));
        assert!((a - b).abs() < 0.1 * b, "{c}: LQG {a} vs LQR {b}");
    }
    let err = report
        .iter()
        .find(|(k, _)| k == "max_estimation_error")
        .map(|(_, v)| *v)
        .expect("reported");
    assert!(err.is_finite() && err < 1.0, "estimation error {err}");
    // Deterministic: the measurement noise is seeded.
    let again = lqg.run().expect("again");
    assert_eq!(
        again.channel("wheel.actuator_force"),
        rec.channel("wheel.actuator_force")
    );
}

#[test]
fn bad_lqg_input_is_located() {
    let base = std::fs::read_to_string(repo_root().join("studies/active-quarter-car/lqg.toml"))
        .expect("file");
    assert!(
        scenario_err(&base.replace("\"wheel.travel\" = 0.001", "\"wheel.speed\" = 0.001"))
            .to_string()
            .contains("design.lqg.measured.wheel.speed: unknown measured channel")
    );
    assert!(
        scenario_err(&base.replace("road_noise = 1.0e-3", "road_noise = 0.0"))
            .to_string()
            .contains("design.lqg.road_noise")
    );
    assert!(
        scenario_err(&base.replace("\"body.heave_acc\" = 0.05", "\"body.heave_acc\" = -1.0"))
            .to_string()
            .contains("design.lqg.measured.body.heave_acc: must be a finite number > 0")
    );
    // σ = 1e300 overflows the noise intensity σ²·T_s (the filter's estimate became NaN).
    let huge = scenario_err(&base.replace("\"wheel.travel\" = 0.001", "\"wheel.travel\" = 1e300"))
        .to_string();
    assert!(
        huge.contains("design.lqg.measured.wheel.travel: σ = 1e300") && huge.contains("= inf"),
        "{huge}"
    );
    // A road noise 1e309 times the measurement intensities: the filter's Riccati solve
    // fails, and the extreme intensity is named with the span.
    let road = scenario_err(&base.replace("road_noise = 1.0e-3", "road_noise = 1e300")).to_string();
    assert!(
        road.contains("design.lqg.road_noise: Kalman filter:")
            && road.contains(
                "the noise intensities span 1e-9 (design.lqg.measured.wheel.travel) to 1e300"
            ),
        "{road}"
    );
    let no_filter = base
        .replace("[design.lqg]", "[ignored]")
        .replace("measured = {", "# measured = {")
        .replace("road_noise = 1.0e-3", "")
        .replace("seed = 11", "");
    assert!(
        scenario_err(&no_filter).to_string().contains("ignored")
            || scenario_err(&no_filter).to_string().contains("design.lqg")
    );
}

#[test]
fn bad_mpc_input_is_located() {
    let base = std::fs::read_to_string(repo_root().join("studies/active-quarter-car/mpc.toml"))
        .expect("file");
    assert!(scenario_err(&base.replace("horizon = 20", "horizon = 0"))
        .to_string()
        .contains("control.horizon: must be a whole number from 1 to 400"));
    assert!(
        scenario_err(&base.replace("slack_weight = 1.0e8", "slack_weight = -1.0"))
            .to_string()
            .contains("control.slack_weight")
    );
    assert!(
        scenario_err(&base.replace("[design.lqr]", "[design.unused]"))
            .to_string()
            .contains("design")
    );
}
