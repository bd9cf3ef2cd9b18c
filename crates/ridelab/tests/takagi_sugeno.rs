//! `ts_model.json` of source study 000's half car (the T-S model the simulator derives
//! from studies/halfcar-mr-ts/halfcar.toml, `ts::VehicleTs`) follows docs/outputs.md:
//! keys, sizes, rule order, the matrices exactly, and a few entries checked by hand.

use nalgebra::DMatrix;
use ridelab::fuzzy::takagi_sugeno::{build, TsModel};
use ridelab::scenario::Scenario;
use ridelab::ts::VehicleTs;
use std::path::Path;

/// The study's parameters (halfcar.toml): M = 600 kg, m_u = 50 kg, k_t = 180 kN/m,
/// c = 800 + 1800 i N·s/m, η = 100 1/s, i₀ = 0.965 A.
const M: f64 = 600.0;
const MU: f64 = 50.0;
const KT: f64 = 180000.0;
const C: (f64, f64) = (800.0, 1800.0);
const ETA: f64 = 100.0;
const I0: f64 = 0.965;
const BOUNDS: [(f64, f64); 4] = [
    (-1641.0, 2282.0),
    (-5101.0, 0.0),
    (-1837.0, 2261.0),
    (-4912.0, 0.0),
];

fn model() -> VehicleTs {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let s = Scenario::from_file(&root.join("studies/halfcar-mr-ts/halfcar.toml"), &[])
        .expect("halfcar.toml");
    VehicleTs::new(&s.model, &[I0, I0])
        .and_then(|m| m.with_bounds(&BOUNDS))
        .expect("T-S model")
}

/// 16 rules in binary order (premise 0 most significant, bit 1 = the sector's max), each
/// vertex's matrices exact in the JSON; ∂z̈/∂ż = −2 (c_a + c_b i₀)/M in every rule, and
/// in rule 0b1010 (ρ_f, ρ_r at their max, ε_f, ε_r at their min) ∂z̈/∂i_f = −ρ_f,max/M,
/// ∂z̈_uf/∂i_f = ρ_f,max/m_u and ∂ζ̇_f/∂ζ_f = ε_f,min.
#[test]
fn ts_model_json_follows_the_output_contract() {
    let m = model();
    let ts = build(&m).expect("build");
    let text = serde_json::to_string(&ts.to_json()).expect("serialise");
    let v: serde_json::Value = serde_json::from_str(&text).expect("parse");
    let keys: Vec<&str> = v
        .as_object()
        .expect("layout")
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(
        keys,
        ["disturbances", "inputs", "premises", "rules", "states"]
    );
    let names = |k: &str| -> Vec<String> {
        v[k].as_array()
            .expect("layout")
            .iter()
            .map(|s| s.as_str().expect("layout").to_string())
            .collect()
    };
    let states = names("states");
    assert_eq!(states, m.states());
    assert_eq!(states.len(), 12);
    assert_eq!(names("inputs"), ["front.command", "rear.command"]);
    assert_eq!(names("disturbances"), ["front.road", "rear.road"]);
    let premises = v["premises"].as_array().expect("layout");
    assert_eq!(premises.len(), 4);
    for (p, (lo, hi)) in premises.iter().zip(BOUNDS) {
        assert_eq!(p["min"].as_f64(), Some(lo));
        assert_eq!(p["max"].as_f64(), Some(hi));
    }
    let rules = v["rules"].as_array().expect("layout");
    assert_eq!(rules.len(), 16);
    let mat = |r: &serde_json::Value| {
        let rows: Vec<Vec<f64>> = serde_json::from_value(r.clone()).expect("layout");
        let (nr, nc) = (rows.len(), rows[0].len());
        DMatrix::from_row_iterator(nr, nc, rows.into_iter().flatten())
    };
    for (i, r) in rules.iter().enumerate() {
        let bits: Vec<u64> = serde_json::from_value(r["vertex"].clone()).expect("layout");
        let want: Vec<u64> = (0..4).map(|j| ((i >> (3 - j)) & 1) as u64).collect();
        assert_eq!(bits, want, "rule {i}");
        for (key, got, shape) in [
            ("A", &ts.rules[i].a, (12, 12)),
            ("B", &ts.rules[i].b, (12, 2)),
            ("E", &ts.rules[i].e, (12, 2)),
        ] {
            let j = mat(&r[key]);
            assert_eq!(j.shape(), shape, "rule {i} {key}");
            // Exact through the text (shortest round-trip floats).
            assert_eq!(&j, got, "rule {i} {key}");
        }
    }
    let ix = |n: &str| states.iter().position(|s| s == n).expect("state");
    let (heave_vel, wheel_vel, zeta, coil) = (
        ix("body.heave_vel"),
        ix("front.wheel_vel"),
        ix("front.damper.z"),
        ix("front.damper.i"),
    );
    // The matrices are read from the vehicle's right-hand side by unit steps, so entries
    // are exact to rounding (relative 1e-12), zeros exactly zero.
    let close =
        |got: f64, want: f64| assert!((got - want).abs() <= 1e-12 * want.abs(), "{got} vs {want}");
    // B: the coils, η on the current rows; E: the tyres, k_t/m_u on the wheel rows.
    let (b, e) = (mat(&rules[5]["B"]), mat(&rules[5]["E"]));
    close(b[(coil, 0)], ETA);
    close(b[(ix("rear.damper.i"), 1)], ETA);
    assert_eq!(b[(heave_vel, 0)], 0.0);
    close(e[(wheel_vel, 0)], KT / MU);
    close(e[(ix("rear.wheel_vel"), 1)], KT / MU);
    assert_eq!(e[(heave_vel, 0)], 0.0);
    for r in &ts.rules {
        close(r.a[(heave_vel, heave_vel)], -2.0 * (C.0 + C.1 * I0) / M);
    }
    let a = &ts.rules[0b1010].a;
    close(a[(heave_vel, coil)], -BOUNDS[0].1 / M);
    close(a[(wheel_vel, coil)], BOUNDS[0].1 / MU);
    close(a[(zeta, zeta)], BOUNDS[1].0);
}
