//! Abrupt road edges (issue 9, item 3): `edge = 0` bumps and holes and `rise_length = 0`
//! steps used to hang DOPRI5 (5e7 steps in one segment) because the step landing on the
//! edge saw the road after it. The Runner now ends that step one ulp before the edge,
//! applies the tyre damper's impulse and restarts on the far side.
#![allow(clippy::unwrap_used)]

mod common;
use common::scenario;
use ridelab::control::Passive;
use ridelab::sim::{Dopri5Settings, Method, Plant, Runner};

const QUARTER: &str = r#"schema_version = 1
[vehicle]
preset = "study002-quarter"
[road]
speed = 30.0
profile = { type = "bump-hole", start = 3.0, edge = 0.0, height = 0.1, bump_length = 3.0, gap = 6.0, depth = 0.1, hole_length = 3.0 }
[simulation]
duration = 4.0
output_rate = 1000.0
"#;

fn full(text: &str) -> String {
    text.replace("study002-quarter", "study002-full")
}

#[test]
fn abrupt_edges_run_in_a_few_hundred_steps_with_finite_outputs() {
    for text in [QUARTER.to_string(), full(QUARTER)] {
        let s = scenario(&text);
        let rec = s.run().unwrap();
        let st = rec.stats;
        // Snapshot of the solver statistics (DOPRI5 defaults): the quarter car takes 368
        // steps (17 rejected), the full car 394 (13); a generous ceiling, far below the
        // 5e7-step hang this replaces.
        assert!(st.steps < 1_000 && st.rejected_steps < 60, "{st:?}");
        assert!(rec.data.iter().flatten().all(|v| v.is_finite()));
        // The edges were landed on: four jumps per wheel track, each a breakpoint.
        let jumps = s.model.jumps(0.0, 4.0);
        let wheels = s.model.vehicle.corners.len();
        assert!(
            jumps.len() == 4 || (wheels == 4 && jumps.len() == 8),
            "{jumps:?}"
        );
        for &t in &jumps {
            assert!(
                s.model.breakpoints(0.0, 4.0).contains(&t),
                "{t} not a breakpoint"
            );
            let before = s.model.road_at(t.next_down());
            let after = s.model.road_at(t);
            assert!(
                before
                    .iter()
                    .zip(&after)
                    .any(|(a, b)| (a.0 - b.0).abs() > 0.05),
                "no jump across {t}: {before:?} {after:?}"
            );
        }
    }
}

/// Δv of the unsprung mass across the 0.1 m edge equals c_t Δh / m_u (the preset's tyre
/// damping, read from the model), and is zero without tyre damping.
#[test]
fn the_tyre_damper_impulse_changes_the_wheel_velocity_by_ct_dh_over_mu() {
    for damping in [None, Some(0.0)] {
        let text = match damping {
            None => QUARTER.to_string(),
            Some(c) => QUARTER.replace(
                "[road]",
                &format!("[vehicle.corner_defaults.tire]\ndamping = {c}\n[road]"),
            ),
        };
        let s = scenario(&text);
        let c = &s.model.vehicle.corners[0];
        let t_edge = s.model.jumps(0.0, 4.0)[0];
        let k = s
            .model
            .state_names()
            .iter()
            .position(|n| n == "wheel.wheel_vel")
            .unwrap();
        let method = Method::Dopri5(Dopri5Settings {
            rtol: 1e-10,
            atol: 1e-12,
            max_step: 1e-3,
        });
        let at = |t: f64| {
            let mut p = Passive;
            let mut r = Runner::new(&s.model, &mut p, method, 4.0).unwrap();
            r.advance(t).unwrap();
            r.state()[k]
        };
        // 1 µs before the edge (times within 1e-9 s are one instant to the Runner).
        let dv = at(t_edge) - at(t_edge - 1e-6);
        let expected = c.tire.damping * 0.1 / c.unsprung_mass;
        assert!(
            (dv - expected).abs() <= 1e-6 + 1e-4 * expected.abs(),
            "c_t = {}: Δv = {dv}, expected {expected}",
            c.tire.damping
        );
        if damping.is_none() {
            assert!(expected > 0.0, "the preset should have tyre damping");
        }
    }
}

/// Two independent integrators agree on the same physics across the edges: DOPRI5 at
/// tight tolerances against RK4 at 10 µs.
#[test]
fn dopri5_and_rk4_agree_across_abrupt_edges() {
    let tight = QUARTER.replace(
        "output_rate = 1000.0",
        "output_rate = 1000.0\nrtol = 1e-10\natol = 1e-12",
    );
    let fixed = QUARTER.replace(
        "output_rate = 1000.0",
        "output_rate = 1000.0\nintegrator = \"rk4\"\nstep = 1e-5",
    );
    let a = scenario(&tight).run().unwrap();
    let b = scenario(&fixed).run().unwrap();
    for ch in [
        "body.heave",
        "body.heave_acc",
        "wheel.wheel",
        "wheel.tire_force",
    ] {
        let (x, y) = (a.channel(ch).unwrap(), b.channel(ch).unwrap());
        let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = x
            .iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(err <= 1e-4 * peak, "{ch}: {err} of {peak}");
    }
}

/// Wheel velocity change across `t` (1 µs before to the jump instant).
fn dv_at(s: &ridelab::scenario::Scenario, state: &str, t: f64) -> f64 {
    let k = s
        .model
        .state_names()
        .iter()
        .position(|n| n == state)
        .unwrap();
    let method = Method::Dopri5(Dopri5Settings {
        rtol: 1e-10,
        atol: 1e-12,
        max_step: 1e-3,
    });
    let at = |t: f64| {
        let mut p = Passive;
        let mut r = Runner::new(&s.model, &mut p, method, 4.0).unwrap();
        r.advance(t).unwrap();
        r.state()[k]
    };
    at(t) - at(t - 1e-6)
}

/// Front wheels leaving the bump (Δh = −0.1 m) and rear wheels reaching it (+0.1 m) one
/// ulp apart: one instant, each wheel's impulse applied once, no time skipped.
#[test]
fn crossings_an_ulp_apart_are_one_instant_with_each_impulse_once() {
    let text = full(QUARTER)
        .replace("speed = 30.0", "speed = 20.0")
        .replace("start = 3.0, edge = 0.0", "start = 1.3, edge = 0.0")
        .replace("bump_length = 3.0", "bump_length = 2.2");
    let s = scenario(&text);
    let rec = s.run().unwrap();
    assert_eq!(rec.t.len(), 4001);
    assert!(rec.data.iter().flatten().all(|v| v.is_finite()));
    let c = &s.model.vehicle.corners[0];
    let dv = c.tire.damping * 0.1 / c.unsprung_mass;
    let t = s
        .model
        .jumps(0.1, 0.3)
        .into_iter()
        .find(|t| (t - 0.175).abs() < 1e-6)
        .unwrap();
    let (front, rear) = (dv_at(&s, "fl.wheel_vel", t), dv_at(&s, "rl.wheel_vel", t));
    assert!(
        (front + dv).abs() < 1e-3 * dv,
        "front {front}, expected {}",
        -dv
    );
    assert!((rear - dv).abs() < 1e-3 * dv, "rear {rear}, expected {dv}");
}

/// With lift-off the contact force cannot pull: a downward edge gives no impulse, an
/// upward edge the full c_t Δh.
#[test]
fn with_lift_off_a_downward_edge_gives_no_impulse() {
    let text = QUARTER.replace(
        "[road]",
        "[vehicle.corner_defaults.tire]\nlift_off = true\n[road]",
    );
    let s = scenario(&text);
    let c = &s.model.vehicle.corners[0];
    let full = c.tire.damping * 0.1 / c.unsprung_mass;
    let j = s.model.jumps(0.0, 4.0);
    // 0.1 s: onto the bump (+0.1 m); 0.3 s: down into the hole (−0.1 m).
    let up = dv_at(&s, "wheel.wheel_vel", j[0]);
    let down = dv_at(&s, "wheel.wheel_vel", j[2]);
    assert!((up - full).abs() < 1e-3 * full, "up {up}, expected {full}");
    assert!(down.abs() < 1e-3 * full, "down {down}, expected 0");
}

/// Far from the origin of distance (road.start = 100 m) the crossing time is still the
/// first float past the edge, so the step before it sees the road before the edge.
#[test]
fn the_crossing_time_is_exact_far_from_the_start() {
    let text = QUARTER
        .replace("speed = 30.0", "speed = 20.0\nstart = 100.0")
        .replace(
            r#"profile = { type = "bump-hole", start = 3.0, edge = 0.0, height = 0.1, bump_length = 3.0, gap = 6.0, depth = 0.1, hole_length = 3.0 }"#,
            r#"profile = { type = "step", at = 100.2, height = 0.1 }"#,
        );
    let s = scenario(&text);
    let j = s.model.jumps(0.0, 4.0);
    assert_eq!(j.len(), 1);
    assert!(s.model.road_at(j[0].next_down())[0].0 == 0.0);
    assert!(s.model.road_at(j[0])[0].0 == 0.1);
    assert!(s.run().unwrap().stats.steps < 1000);
}

/// A 1 cm sawtooth CSV road at 20 m/s (a kink every 0.5 ms) used to hang DOPRI5 (issue 9,
/// item 3): a step ending within the runner's "same instant" of a kink was rejected, the
/// shrunk retry stretched back onto the same kink, forever. Now the whole 100 m road runs,
/// with finite outputs and a bounded number of steps.
#[test]
fn a_sawtooth_csv_road_runs_to_the_end() {
    let dir = std::env::temp_dir().join(format!("ridelab-saw-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut csv = String::from("distance,left,right\n");
    for k in 0..10_000 {
        let h = if k % 2 == 1 { 0.01 } else { 0.0 };
        csv.push_str(&format!("{:.2},{h},{h}\n", k as f64 * 0.01));
    }
    std::fs::write(dir.join("saw.csv"), csv).unwrap();
    let text = r#"schema_version = 1
[vehicle]
preset = "study002-quarter"
[road]
speed = 20.0
profile = { type = "csv", file = "saw.csv" }
[simulation]
duration = 5.0
output_rate = 1000.0
"#;
    let file = dir.join("saw.toml");
    std::fs::write(&file, text).unwrap();
    let s = ridelab::scenario::Scenario::from_file(&file, &[]).unwrap();
    let rec = s.run().unwrap();
    std::fs::remove_dir_all(&dir).ok();
    // 10 000 kinks: a few steps each (snapshot: about 20 per 0.5 ms segment).
    assert!(rec.stats.steps < 400_000, "{:?}", rec.stats);
    assert!(rec.data.iter().flatten().all(|v| v.is_finite()));
    assert_eq!(rec.t.len(), 5001);
}
