//! Model predictive control: road preview, several actuators, the prediction with the
//! road as a disturbance, and the horizon limit.

mod common;
use common::*;
use ridelab::design::Design;
use ridelab::scenario::Scenario;

/// The study file at `path` with `key=value` overrides (values in TOML syntax).
fn study(path: &str, set: &[&str]) -> Scenario {
    let set = overrides_kv(set);
    Scenario::from_file(&repo_root().join(path), &set).expect("scenario")
}

fn mpc_model(s: &Scenario) -> ridelab::control::MpcModel {
    match &s.design {
        Some(Design::Mpc(m)) => m.as_ref().clone(),
        _ => panic!("no MPC model"),
    }
}

fn report(r: &[(String, f64)], k: &str) -> f64 {
    r.iter()
        .find(|(n, _)| n == k)
        .map(|(_, v)| *v)
        .unwrap_or(f64::NAN)
}

/// On the bump-and-hole the MPC without preview hits its 10 kN limit at the edges; with
/// the road ahead it lowers body acceleration and travel together and stays well inside
/// the limit (the README's table).
#[test]
fn preview_lowers_acceleration_and_travel_on_the_bump() {
    let rms = ridelab::metrics::summary::rms;
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut got = Vec::new();
    for path in [
        "studies/active-quarter-car/mpc.toml",
        "studies/active-quarter-car/mpc-preview.toml",
    ] {
        let (rec, rep) = study(path, &[]).run_with_report().expect("run");
        assert_eq!(report(&rep, "failures"), 0.0, "{path}");
        let ch = |c: &str| rec.channel(c).expect("channel").to_vec();
        got.push((
            rms(&ch("body.heave_acc")),
            peak(&ch("wheel.travel")),
            peak(&ch("wheel.actuator_force")),
        ));
    }
    let (plain, preview) = (got[0], got[1]);
    assert!(
        plain.2 > 9_999.0,
        "no preview: the limit is reached, {plain:?}"
    );
    assert!(
        preview.0 < 0.7 * plain.0,
        "acceleration {preview:?} vs {plain:?}"
    );
    assert!(preview.1 < plain.1, "travel {preview:?} vs {plain:?}");
    assert!(preview.2 < 6_000.0, "force {preview:?}");
}

/// Φ x0 + Γ U + Ψ W equals stepping x⁺ = A_d x + B_d u + E_d w, for the full car's four
/// inputs and eight road inputs (height and rate under each wheel, the rear wheels a
/// wheelbase behind).
#[test]
fn prediction_with_the_road_matches_the_discrete_model() {
    let s = study(
        "studies/active-full-car/mpc-preview.toml",
        &["control.horizon=6"],
    );
    let m = mpc_model(&s);
    let (nx, nu, nw) = (m.ad.nrows(), m.bd.ncols(), m.ed.ncols());
    assert_eq!((nu, nw), (4, 8));
    let lags: Vec<f64> = m.road_inputs.iter().map(|r| r.lag).collect();
    let wheelbase = lags.iter().fold(0.0f64, |a, b| a.max(*b));
    assert!((wheelbase - 2.2).abs() < 1e-12, "{lags:?}");
    assert_eq!(
        m.road_inputs.iter().filter(|r| r.rate).count(),
        4,
        "a rate per wheel"
    );
    let mut plain = m.clone();
    plain.preview = false;
    let mpc = ridelab::control::Mpc::new(plain, None).expect("mpc");
    let hn = 6;
    let x0: Vec<f64> = (0..nx).map(|i| 0.01 * (i as f64 - 3.0)).collect();
    let u: Vec<f64> = (0..nu * hn).map(|k| 50.0 * (k as f64 - 7.0)).collect();
    let w: Vec<f64> = (0..nw * hn).map(|k| 0.002 * ((k * 7) % 5) as f64).collect();
    let pred = mpc.predict(&x0, &u, &w);
    let mut x = nalgebra::DVector::from_column_slice(&x0);
    for k in 0..hn {
        let uk = nalgebra::DVector::from_column_slice(&u[k * nu..(k + 1) * nu]);
        let wk = nalgebra::DVector::from_column_slice(&w[k * nw..(k + 1) * nw]);
        x = &m.ad * &x + &m.bd * uk + &m.ed * wk;
        for i in 0..nx {
            assert!(
                (pred[nx * k + i] - x[i]).abs() < 1e-9 * (1.0 + x[i].abs()),
                "step {k} state {i}"
            );
        }
    }
    // Preview without a road is refused, naming the key.
    let e = ridelab::control::Mpc::new(m, None).err().expect("refused");
    assert!(e.to_string().contains("control.preview"), "{e}");
}

/// The condensing: ½UᵀHU + (F x0 + F_w W)ᵀU equals J(U) − J(0) evaluated directly by
/// stepping the discrete model and summing the stage costs with the road couplings
/// (module documentation of control/mpc.rs), for the full car's four inputs and eight
/// road inputs.
#[test]
fn condensed_cost_equals_the_stage_sum() {
    let s = study(
        "studies/active-full-car/mpc-preview.toml",
        &["control.horizon=5"],
    );
    let mut m = mpc_model(&s);
    m.preview = false;
    let mpc = ridelab::control::Mpc::new(m.clone(), None).expect("mpc");
    let (nx, nu, nw, hn, ts) = (m.ad.nrows(), m.bd.ncols(), m.ed.ncols(), 5, m.sample_time);
    let x0: Vec<f64> = (0..nx)
        .map(|i| 0.01 * ((i * 5) % 7) as f64 - 0.03)
        .collect();
    let w: Vec<f64> = (0..nw * hn)
        .map(|k| 0.004 * ((k * 3) % 5) as f64 - 0.008)
        .collect();
    let cost = |u: &[f64]| {
        use nalgebra::DVector;
        let mut x = DVector::from_column_slice(&x0);
        let mut j = 0.0;
        for k in 0..hn {
            let uk = DVector::from_column_slice(&u[k * nu..(k + 1) * nu]);
            let wk = DVector::from_column_slice(&w[k * nw..(k + 1) * nw]);
            j += ts
                * ((x.transpose() * &m.q * &x)[0]
                    + 2.0 * (x.transpose() * &m.n * &uk)[0]
                    + (uk.transpose() * &m.r * &uk)[0]
                    + 2.0 * (x.transpose() * &m.sx * &wk)[0]
                    + 2.0 * (uk.transpose() * &m.su * &wk)[0]);
            x = &m.ad * &x + &m.bd * &uk + &m.ed * &wk;
        }
        j + (x.transpose() * &m.p * &x)[0]
    };
    let zero = vec![0.0; nu * hn];
    for seed in 0..4 {
        let u: Vec<f64> = (0..nu * hn)
            .map(|k| 300.0 * (((k + seed * 7) * 13) % 11) as f64 - 1500.0)
            .collect();
        let direct = cost(&u) - cost(&zero);
        let model = mpc.condensed_cost(&x0, &w, &u);
        assert!(
            (direct - model).abs() <= 1e-8 * direct.abs().max(1.0),
            "{seed}: direct {direct} vs condensed {model}"
        );
    }
}

/// A horizon whose condensed matrices would be too large for the model is refused.
#[test]
fn a_horizon_too_long_for_the_full_car_is_refused() {
    let path = repo_root().join("studies/active-full-car/mpc.toml");
    let set = vec![("control.horizon".to_string(), toml::Value::Integer(300))];
    let e = Scenario::from_file(&path, &set)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("control.horizon") && e.contains("at most 142"),
        "{e}"
    );
}

/// One QP drives the full car's four actuators: every force inside its limit, every
/// solve converged, and the MPC (like the LQR it is built on) lowers travel against
/// passive on the random road.
#[test]
fn full_car_mpc_drives_four_actuators() {
    let set = ["simulation.duration=2.0"];
    let (rec, rep) = study("studies/active-full-car/mpc.toml", &set)
        .run_with_report()
        .expect("run");
    assert_eq!(report(&rep, "failures"), 0.0);
    assert_eq!(report(&rep, "solves"), 401.0);
    let passive = study(
        "studies/active-full-car/mpc.toml",
        &["simulation.duration=2.0", "control={type=\"passive\"}"],
    )
    .run()
    .expect("passive");
    for c in ["fl", "fr", "rl", "rr"] {
        let f = rec.channel(&format!("{c}.actuator_force")).expect("force");
        assert!(f.iter().all(|v| v.abs() <= 10_000.0 + 1e-9), "{c}");
        assert!(f.iter().any(|v| v.abs() > 100.0), "{c} is driven");
        let travel = |r: &ridelab::sim::Recording| {
            ridelab::metrics::summary::rms(r.channel(&format!("{c}.travel")).expect("travel"))
        };
        assert!(travel(&rec) < 0.8 * travel(&passive), "{c}");
    }
}

/// A horizon beyond the limit is refused before anything is allocated, naming the key.
#[test]
fn a_huge_horizon_is_refused() {
    let text = std::fs::read_to_string(repo_root().join("studies/active-quarter-car/mpc.toml"))
        .expect("file")
        .replace("horizon = 20", "horizon = 100000");
    let e = scenario_err(&text).to_string();
    assert!(e.contains("control.horizon") && e.contains("400"), "{e}");
}
