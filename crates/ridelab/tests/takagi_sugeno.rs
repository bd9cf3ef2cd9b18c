//! Source study 000's half car with two Bouc-Wen MR dampers in T-S form, against the
//! simulator's own vehicle model with the same dampers (an independent implementation of
//! the same equations: crates/ridelab/src/vehicle + element/mr_bouc_wen.rs).

mod common;
use common::*;
use ridelab::fuzzy::halfcar_mr::HalfCarMr;
use ridelab::fuzzy::takagi_sugeno::{build, TsModel};

const DAMPER: &str = "{ type = \"mr-bouc-wen\", command_unit = \"A\", command_min = 0.18, command_max = 1.75, eta = 100.0, c = { a = 800.0, b = 1800.0 }, k = { a = 300.0, b = 600.0 }, alpha = { a = 8000.0, b = 40000.0 }, gamma = 3.0e5, beta = 3.0e5, delta = 60.0, n = 2.0 }";

fn model() -> HalfCarMr {
    HalfCarMr::study002_substitute()
}

#[test]
fn ts_model_equals_the_vehicle_model_with_bouc_wen_dampers() {
    let s = scenario(&format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-half-pitch\"\n[vehicle.corner_defaults]\ntire = {{ stiffness = 180000.0, damping = 0.0 }}\ndamper = {DAMPER}\n[road]\nspeed = 1.0\n[simulation]\nduration = 1.0\n"
    ));
    let m = model();
    let ts = build(&m).expect("build");
    // Vehicle state order: q, q̇, front damper (z, i), rear damper (z, i).
    // The T-S model's currents are offsets from i₀; the vehicle's are absolute.
    let i0 = m.nominal_current;
    let reorder = |x: &[f64], shift: f64| -> Vec<f64> {
        let mut v = x[..8].to_vec();
        v.extend_from_slice(&[x[8], x[10] + shift, x[9], x[11] + shift]);
        v
    };
    let mut seed = 99u64;
    let mut rnd = |s: f64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        s * (((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0)
    };
    let mut checked = 0;
    for _ in 0..400 {
        let mut x = vec![0.0; 12];
        x[..4].iter_mut().for_each(|v| *v = rnd(0.05));
        x[4..8].iter_mut().for_each(|v| *v = rnd(0.5));
        x[8] = rnd(0.005);
        x[9] = rnd(0.005);
        x[10] = rnd(0.7);
        x[11] = rnd(0.7);
        let u = [rnd(0.7), rnd(0.7)];
        let w = [rnd(0.04), rnd(0.04)];
        let mut dv = vec![0.0; 12];
        s.model.rhs_explicit(
            &reorder(&x, i0),
            &[u[0] + i0, u[1] + i0],
            &[(w[0], 0.0), (w[1], 0.0)],
            [0.0; 3],
            &mut dv,
        );
        let theta = m.premise_values(&x, &u);
        if !ts.memberships(&theta).1.is_empty() {
            continue; // exact only inside the sectors
        }
        checked += 1;
        let dt = reorder(&ts.rhs(&theta, &x, &u, &w), 0.0);
        for i in 0..12 {
            assert!(
                (dv[i] - dt[i]).abs() < 1e-9 * dv[i].abs().max(1.0),
                "state {i}: vehicle {} vs T-S {}",
                dv[i],
                dt[i]
            );
        }
    }
    assert!(checked >= 200, "{checked} points inside the sectors");
}

/// The Must-show: inside the sectors (bounds from the simulated envelope plus a
/// margin) the T-S and nonlinear responses of every state agree to 1e-6 of its peak.
#[test]
fn ts_and_nonlinear_responses_agree_on_the_bump_and_the_sine() {
    use ridelab::fuzzy::ts_validation::{envelope_bounds, validate, TestInput};
    let inputs = [
        TestInput::Bump {
            height: 0.04,
            t_front: 0.5,
            t_rear: 3.0,
            width: 0.25,
        },
        TestInput::Sine {
            amplitude: 0.01,
            frequency: 2.0,
            delay: 2.5,
        },
    ];
    let base = model();
    let bounds = envelope_bounds(&base, &base, &inputs, 5.0, 0.1).expect("envelope");
    let m = HalfCarMr {
        bounds: bounds.try_into().expect("four premises"),
        ..base
    };
    let ts = build(&m).expect("build");
    for inp in &inputs {
        let run = validate(&m, &ts, inp, 5.0, 500.0).expect("validate");
        assert!(
            run.exits.is_empty(),
            "{inp:?}: premises left their sectors: {:?}",
            run.exits
        );
        for (k, name) in run.names.iter().enumerate().take(14) {
            let peak = run.nonlinear[k].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let err = run.nonlinear[k]
                .iter()
                .zip(&run.ts[k])
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            assert!(
                err <= 1e-6 * peak.max(1e-12),
                "{inp:?} {name}: error {err:e}, peak {peak:e}"
            );
        }
    }
    // Narrow sectors: the run says which premise left, when and by how much.
    let narrow = HalfCarMr {
        bounds: [
            m.bounds[0],
            (m.bounds[1].0 * 0.5, m.bounds[1].1 * 0.5),
            m.bounds[2],
            m.bounds[3],
        ],
        ..m.clone()
    };
    let ts_n = build(&narrow).expect("build");
    let run = validate(&narrow, &ts_n, &inputs[0], 5.0, 500.0).expect("validate");
    let (t_exit, exit) = run
        .exits
        .iter()
        .find(|(_, e)| e.premise == "front.epsilon")
        .expect("front.epsilon leaves the halved sector");
    // The same, worked from the recorded nonlinear states: ε_f = −γ|Δ̇_f||z_f| − βΔ̇_f z_f,
    // Δ̇_f = ż + aθ̇ − ż_uf; the first sample below the sector and the largest distance.
    let lo = narrow.bounds[1].0;
    let col = |name: &str| {
        let k = run.names.iter().position(|n| n == name).expect("channel");
        &run.nonlinear[k]
    };
    let (zd, thd, wd, zf) = (
        col("body.heave_vel"),
        col("body.pitch_vel"),
        col("front.wheel_vel"),
        col("front.damper.z"),
    );
    let mut first = None;
    let mut largest = 0.0f64;
    for k in 0..run.t.len() {
        let v = zd[k] + narrow.a * thd[k] - wd[k];
        let eps = -narrow.gamma * v.abs() * zf[k].abs() - narrow.beta * v * zf[k];
        if eps < lo {
            first.get_or_insert(run.t[k]);
            largest = largest.max(lo - eps);
        }
    }
    assert_eq!(Some(*t_exit), first, "first exit time");
    assert!(*t_exit > 0.5, "after the bump reaches the front wheel");
    assert!(
        (exit.by - largest).abs() <= 1e-9 * largest,
        "largest distance {} vs {largest}",
        exit.by
    );
}

/// `ts_model.json` follows docs/outputs.md: 16 rules in binary order (premise 0 most
/// significant), each vertex's matrices at its sector bounds. Checked on one entry by hand:
/// ∂z̈/∂ż = −2 (c_a + c_b i₀)/M in every rule, and in rule 0b1010 (ρ_f, ρ_r at their upper
/// bounds, ε_f, ε_r at their lower) ∂z̈/∂(i_f − i₀) = −ρ_f,max/M, ∂z̈_uf/∂(i_f − i₀) =
/// ρ_f,max/m_uf and ∂ż_f/∂z_f = ε_f,min.
#[test]
fn ts_model_json_follows_the_output_contract() {
    let m = model();
    let ts = build(&m).expect("build");
    let text = serde_json::to_string(&ts.to_json()).expect("serialise");
    let v: serde_json::Value = serde_json::from_str(&text).expect("parse");
    let keys: Vec<&str> = v
        .as_object()
        .expect("ts_model.json layout")
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(
        keys,
        ["disturbances", "inputs", "premises", "rules", "states"]
    );
    assert_eq!(
        v["states"].as_array().expect("ts_model.json layout").len(),
        12
    );
    assert_eq!(
        v["inputs"].as_array().expect("ts_model.json layout").len(),
        2
    );
    assert_eq!(
        v["disturbances"]
            .as_array()
            .expect("ts_model.json layout")
            .len(),
        2
    );
    let premises = v["premises"].as_array().expect("ts_model.json layout");
    assert_eq!(premises.len(), 4);
    for (p, (lo, hi)) in premises.iter().zip(m.bounds) {
        assert_eq!(p["min"].as_f64(), Some(lo));
        assert_eq!(p["max"].as_f64(), Some(hi));
    }
    let rules = v["rules"].as_array().expect("ts_model.json layout");
    assert_eq!(rules.len(), 16);
    for (i, r) in rules.iter().enumerate() {
        let bits: Vec<u64> = r["vertex"]
            .as_array()
            .expect("ts_model.json layout")
            .iter()
            .map(|b| b.as_u64().expect("ts_model.json layout"))
            .collect();
        let want: Vec<u64> = (0..4).map(|j| ((i >> (3 - j)) & 1) as u64).collect();
        assert_eq!(bits, want, "rule {i}");
        for (key, cols) in [("A", 12), ("B", 2), ("E", 2)] {
            let rows = r[key].as_array().expect("ts_model.json layout");
            assert_eq!(rows.len(), 12, "rule {i} {key}");
            assert!(
                rows.iter()
                    .all(|row| row.as_array().expect("ts_model.json layout").len() == cols),
                "rule {i} {key}"
            );
        }
        // The JSON carries the rule's matrices exactly (round trip through text).
        for (key, m) in [
            ("A", &ts.rules[i].a),
            ("B", &ts.rules[i].b),
            ("E", &ts.rules[i].e),
        ] {
            for row in 0..m.nrows() {
                for col in 0..m.ncols() {
                    assert_eq!(
                        r[key][row][col].as_f64().expect("ts_model.json layout"),
                        m[(row, col)] + 0.0,
                        "rule {i} {key}[{row}][{col}]"
                    );
                }
            }
        }
    }
    // B: the coils, η on the current rows; E: the tyres, k_t/m_u on the wheel rows.
    let (b, e) = (&rules[5]["B"], &rules[5]["E"]);
    assert_eq!(b[10][0].as_f64(), Some(m.eta));
    assert_eq!(b[11][1].as_f64(), Some(m.eta));
    assert_eq!(b[4][0].as_f64(), Some(0.0));
    assert_eq!(e[6][0].as_f64(), Some(m.tire[0] / m.wheel_mass[0]));
    assert_eq!(e[7][1].as_f64(), Some(m.tire[1] / m.wheel_mass[1]));
    assert_eq!(e[4][0].as_f64(), Some(0.0));
    let a = |rule: usize, r: usize, c: usize| {
        rules[rule]["A"][r][c]
            .as_f64()
            .expect("ts_model.json layout")
    };
    let close =
        |got: f64, want: f64| assert!((got - want).abs() <= 1e-12 * want.abs(), "{got} vs {want}");
    for rule in 0..16 {
        close(
            a(rule, 4, 4),
            -2.0 * (m.c.0 + m.c.1 * m.nominal_current) / m.body_mass,
        );
    }
    close(a(0b1010, 4, 10), -m.bounds[0].1 / m.body_mass);
    close(a(0b1010, 6, 10), m.bounds[0].1 / m.wheel_mass[0]);
    close(a(0b1010, 8, 8), m.bounds[1].0);
}
