//! The T-S model derived from the simulator's own plant (issue 14, "one plant"): study
//! 000's half car as an ordinary scenario (half car in pitch, two `mr-bouc-wen` dampers
//! with coils), its 16-rule T-S model read from the `VehicleModel` and the dampers'
//! sector forms, checked three ways:
//! - exact against the vehicle's right-hand side at random states inside the sectors;
//! - identical to an independent derivation of study 000's equations (a Python fixture,
//!   tests/fixtures/ts/), vertex by vertex and by state name, with and without the coil
//!   lag;
//! - the T-S plant and the nonlinear vehicle driven through the ordinary Runner by the
//!   same road (a bump, a sine) and the same command table agree within 1e-6 of each
//!   state's peak.
#![allow(clippy::unwrap_used)]

mod common;
use common::scenario;
use nalgebra::DMatrix;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use ridelab::control::OpenLoopTable;
use ridelab::fuzzy::takagi_sugeno::{build, TsModel, TsSystem};
use ridelab::sim::{Dopri5Settings, Method, Plant, RunSettings, Runner};
use ridelab::ts::{TsPlant, VehicleTs};
use ridelab::TimeTable;

/// Study 002's half car (M = 600 kg, I = 1050 kg·m², a = b = 1.1 m, m_u = 50 kg, k_s =
/// 18 kN/m, k_t = 180 kN/m, no tyre damping) with the substitute Bouc-Wen damper of
/// docs/takagi-sugeno.md at both corners; 0.88 m/s puts the rear wheel 2.5 s
/// behind the front, as in study 000's tests.
fn half_car_mr(road: &str) -> String {
    format!(
        r#"schema_version = 1
[vehicle]
preset = "study002-half-pitch"
[vehicle.body]
mass = 600.0
pitch_inertia = 1050.0
[vehicle.corner_defaults]
tire = {{ stiffness = 180000.0, damping = 0.0, lift_off = false }}
[vehicle.corner_defaults.damper]
type = "mr-bouc-wen"
command_unit = "A"
command_min = 0.18
command_max = 1.75
eta = 100.0
c = {{ a = 800.0, b = 1800.0 }}
k = {{ a = 300.0, b = 600.0 }}
alpha = {{ a = 8000.0, b = 40000.0 }}
gamma = 3.0e5
beta = 3.0e5
delta = 60.0
n = 2.0
[road]
speed = 0.88
profile = {road}
[simulation]
duration = 5.0
output_rate = 500.0
"#
    )
}

const BUMP: &str = r#"{ type = "bump", start = 0.44, length = 0.22, height = 0.04 }"#;
const SINE: &str = r#"{ type = "sine", start = 0.0, amplitude = 0.01, wavelength = 0.44 }"#;
const I0: f64 = 0.965;

/// Sectors wide enough for the test motions (ρ in N/A, ε in 1/s).
fn bounds() -> Vec<(f64, f64)> {
    vec![
        (-4000.0, 4000.0),
        (-2.0e4, 0.0),
        (-4000.0, 4000.0),
        (-2.0e4, 0.0),
    ]
}

fn ts_of(road: &str) -> (ridelab::scenario::Scenario, VehicleTs) {
    let s = scenario(&half_car_mr(road));
    let ts = VehicleTs::new(&s.model, &[I0, I0])
        .unwrap()
        .with_bounds(&bounds())
        .unwrap();
    (s, ts)
}

#[test]
fn the_vehicle_ts_model_names_the_simulators_states_and_premises() {
    let (s, ts) = ts_of(BUMP);
    assert_eq!(ts.states(), s.model.state_names());
    assert_eq!(ts.inputs(), vec!["front.command", "rear.command"]);
    assert_eq!(ts.disturbances(), vec!["front.road", "rear.road"]);
    let p: Vec<String> = ts.premises().into_iter().map(|p| p.name).collect();
    assert_eq!(
        p,
        [
            "front.force_per_amp",
            "front.epsilon",
            "rear.force_per_amp",
            "rear.epsilon"
        ]
    );
    // ε ≤ 0 whatever the motion (γ ≥ |β|); ρ unbounded.
    assert_eq!(ts.premise_range(1), (f64::NEG_INFINITY, 0.0));
    assert_eq!(ts.premise_range(0), (f64::NEG_INFINITY, f64::INFINITY));
    let (xs, us) = ts.operating_point();
    assert_eq!(us, [I0, I0]);
    let i = s
        .model
        .state_names()
        .iter()
        .position(|n| n == "front.damper.i")
        .unwrap();
    assert_eq!(xs[i], I0);
    assert_eq!(build(&ts).unwrap().rules.len(), 16);
}

#[test]
fn the_ts_model_is_exact_against_the_vehicle_inside_the_sectors() {
    let (s, ts) = ts_of(BUMP);
    let sys = build(&ts).unwrap();
    let names = s.model.state_names().to_vec();
    let (xs, us) = ts.operating_point();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut rnd = |a: f64| a * (((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0);
    let mut checked = 0;
    for _ in 0..400 {
        let mut x = xs.to_vec();
        for (k, n) in names.iter().enumerate() {
            x[k] += if n.ends_with("damper.i") {
                rnd(0.7)
            } else if n.ends_with("damper.z") {
                rnd(0.01)
            } else if n.ends_with("_vel") {
                rnd(0.5)
            } else {
                rnd(0.05)
            };
        }
        let u = [I0 + rnd(0.7), I0 + rnd(0.7)];
        let w = [(rnd(0.04), 0.0), (rnd(0.04), 0.0)];
        let xt: Vec<f64> = x.iter().zip(xs).map(|(a, b)| a - b).collect();
        let ut: Vec<f64> = u.iter().zip(us).map(|(a, b)| a - b).collect();
        let theta = ts.premise_values(&xt, &ut);
        if !sys.memberships(&theta).1.is_empty() {
            continue;
        }
        let mut f = vec![0.0; x.len()];
        s.model.rhs_explicit(&x, &u, &w, [0.0; 3], &mut f);
        let g = sys.rhs(&theta, &xt, &ut, &[w[0].0, w[1].0]);
        for k in 0..f.len() {
            assert!(
                (f[k] - g[k]).abs() <= 1e-9 * f[k].abs().max(1.0),
                "{}: vehicle {} vs T-S {}",
                names[k],
                f[k],
                g[k]
            );
        }
        checked += 1;
    }
    assert!(checked > 100, "only {checked} points inside the sectors");
}

/// An independent derivation (tests/fixtures/ts/make_halfcar_vertices.py, study 000's
/// equations in plain Python) gives the same 16 vertex systems, compared by state name:
/// with the coil lag (the simulator's model), and without it (`without_coil_lag`, the
/// paper's simplification, where the coil column becomes the input column).
#[test]
fn the_derived_model_equals_an_independent_derivation_of_study_000() {
    let text = include_str!("fixtures/ts/halfcar_vertices.json");
    let fx: serde_json::Value = serde_json::from_str(text).unwrap();
    let fixed: Vec<(f64, f64)> = fx["bounds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| (b[0].as_f64().unwrap(), b[1].as_f64().unwrap()))
        .collect();
    assert_eq!(fixed, bounds());
    let (_, ts) = ts_of(BUMP);
    let reduced = ts.without_coil_lag().unwrap();
    for (key, model) in [("with_coil_lag", &ts), ("without_coil_lag", &reduced)] {
        let sys = build(model).unwrap();
        let want = &fx[key];
        let names: Vec<&str> = want["states"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap())
            .collect();
        assert_eq!(names.len(), sys.states.len(), "{key}");
        let map: Vec<usize> = names
            .iter()
            .map(|n| sys.states.iter().position(|m| m == n).unwrap())
            .collect();
        let premises: Vec<&str> = sys.premises.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            serde_json::json!(premises),
            want["premises"],
            "{key}: premise order"
        );
        assert_eq!(
            serde_json::json!(sys.inputs),
            want["inputs"],
            "{key}: inputs"
        );
        let mat = |v: &serde_json::Value| {
            let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
            let (r, c) = (rows.len(), rows[0].len());
            DMatrix::from_row_iterator(r, c, rows.into_iter().flatten())
        };
        let n = map.len();
        let rules = want["rules"].as_array().unwrap();
        assert_eq!(rules.len(), sys.rules.len());
        for (rw, rn) in rules.iter().zip(&sys.rules) {
            let vertex: Vec<u8> = serde_json::from_value(rw["vertex"].clone()).unwrap();
            assert_eq!(vertex, rn.vertex);
            let a = DMatrix::from_fn(n, n, |i, j| rn.a[(map[i], map[j])]);
            let b = DMatrix::from_fn(n, 2, |i, j| rn.b[(map[i], j)]);
            let e = DMatrix::from_fn(n, 2, |i, j| rn.e[(map[i], j)]);
            for (name, got, w) in [
                ("A", &a, mat(&rw["A"])),
                ("B", &b, mat(&rw["B"])),
                ("E", &e, mat(&rw["E"])),
            ] {
                let d = (got - &w).amax();
                assert!(
                    d <= 1e-9 * w.amax().max(1.0),
                    "{key} rule {:?} {name}: {d}",
                    rn.vertex
                );
            }
        }
    }
}

/// The current command of study 000's validation, as a table: a slow sweep across the
/// range, front and rear in opposite phase.
fn command_sweep() -> OpenLoopTable {
    let t: Vec<f64> = (0..=50).map(|k| 0.1 * k as f64).collect();
    let sweep = |sign: f64| -> Vec<f64> {
        t.iter()
            .map(|s| 0.965 + sign * 0.45 * 1.57 * (std::f64::consts::PI * s).sin())
            .collect()
    };
    let tab = |v: Vec<f64>| Some(TimeTable::new(t.clone(), v, "test").unwrap());
    OpenLoopTable::new(
        0.001,
        vec![tab(sweep(1.0)), tab(sweep(-1.0))],
        vec!["front.command".into(), "rear.command".into()],
    )
    .unwrap()
}

#[test]
fn the_ts_plant_follows_the_nonlinear_vehicle_through_the_runner() {
    for road in [BUMP, SINE] {
        let (s, ts) = ts_of(road);
        let sys = build(&ts).unwrap();
        let settings = RunSettings {
            duration: 5.0,
            output_rate: 500.0,
            method: Method::Dopri5(Dopri5Settings {
                rtol: 1e-10,
                atol: 1e-13,
                max_step: 0.005,
            }),
        };
        let nl = Runner::run(&s.model, &mut command_sweep(), &settings).unwrap();
        let plant = TsPlant::new(&ts, &sys);
        let tsr = Runner::run(&plant, &mut command_sweep(), &settings).unwrap();
        assert_eq!(nl.t, tsr.t);
        let mut outside = 0;
        for name in s.model.state_names() {
            let a = nl
                .channel(name)
                .unwrap_or_else(|| panic!("no channel {name}"));
            let b = tsr.channel(name).unwrap();
            let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(peak > 0.0, "{name} never moves");
            let err = a
                .iter()
                .zip(b)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            assert!(err <= 1e-6 * peak, "{road}: {name}: {err} of {peak}");
        }
        // The nonlinear motion stays inside the sectors (else exactness is not the claim).
        let names = s.model.state_names().to_vec();
        for k in 0..nl.t.len() {
            let x: Vec<f64> = names.iter().map(|n| nl.channel(n).unwrap()[k]).collect();
            outside += usize::from(!sys.memberships(&ts.premises_at(&x)).1.is_empty());
        }
        assert_eq!(outside, 0, "{road}: premises left their sectors");
        assert!(plant
            .channels()
            .iter()
            .any(|c| c.name == "premise.front.epsilon"));
    }
}

/// The T-S blend allocates nothing per step (issue 10's goal): the Runner on the T-S plant
/// makes as many heap allocations over 4 s as over 1 s (tests/allocations.rs proves it for
/// the vehicle models and the controllers). Before the in-place blend
/// (`TsSystem::rhs_into`, `VehicleTs::premises_into`) it made about 400 per step.
#[test]
fn the_ts_plant_allocates_nothing_per_step() {
    let (_, ts) = ts_of(BUMP);
    let sys = build(&ts).unwrap();
    let plant = TsPlant::new(&ts, &sys);
    let count = |duration: f64| {
        let settings = RunSettings {
            duration,
            output_rate: 500.0,
            method: Method::Dopri5(Dopri5Settings {
                rtol: 1e-8,
                atol: 1e-11,
                max_step: 0.005,
            }),
        };
        let mut c = command_sweep();
        let mut steps = 0;
        let info = allocation_counter::measure(|| {
            steps = Runner::run_into(&plant, &mut c, &settings, &mut Nothing)
                .unwrap()
                .steps;
        });
        (info.count_total, steps)
    };
    count(1.0);
    let (a, sa) = count(1.0);
    let (b, sb) = count(4.0);
    assert!(sb > sa + 100, "{sa} vs {sb} steps");
    assert!(
        b <= a + 32,
        "{a} allocations over 1 s ({sa} steps), {b} over 4 s ({sb} steps)"
    );
}

#[test]
fn dampers_without_a_sector_form_and_tyre_lift_off_are_refused_by_name() {
    // A Spencer damper (from its preset) has no sector form.
    let text = format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-half-pitch\"\n[vehicle.corner_defaults]\ntire = {{ stiffness = 180000.0, damping = 0.0, lift_off = false }}\ndamper = {{ preset = \"spencer1997\" }}\n[road]\nspeed = 0.88\nprofile = {BUMP}\n[simulation]\nduration = 1.0\noutput_rate = 100.0\n"
    );
    let s = scenario(&text);
    let n = s.model.n_commands();
    let e = VehicleTs::new(&s.model, &vec![1.0; n])
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("no sector form") && e.contains("mr-spencer"),
        "{e}"
    );
    // Lift-off makes the tyre force nonlinear.
    let text = half_car_mr(BUMP).replace("lift_off = false", "lift_off = true");
    let s = scenario(&text);
    let e = VehicleTs::new(&s.model, &[I0, I0])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("lift-off"), "{e}");
    // One operating command per command of the model.
    let s = scenario(&half_car_mr(BUMP));
    assert!(VehicleTs::new(&s.model, &[I0]).is_err());
}

/// The same construction on the full car with four Bouc-Wen dampers: 8 premises, 256
/// rules, exact against the vehicle at random states inside the sectors. No code is
/// specific to the half car.
#[test]
fn a_full_car_with_four_mr_dampers_gets_an_exact_256_rule_model() {
    let text = half_car_mr(BUMP)
        .replace("study002-half-pitch", "study002-full")
        .replace(
            "pitch_inertia = 1050.0",
            "pitch_inertia = 2100.0\nroll_inertia = 460.0",
        );
    let s = scenario(&text);
    let ts = VehicleTs::new(&s.model, &[I0; 4]).unwrap();
    let b: Vec<(f64, f64)> = (0..4)
        .flat_map(|_| [(-4000.0, 4000.0), (-2.0e4, 0.0)])
        .collect();
    let ts = ts.with_bounds(&b).unwrap();
    let sys = build(&ts).unwrap();
    assert_eq!(sys.rules.len(), 256);
    assert_eq!(ts.states(), s.model.state_names());
    let (xs, us) = ts.operating_point();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut rnd = |a: f64| a * (((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0);
    let mut checked = 0;
    for _ in 0..200 {
        let x: Vec<f64> = xs
            .iter()
            .zip(ts.states())
            .map(|(v, n)| {
                v + if n.ends_with("damper.i") {
                    rnd(0.7)
                } else if n.ends_with("damper.z") {
                    rnd(0.005)
                } else if n.ends_with("_vel") {
                    rnd(0.3)
                } else {
                    rnd(0.03)
                }
            })
            .collect();
        let u: Vec<f64> = (0..4).map(|_| I0 + rnd(0.7)).collect();
        let w: Vec<(f64, f64)> = (0..4).map(|_| (rnd(0.03), 0.0)).collect();
        let xt: Vec<f64> = x.iter().zip(xs).map(|(a, b)| a - b).collect();
        let ut: Vec<f64> = u.iter().zip(us).map(|(a, b)| a - b).collect();
        let theta = ts.premise_values(&xt, &ut);
        if !sys.memberships(&theta).1.is_empty() {
            continue;
        }
        let mut f = vec![0.0; x.len()];
        s.model.rhs_explicit(&x, &u, &w, [0.0; 3], &mut f);
        let wh: Vec<f64> = w.iter().map(|r| r.0).collect();
        let g = sys.rhs(&theta, &xt, &ut, &wh);
        for k in 0..f.len() {
            assert!(
                (f[k] - g[k]).abs() <= 1e-9 * f[k].abs().max(1.0),
                "state {k}"
            );
        }
        checked += 1;
    }
    assert!(checked > 50, "only {checked} points inside the sectors");
}

/// A vehicle whose states are not all channels (a lagged actuator's force) validates
/// without panicking: the states are recorded by name, not looked up in the channel table.
#[test]
fn validation_records_every_state_even_without_a_channel() {
    let text = r#"schema_version = 1
[vehicle]
preset = "study002-quarter"
[vehicle.corner_defaults]
tire = { stiffness = 190000.0, damping = 0.0, lift_off = false }
actuator = { bandwidth = 20.0 }
[road]
speed = 10.0
profile = { type = "bump", start = 2.0, length = 2.0, height = 0.05 }
[simulation]
duration = 2.0
output_rate = 200.0
"#;
    let s = scenario(text);
    assert!(s.model.state_names().iter().any(|n| n.contains("actuator")));
    let ts = VehicleTs::new(&s.model, &[0.0]).unwrap();
    let sys = build(&ts).unwrap();
    assert_eq!(sys.rules.len(), 1);
    let run =
        ridelab::ts::validate::validate_case(&s.model, &ts, &sys, &[0.0], 2.0, 200.0).unwrap();
    for (k, n) in run.names.iter().enumerate() {
        let peak = run.nonlinear[k].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = run.nonlinear[k]
            .iter()
            .zip(&run.ts[k])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err <= 1e-6 * peak.max(1e-12), "{n}: {err} of {peak}");
    }
}

/// A PDC law on the derived T-S model runs on the nonlinear vehicle itself, bound by
/// name, about the operating point: the held command is u* + Σ h_i K_i (x − x*) clipped
/// to the current range offsets, computed here independently at every controller sample.
#[test]
fn a_pdc_law_about_the_operating_point_drives_the_vehicle_by_name() {
    let (s, ts) = ts_of(BUMP);
    let sys = build(&ts).unwrap();
    let (n, m) = (sys.states.len(), sys.inputs.len());
    let (mut pdc, gains, range) = demo_pdc(&ts, &sys);
    let (xs, us) = ts.operating_point();
    let (xs, us) = (xs.to_vec(), us.to_vec());
    let method = Method::Dopri5(Dopri5Settings::default());
    let mut r = Runner::new(&s.model, &mut pdc, method, 2.0).unwrap();
    let mut moved = false;
    for k in 1..=1500 {
        r.advance(k as f64 * 0.001).unwrap();
        let x = r.state().to_vec();
        let xt: Vec<f64> = x.iter().zip(&xs).map(|(a, b)| a - b).collect();
        let (h, _) = sys.memberships(&ts.premise_values(&xt, &[]));
        for j in 0..m {
            let v: f64 = h
                .iter()
                .zip(&gains)
                .map(|(hi, g)| hi * (0..n).map(|c| g[(j, c)] * xt[c]).sum::<f64>())
                .sum();
            let expected = us[j] + v.clamp(range[j].0, range[j].1);
            assert!(
                (r.commands()[j] - expected).abs() < 1e-12,
                "sample {k} command {j}"
            );
            moved |= v.abs() > 1e-3;
        }
    }
    assert!(moved, "the law never acted");
}

/// A PDC controller, its gains (rule order) and its command ranges.
type DemoPdc = (
    ridelab::control::PdcController<VehicleTs>,
    Vec<DMatrix<f64>>,
    Vec<(f64, f64)>,
);

/// A PDC law with rule-dependent gains (a damping-like gain on each wheel's velocity,
/// scaled by rule), clipped to the current range offsets, about the operating point; with
/// its gains and range.
fn demo_pdc(ts: &VehicleTs, sys: &TsSystem) -> DemoPdc {
    let (n, m) = (sys.states.len(), sys.inputs.len());
    let at = |name: &str| sys.states.iter().position(|x| x == name).unwrap();
    let (fv, rv) = (at("front.wheel_vel"), at("rear.wheel_vel"));
    let gains: Vec<DMatrix<f64>> = (0..sys.rules.len())
        .map(|i| {
            let mut k = DMatrix::zeros(m, n);
            k[(0, fv)] = -2.0 - 0.1 * i as f64;
            k[(1, rv)] = -2.0 - 0.05 * i as f64;
            k
        })
        .collect();
    let (xs, us) = ts.operating_point();
    let range = vec![(0.18 - I0, 1.75 - I0); 2];
    let pdc = ridelab::control::PdcController::new(
        "pdc",
        ts.clone(),
        sys.clone(),
        gains.clone(),
        0.001,
        Some(range.clone()),
        true,
    )
    .unwrap()
    .with_operating_point(xs, us)
    .unwrap();
    (pdc, gains, range)
}

/// The PDC law allocates nothing per controller sample (issue 10): on the nonlinear
/// vehicle, as many heap allocations over 4 s as over 1 s.
#[test]
fn the_pdc_law_allocates_nothing_per_sample() {
    let (s, ts) = ts_of(BUMP);
    let sys = build(&ts).unwrap();
    let count = |duration: f64| {
        let (mut pdc, _, _) = demo_pdc(&ts, &sys);
        let settings = RunSettings {
            duration,
            output_rate: 500.0,
            method: Method::Dopri5(Dopri5Settings::default()),
        };
        allocation_counter::measure(|| {
            Runner::run_into(&s.model, &mut pdc, &settings, &mut Nothing).unwrap();
        })
        .count_total
    };
    count(1.0);
    let (a, b) = (count(1.0), count(4.0));
    assert!(b <= a + 32, "{a} allocations over 1 s, {b} over 4 s");
}

/// The half car's T-S blend is affine in the premises (sector nonlinearity: each premise
/// multiplies its own terms), so the sparse multilinear form keeps the constant term and
/// one term per premise only, with a fraction of the 16 dense vertex systems' entries, and
/// equals the plain vertex sum.
#[test]
fn the_half_cars_blend_is_affine_sparse_and_equal_to_the_vertex_sum() {
    use ridelab::fuzzy::ts_blend::VertexBlend;
    let (_, ts) = ts_of(BUMP);
    let sys = build(&ts).unwrap();
    let blend = VertexBlend::of_system(&sys);
    let terms: Vec<(u32, usize)> = blend.terms().collect();
    assert!(
        terms.iter().all(|(mask, _)| mask.count_ones() <= 1),
        "{terms:?}"
    );
    assert_eq!(terms.len(), 1 + sys.premises.len(), "{terms:?}");
    let (n, m, q) = (sys.states.len(), sys.inputs.len(), sys.disturbances.len());
    let dense = sys.rules.len() * n * (n + m + q);
    assert!(
        blend.nonzeros() * 20 < dense,
        "{} of {dense}",
        blend.nonzeros()
    );
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..100 {
        let mut r = |s: f64| s * (2.0 * (rng.next_u64() as f64 / u64::MAX as f64) - 1.0);
        let theta: Vec<f64> = sys
            .premises
            .iter()
            .map(|p| r(1.5 * p.max.abs().max(p.min.abs())))
            .collect();
        let x: Vec<f64> = (0..n).map(|_| r(0.05)).collect();
        let u: Vec<f64> = (0..m).map(|_| r(0.5)).collect();
        let w: Vec<f64> = (0..q).map(|_| r(0.02)).collect();
        let want = sys.rhs(&theta, &x, &u, &w);
        let mut got = vec![0.0; n];
        blend.apply(&theta, &[&x, &u, &w], &mut got);
        let scale = want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for (g, e) in got.iter().zip(&want) {
            assert!((g - e).abs() <= 1e-12 * scale, "{got:?} vs {want:?}");
        }
    }
}

/// A sample sink that keeps nothing (the allocation counts are of the run alone).
struct Nothing;

impl ridelab::sim::SampleSink for Nothing {
    fn sample(&mut self, _t: f64, _y: &[f64]) -> ridelab::Result<()> {
        Ok(())
    }
}
