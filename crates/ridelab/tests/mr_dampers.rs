//! MR damper models against independent SciPy Radau solutions (tests/fixtures/mr/), and
//! their passivity.

mod common;
use common::fixture;
use ridelab::analysis::{characterize, SineTest};
use ridelab::element::DamperElement;
use ridelab::scenario::schema::DamperSpec;
use ridelab::scenario::{build, deserialize_located, expand_damper_table, parse_text};
use ridelab::sim::{Dopri5Settings, Method};
use std::sync::Arc;

fn damper(table: &str) -> Arc<dyn DamperElement> {
    let mut v = parse_text(table).expect("toml");
    expand_damper_table(&mut v, "damper").expect("preset");
    let spec: DamperSpec = deserialize_located(v).unwrap_or_else(|e| panic!("{e}"));
    build::damper(&spec, "damper").unwrap_or_else(|e| panic!("{e}"))
}

const TIGHT: Method = Method::Dopri5(Dopri5Settings {
    rtol: 1e-10,
    atol: 1e-13,
    max_step: 1e-3,
});

/// Compares every sample and the last-cycle peak force and loop area.
fn check(case: &str, d: &dyn DamperElement, sample_tol: f64) {
    check_with(case, d, sample_tol, TIGHT, 1e-5, 1e-4)
}

fn check_with(
    case: &str,
    d: &dyn DamperElement,
    sample_tol: f64,
    method: Method,
    peak_tol: f64,
    area_tol: f64,
) {
    let j: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixture(&format!("mr/{case}.json"))).expect("fixture"),
    )
    .expect("json");
    let c = j.as_object().expect("obj").values().next().expect("case");
    let test = SineTest {
        frequency: c["frequency_hz"].as_f64().expect("f"),
        amplitude: c["amplitude_m"].as_f64().expect("X"),
        cycles: c["cycles"].as_f64().expect("cycles"),
        sample_rate: c["sample_rate_hz"].as_f64().expect("rate"),
    };
    let runs = c["runs"].as_array().expect("runs");
    let commands: Vec<f64> = runs
        .iter()
        .map(|r| r["command"].as_f64().expect("cmd"))
        .collect();
    let loops = characterize(d, &test, &commands, method).expect("characterize");
    for (l, r) in loops.iter().zip(runs) {
        let f: Vec<f64> = r["force"]
            .as_array()
            .expect("force")
            .iter()
            .map(|v| v.as_f64().expect("num"))
            .collect();
        let t: Vec<f64> = r["t"]
            .as_array()
            .expect("t")
            .iter()
            .map(|v| v.as_f64().expect("num"))
            .collect();
        // Fixtures may store every sample or every 2nd: match by time.
        let stride = ((t[1] - t[0]) * test.sample_rate).round() as usize;
        assert_eq!(l.t.len(), (f.len() - 1) * stride + 1, "{case}: samples");
        let peak = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let e = f
            .iter()
            .enumerate()
            .fold(0.0f64, |m, (k, v)| m.max((l.force[k * stride] - v).abs()))
            / peak;
        assert!(
            e < sample_tol,
            "{case} at {}: max force error {e:e} of peak",
            l.command
        );
        let lc = &r["last_cycle"];
        let (p, a) = (
            lc["peak_force"].as_f64().expect("peak"),
            lc["loop_area"].as_f64().expect("area"),
        );
        assert!(
            (l.peak_force - p).abs() < 1e-2 * p,
            "{case}: peak {} vs {p}",
            l.peak_force
        );
        assert!(
            (l.loop_area - a).abs() < 1e-2 * a,
            "{case}: loop area {} vs {a}",
            l.loop_area
        );
        // Much tighter than the 1 % bar, to catch small model errors.
        assert!(
            (l.peak_force - p).abs() < peak_tol * p && (l.loop_area - a).abs() < area_tol * a,
            "{case}: {} {} vs {p} {a}",
            l.peak_force,
            l.loop_area
        );
    }
}

#[test]
fn spencer1997_loops_match_scipy_radau() {
    check(
        "spencer1997",
        damper("preset = \"spencer1997\"").as_ref(),
        1e-6,
    );
}

/// The linearly implicit ROS34PW2 on the stiff Spencer model, against the same fixture.
#[test]
fn spencer1997_loops_by_rosenbrock_match_scipy_radau() {
    let m = Method::Rosenbrock(Dopri5Settings {
        rtol: 1e-9,
        atol: 1e-12,
        max_step: 1e-3,
    });
    check_with(
        "spencer1997",
        damper("preset = \"spencer1997\"").as_ref(),
        1e-5,
        m,
        1e-5,
        1e-4,
    );
}

#[test]
fn study001_loops_match_scipy_radau() {
    check("study001", damper("preset = \"study001\"").as_ref(), 1e-6);
}

const BOUC_WEN: &str = "type = \"mr-bouc-wen\"\ncommand_unit = \"A\"\ncommand_min = 0.0\ncommand_max = 2.0\neta = 100.0\nc = { a = 800.0, b = 1800.0 }\nk = { a = 300.0, b = 600.0 }\nalpha = { a = 8000.0, b = 40000.0 }\ngamma = 3.0e5\nbeta = 3.0e5\ndelta = 60.0\nn = 2.0\n";
const BINGHAM: &str = "type = \"mr-bingham\"\ncommand_unit = \"A\"\ncommand_min = 0.0\ncommand_max = 2.0\neta = 100.0\nfc = { a = 50.0, b = 900.0 }\nc0 = { a = 800.0, b = 200.0 }\nf0 = 0.0\nv_smooth = 0.01\n";

#[test]
fn bouc_wen_loops_match_scipy_radau() {
    check("boucwen_substitute", damper(BOUC_WEN).as_ref(), 1e-6);
}

#[test]
fn bingham_loops_match_scipy() {
    check("bingham_substitute", damper(BINGHAM).as_ref(), 1e-9);
}

/// Dissipativity: every model dissipates energy over a cycle (positive loop area) at
/// every command level and stroke; the Bingham model is also instantaneously passive
/// (F·ẋ ≥ 0) with f₀ = 0. (Bouc-Wen models store energy in z and k terms, so only the
/// cycle integral is sign-definite.)
#[test]
fn every_mr_model_dissipates_over_a_cycle() {
    for (name, d) in [
        ("spencer1997", damper("preset = \"spencer1997\"")),
        ("study001", damper("preset = \"study001\"")),
        ("bouc-wen", damper(BOUC_WEN)),
        ("bingham", damper(BINGHAM)),
    ] {
        let (lo, hi) = (0.0, if name == "spencer1997" { 2.25 } else { 2.0 });
        for (f, x) in [(0.5, 0.05), (2.0, 0.01), (8.0, 0.003)] {
            let test = SineTest {
                frequency: f,
                amplitude: x,
                cycles: 2.0,
                sample_rate: 400.0 * f,
            };
            let loops =
                characterize(d.as_ref(), &test, &[lo, 0.5 * (lo + hi), hi], TIGHT).expect("run");
            for l in &loops {
                assert!(
                    l.loop_area > 0.0,
                    "{name} at {f} Hz, {x} m, command {}: {} J",
                    l.command,
                    l.loop_area
                );
                if name == "bingham" {
                    assert!(l.force.iter().zip(&l.velocity).all(|(f, v)| f * v >= 0.0));
                }
            }
            // More command, more dissipation (the MR effect).
            assert!(
                loops[2].loop_area > loops[0].loop_area,
                "{name}: command raises dissipation"
            );
        }
    }
}

#[test]
fn coil_lag_reaches_the_command_with_its_time_constant() {
    // From rest at 0 V, a step to 2.25 V: u(t) = 2.25 (1 − e^{−ηt}), η = 190 s⁻¹.
    let d = damper("preset = \"spencer1997\"");
    let s = ridelab::element::ElementInput {
        travel: 0.0,
        travel_vel: 0.0,
        command: 2.25,
    };
    let x = d.initial_states();
    let mut r = vec![0.0; x.len()];
    d.state_rates(&s, &x, &mut r);
    let k = d.coil_state().expect("coil");
    assert!((r[k] - 190.0 * 2.25).abs() < 1e-9);
    // Commands outside the range are clamped by the driver.
    let s = ridelab::element::ElementInput { command: 10.0, ..s };
    d.state_rates(&s, &x, &mut r);
    assert!((r[k] - 190.0 * 2.25).abs() < 1e-9);
}

#[test]
fn invalid_damper_tables_are_located() {
    let err = |t: &str| {
        let mut v = parse_text(t).expect("toml");
        if let Err(e) = expand_damper_table(&mut v, "damper") {
            return e.to_string();
        }
        match deserialize_located::<DamperSpec>(v) {
            Err(e) => e.to_string(),
            Ok(spec) => match build::damper(&spec, "damper") {
                Err(e) => e.to_string(),
                Ok(_) => panic!("accepted: {t}"),
            },
        }
    };
    assert!(err("preset = \"nope\"")
        .contains("damper.preset: unknown damper preset `nope`; allowed: spencer1997, study001"));
    assert!(err("preset = \"spencer1997\"\ncommand_max = -1.0")
        .contains("damper.command_max: must be greater than command_min"));
    assert!(err("preset = \"spencer1997\"\ncommand_unit = \"mA\"")
        .contains("damper.command_unit: unknown unit `mA`; allowed: A, V"));
    assert!(err("preset = \"spencer1997\"\neta = 0.0")
        .contains("damper.eta: must be a finite number > 0"));
    assert!(err("preset = \"spencer1997\"\nc1 = { a = 0.0 }").contains("damper.c1: a + b·u = 0"));
    assert!(
        err("preset = \"spencer1997\"\nn = 0.5").contains("damper.n: must be a finite number >= 1")
    );
    assert!(err(&BINGHAM.replace("v_smooth = 0.01", "v_smooth = 0.0"))
        .contains("damper.v_smooth: must be a finite number > 0"));
    assert!(err(&BOUC_WEN.replace("gamma = 3.0e5\n", "")).contains("missing field `gamma`"));
    // Shape constants outside the range where z stays bounded (issue 9): refused by key,
    // not left to fail as a step-size underflow inside the run.
    for (text, says) in [
        (
            BOUC_WEN.replace("gamma = 3.0e5", "gamma = -1.0e5"),
            "damper.gamma: must be ≥ 0",
        ),
        (
            BOUC_WEN.replace("beta = 3.0e5", "beta = -3.0e5"),
            "damper.beta: gamma + beta must be > 0",
        ),
        (
            BOUC_WEN.replace("delta = 60.0", "delta = -60.0"),
            "damper.delta: must be ≥ 0",
        ),
        (
            "preset = \"spencer1997\"\ngamma = -1.0".to_string(),
            "damper.gamma: must be ≥ 0",
        ),
        (
            "preset = \"spencer1997\"\na = -301.0".to_string(),
            "damper.a: must be ≥ 0",
        ),
    ] {
        let e = err(&text);
        assert!(e.contains(says), "{e}");
    }
}

/// The boundedness the shape check guards: with γ ≥ 0, γ + β > 0 and δ ≥ 0 the
/// hysteretic state of a Bouc-Wen damper stays within its saturation |z|ⁿ ≤ δ/(γ + β) over
/// many reversals of a large stroke (the derivation at `element::params::bouc_wen_shape`);
/// γ < 0 is refused when the damper is built.
#[test]
fn the_bouc_wen_state_stays_within_its_saturation_where_the_shape_is_admitted() {
    use ridelab::element::{DamperElement, ElementInput};
    let el = |gamma: f64, beta: f64| {
        let t = BOUC_WEN
            .replace("gamma = 3.0e5", &format!("gamma = {gamma:?}"))
            .replace("beta = 3.0e5", &format!("beta = {beta:?}"));
        let spec: ridelab::scenario::schema::DamperSpec = toml::from_str(&t).expect("damper spec");
        ridelab::scenario::build::damper(&spec, "damper")
    };
    // Explicit Euler on ż with ẋ = ω A cos ωt: 0.05 m at 2 Hz, 4 cycles, fine steps.
    let peak = |d: &dyn DamperElement| {
        let (mut z, mut peak, dt, w, a) = (
            vec![0.0, 0.0],
            0.0f64,
            1e-6,
            4.0 * std::f64::consts::PI,
            0.05,
        );
        let mut dz = vec![0.0; 2];
        for k in 0..2_000_000 {
            let t = k as f64 * dt;
            let inp = ElementInput {
                travel: a * (w * t).sin(),
                travel_vel: a * w * (w * t).cos(),
                command: 0.0,
            };
            d.state_rates(&inp, &z, &mut dz);
            z[0] += dt * dz[0];
            peak = peak.max(z[0].abs());
            if !z[0].is_finite() || peak > 1.0 {
                return f64::INFINITY;
            }
        }
        peak
    };
    let saturation = (60.0f64 / (3.0e5 + 3.0e5)).sqrt();
    let ok = el(3.0e5, 3.0e5).expect("admitted");
    assert!(
        peak(ok.as_ref()) <= saturation * 1.001,
        "{} vs {saturation}",
        peak(ok.as_ref())
    );
    assert!(el(-1.0e5, 3.0e5).is_err());
}
