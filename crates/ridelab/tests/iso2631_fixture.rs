//! ISO 2631-1 Wk weighting against scipy.signal.lsim of the same analog filter
//! (tests/fixtures/wk_weighting.json; lsim interpolates the input linearly, as we do).

mod common;
use common::fixture;
use ridelab::metrics::iso2631::{vdv, weight_signal, weighted_rms, Weighting};

#[test]
fn wk_weighted_signal_rms_and_vdv_match_scipy() {
    let j: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("wk_weighting.json")).expect("fixture"),
    )
    .expect("json");
    let dt = j["dt"].as_f64().expect("dt");
    let n = j["n"].as_u64().expect("n") as usize;
    let tau = 2.0 * std::f64::consts::PI;
    let a: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            (tau * 1.0 * t).sin()
                + 0.5 * (tau * 5.0 * t + 0.3).sin()
                + 0.2 * (tau * 20.0 * t + 1.1).sin()
                + 0.1 * (tau * 0.3 * t).sin()
        })
        .collect();
    let w = weight_signal(Weighting::Wk, &a, dt).expect("filter");
    let samples = j["weighted_samples_every_100"].as_array().expect("samples");
    let scale = samples
        .iter()
        .map(|v| v.as_f64().expect("f").abs())
        .fold(0.0, f64::max);
    for (i, v) in samples.iter().enumerate() {
        let want = v.as_f64().expect("f");
        assert!(
            (w[100 * i] - want).abs() < 1e-8 * scale,
            "sample {}: {} vs {want}",
            100 * i,
            w[100 * i]
        );
    }
    let rms = weighted_rms(Weighting::Wk, &a, dt).expect("rms");
    let want_rms = j["weighted_rms"].as_f64().expect("rms");
    assert!(
        (rms - want_rms).abs() < 1e-9 * want_rms,
        "{rms} vs {want_rms}"
    );
    let v = vdv(&w, dt);
    let want_vdv = j["vdv"].as_f64().expect("vdv");
    assert!((v - want_vdv).abs() < 1e-9 * want_vdv, "{v} vs {want_vdv}");
}
