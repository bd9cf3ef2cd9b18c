//! Linearisation, modes and frequency responses of every topology against the
//! independent frequency-domain solution of tests/fixtures/make_fixtures.py (M, C, K
//! assembled by hand in NumPy), and the quarter car against its characteristic polynomial.

mod common;
use common::*;
use num_complex::Complex64;
use ridelab::analysis::{linearize, modes};

fn reference() -> serde_json::Value {
    let text = std::fs::read_to_string(fixture("linear_reference.json")).expect("fixture");
    serde_json::from_str(&text).expect("json")
}

fn preset_scenario(preset: &str) -> ridelab::scenario::Scenario {
    scenario(&format!(
        "schema_version = 1\n[vehicle]\npreset = \"{preset}\"\n[road]\nspeed = 30.0\n[simulation]\nduration = 1.0\n"
    ))
}

fn c(v: &serde_json::Value) -> Complex64 {
    Complex64::new(v[0].as_f64().expect("re"), v[1].as_f64().expect("im"))
}

#[test]
fn eigenvalues_of_every_topology_match_reference() {
    let r = reference();
    for (topo, preset) in [
        ("quarter", "study002-quarter"),
        ("half-pitch", "study002-half-pitch"),
        ("half-roll", "study002-half-roll"),
        ("full", "study002-full"),
    ] {
        let s = preset_scenario(preset);
        let lin = linearize(&s.model).expect("linearise");
        let ms = modes(&lin.a).expect("modes");
        let want: Vec<Complex64> = r[topo]["eigenvalues"]
            .as_array()
            .expect("list")
            .iter()
            .map(c)
            .filter(|l| l.im >= 0.0)
            .collect();
        assert_eq!(ms.len(), want.len(), "{topo}: number of modes");
        for w in &want {
            let best = ms
                .iter()
                .map(|m| (m.eigenvalue - w).norm() / w.norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                best < 1e-9,
                "{topo}: eigenvalue {w} not found (closest rel. error {best:e})"
            );
        }
        for m in &ms {
            let l = m.eigenvalue;
            assert!(
                (m.frequency_hz - l.norm() / (2.0 * std::f64::consts::PI)).abs()
                    < 1e-12 * m.frequency_hz.max(1.0)
            );
            assert!((m.damping_ratio + l.re / l.norm()).abs() < 1e-12);
            assert!(l.re < 0.0, "{topo}: passive car must be stable");
        }
    }
}

/// Roots of the quarter car's characteristic polynomial
/// det(M s² + C s + K) = a4 s⁴ + a3 s³ + a2 s² + a1 s + a0 (worked by hand), by
/// Durand–Kerner iteration: an independent route to the closed-form eigenvalues.
#[test]
fn quarter_car_modes_match_characteristic_polynomial() {
    let (ms, mu, ks, cs, kt, ct) = (300.0, 50.0, 18000.0, 1200.0, 180000.0, 120.0);
    // (ms s² + cs s + ks)(mu s² + (cs+ct) s + ks+kt) − (cs s + ks)²
    let a4 = ms * mu;
    let a3 = ms * (cs + ct) + cs * mu;
    let a2 = ms * (ks + kt) + cs * (cs + ct) + ks * mu - cs * cs;
    let a1 = cs * (ks + kt) + ks * (cs + ct) - 2.0 * cs * ks;
    let a0 = ks * (ks + kt) - ks * ks;
    let p = |z: Complex64| (((z * a4 + a3) * z + a2) * z + a1) * z + a0;
    let mut roots: Vec<Complex64> = (0..4)
        .map(|k| Complex64::from_polar(60.0, 0.4 + 1.3 * k as f64))
        .collect();
    for _ in 0..500 {
        for i in 0..4 {
            let mut den = Complex64::new(a4, 0.0);
            for j in 0..4 {
                if i != j {
                    den *= roots[i] - roots[j];
                }
            }
            let step = p(roots[i]) / den;
            roots[i] -= step;
        }
    }
    let s = preset_scenario("study002-quarter");
    let ms_ = modes(&linearize(&s.model).expect("lin").a).expect("modes");
    assert_eq!(ms_.len(), 2);
    for r in roots.iter().filter(|r| r.im > 0.0) {
        let best = ms_
            .iter()
            .map(|m| (m.eigenvalue - r).norm() / r.norm())
            .fold(f64::INFINITY, f64::min);
        assert!(best < 1e-6, "root {r}: closest mode rel. error {best:e}");
    }
}

#[test]
fn frequency_responses_of_every_topology_match_reference() {
    let r = reference();
    for (topo, preset) in [
        ("quarter", "study002-quarter"),
        ("half-pitch", "study002-half-pitch"),
        ("half-roll", "study002-half-roll"),
        ("full", "study002-full"),
    ] {
        let s = preset_scenario(preset);
        let lin = linearize(&s.model).expect("linearise");
        let freqs: Vec<f64> = r[topo]["frequencies_hz"]
            .as_array()
            .expect("f")
            .iter()
            .map(|v| v.as_f64().expect("f"))
            .collect();
        let fr = r[topo]["frequency_response"].as_object().expect("map");
        let mut checked = 0;
        for (key, vals) in fr {
            let (out, input) = key.split_once('/').expect("o/i");
            let corner = input.trim_end_matches(".road");
            let ci = lin
                .road_columns
                .iter()
                .position(|(id, _, _)| id == corner)
                .expect("corner");
            let oi = lin
                .outputs
                .iter()
                .position(|n| n == out)
                .unwrap_or_else(|| panic!("{topo}: output {out}"));
            for (k, f) in freqs.iter().enumerate() {
                let h = lin.road_response(ci, *f).expect("response")[oi];
                let want = c(&vals[k]);
                let scale = want.norm().max(1e-9 * fr_scale(fr, k));
                let e = (h - want).norm() / scale;
                assert!(
                    e < 1e-6,
                    "{topo} {key} at {f} Hz: {h} vs {want} (rel {e:e})"
                );
                checked += 1;
            }
        }
        assert!(checked > 0, "{topo}: nothing compared");
    }
}

/// Largest response magnitude at frequency index k (to judge near-zero entries).
fn fr_scale(fr: &serde_json::Map<String, serde_json::Value>, k: usize) -> f64 {
    fr.values().map(|v| c(&v[k]).norm()).fold(0.0, f64::max)
}
