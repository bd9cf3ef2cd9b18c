//! The covariance analysis (analysis/covariance.rs) against two independent routes:
//! a frequency-domain quadrature of the linear model's own road responses with the exact
//! wheelbase delay e^{−j2πfτ} (no Padé, no Lyapunov), and Monte Carlo simulation on
//! roads drawn with the filter's PSD (`spectrum = "filter"`).

use num_complex::Complex64;
use ridelab::analysis::linearize;
use ridelab::metrics::iso2631::Weighting;
use ridelab::road::shaping::ShapingFilter;
use ridelab::scenario::{parse_text, Scenario};
use ridelab::study::covariance::{covariance, random_road};
use std::f64::consts::PI;
use std::path::Path;

fn scenario(text: &str, run_index: u64) -> Scenario {
    let tree = parse_text(text).expect("valid TOML");
    Scenario::from_tree(tree, Path::new("."), "covariance-test", &[], run_index)
        .expect("valid scenario")
}

fn text(preset: &str, tracks: &str, speed: f64, extra: &str) -> String {
    format!(
        r#"schema_version = 1
seed = 11
[vehicle]
preset = "{preset}"
[road]
speed = {speed}
tracks = "{tracks}"
[road.profile]
type = "iso8608"
class = "C"
{extra}
[simulation]
duration = 2.0
output_rate = 500.0
"#
    )
}

/// σ²_y = ∫₀^∞ Σ_tracks |Σ_{c on track} H_{y,c}(f) e^{−j2πfτ_c}|² G(f) df with
/// G(f) = G_d(f/V)/V the filter road's one-sided temporal PSD, optionally times |Wk(f)|²,
/// by the trapezoidal rule in ln f over 10⁻⁴ … 10⁶ Hz (16 000 points; the road rate's
/// spectrum falls only as f⁻² above n_max·V, so its tail beyond 10⁴ Hz is still 0.7 %).
fn quadrature(s: &Scenario, outputs: &[(&str, bool)]) -> Vec<f64> {
    let lin = linearize(&s.model).expect("linear");
    let road = random_road(s).expect("random road");
    let set = road.left;
    let v = road.speed;
    // The road model in space (road/shaping.rs), not its time-domain realisation.
    let model = ShapingFilter::new(&set);
    let g = |f: f64| model.psd(f / v) / v;
    let wheels = s.model.wheel_positions();
    let independent = road.right.is_some();
    let track = |k: usize| usize::from(independent && wheels[k].1 == ridelab::road::Side::Right);
    let first = |t: usize| {
        (0..wheels.len())
            .filter(|&k| track(k) == t)
            .map(|k| wheels[k].0)
            .fold(f64::INFINITY, f64::min)
    };
    let idx: Vec<usize> = outputs
        .iter()
        .map(|(o, _)| lin.outputs.iter().position(|n| n == o).expect("channel"))
        .collect();
    let points = 16_000;
    let (lo, hi) = (1e-4f64.ln(), 1e6f64.ln());
    let h = (hi - lo) / (points - 1) as f64;
    let mut sums = vec![0.0; outputs.len()];
    for i in 0..points {
        let f = (lo + i as f64 * h).exp();
        let resp: Vec<Vec<Complex64>> = (0..wheels.len())
            .map(|c| lin.road_response(c, f).expect("not a pole"))
            .collect();
        let wk = Weighting::Wk.response(f).norm_sqr();
        let weight = if i == 0 || i == points - 1 { 0.5 } else { 1.0 };
        for (k, (&o, (_, weighted))) in idx.iter().zip(outputs).enumerate() {
            let mut total = 0.0;
            for t in 0..2 {
                let mut sum = Complex64::new(0.0, 0.0);
                for (c, r) in resp.iter().enumerate() {
                    if track(c) == t {
                        let tau = (wheels[c].0 - first(t)) / v;
                        sum += r[o] * Complex64::from_polar(1.0, -2.0 * PI * f * tau);
                    }
                }
                total += sum.norm_sqr();
            }
            let w = if *weighted { wk } else { 1.0 };
            sums[k] += weight * total * w * g(f) * f * h;
        }
    }
    sums.into_iter().map(f64::sqrt).collect()
}

/// Quarter car (no delay), full car with independent tracks (two Padé delays), half car,
/// and waviness 2.5 and 1.5 (the rational filter): every r.m.s. checked within 0.1 % of
/// the quadrature; the Padé change and the backward error are reported small.
#[test]
fn matches_the_frequency_domain_quadrature() {
    type Case<'a> = (&'a str, &'a str, &'a str, Vec<(&'a str, bool)>);
    let cases: Vec<Case> = vec![
        (
            "study002-quarter",
            "identical",
            "",
            vec![
                ("body.heave_acc", false),
                ("body.heave_acc", true),
                ("wheel.travel", false),
                ("wheel.tire_force", false),
                ("wheel.road_rate", false),
            ],
        ),
        (
            "study002-full",
            "independent",
            "",
            vec![
                ("body.heave_acc", false),
                ("body.heave_acc", true),
                ("body.pitch_acc", false),
                ("body.roll_acc", false),
                ("fl.travel", false),
                ("rr.travel", false),
                ("rl.tire_force", false),
                ("fr.body_acc", true),
            ],
        ),
        (
            "study002-half-pitch",
            "identical",
            "",
            vec![("body.pitch_acc", false), ("rear.travel", false)],
        ),
        // w ≠ 2: the rational (Oustaloup) shaping filter, 9 states per track.
        (
            "study002-full",
            "independent",
            "waviness = 2.5",
            vec![
                ("body.heave_acc", true),
                ("body.roll_acc", false),
                ("rl.travel", false),
                ("fl.tire_force", false),
            ],
        ),
        (
            "study002-quarter",
            "identical",
            "waviness = 1.5",
            vec![("body.heave_acc", false), ("wheel.tire_force", false)],
        ),
    ];
    for (preset, tracks, extra, outputs) in cases {
        let s = scenario(&text(preset, tracks, 25.0, extra), 0);
        let c = covariance(&s, 6).expect("covariance");
        assert!(c.residual < 1e-14, "{preset}: residual {}", c.residual);
        assert!(
            c.pade_change < 1e-3,
            "{preset}: Padé change {}",
            c.pade_change
        );
        assert!(c.linearity_error < 1e-9, "{preset}: {}", c.linearity_error);
        let q = quadrature(&s, &outputs);
        for ((name, weighted), expected) in outputs.iter().zip(q) {
            let key = format!("{name}.{}", if *weighted { "wk_rms" } else { "rms" });
            let got = c.metrics.get(&key).expect("metric");
            assert!(
                (got / expected - 1.0).abs() < 1e-3,
                "{preset} {key}: covariance {got} vs quadrature {expected}"
            );
        }
    }
}

/// Monte Carlo on roads drawn with the filter's own PSD: r.m.s. over 5–45 s of each of
/// 24 runs (own random stream each), the mean square averaged over the runs, against the
/// covariance: within 3 % and within the Monte Carlo's 99 % interval (widened by the 3 %).
/// The 1 000-run check of docs/validation.md is the example `covariance_vs_monte_carlo`.
#[test]
fn matches_monte_carlo_on_the_filter_road() {
    let extra = "spectrum = \"filter\"\nn_max = 1.0";
    let base = text("study002-quarter", "identical", 20.0, extra).replace(
        "duration = 2.0\noutput_rate = 500.0",
        "duration = 45.0\noutput_rate = 200.0",
    );
    let s0 = scenario(&base, 0);
    let c = covariance(&s0, 6).expect("covariance");
    let names = ["body.heave_acc", "wheel.travel", "wheel.tire_force"];
    let runs = 24;
    let mut ms = vec![Vec::new(); names.len()];
    for i in 0..runs {
        let s = scenario(&base, i);
        let r = ridelab::study::execute(&s).expect("run");
        let rec = &r.recording;
        let from = rec.t.iter().position(|&t| t >= 5.0).expect("long enough");
        for (k, n) in names.iter().enumerate() {
            let y = &rec.channel(n).expect("channel")[from..];
            ms[k].push(y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64);
        }
    }
    for (k, n) in names.iter().enumerate() {
        let mean = ms[k].iter().sum::<f64>() / runs as f64;
        let var = ms[k].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (runs - 1) as f64;
        let half = 2.807 * (var / runs as f64).sqrt(); // t(0.995, 23)
        let mc = mean.sqrt();
        let cov = c.metrics.get(&format!("{n}.rms")).expect("metric");
        let rel = cov / mc - 1.0;
        eprintln!(
            "{n}: covariance {cov:.6e}, Monte Carlo {mc:.6e} ({:+.2} %)",
            100.0 * rel
        );
        assert!(
            rel.abs() < 0.03,
            "{n}: covariance {cov} vs Monte Carlo {mc}"
        );
        let (lo, hi) = ((mean - half).max(0.0).sqrt(), (mean + half).sqrt());
        assert!(
            cov >= lo * 0.97 && cov <= hi * 1.03,
            "{n}: covariance {cov} outside the Monte Carlo interval [{lo}, {hi}]"
        );
    }
}

/// What the analysis cannot describe is refused with the key path.
#[test]
fn refusals_name_the_key() {
    let path = |t: &str| {
        let tree = parse_text(t).expect("valid TOML");
        let s = Scenario::from_tree(tree, Path::new("."), "x", &[], 0).expect("valid scenario");
        match covariance(&s, 6) {
            Err(ridelab::Error::Invalid { path, .. }) => path,
            other => panic!("expected a refusal, got {other:?}"),
        }
    };
    let q = text("study002-quarter", "identical", 20.0, "");
    assert_eq!(
        path(&q.replace("class = \"C\"", "class = \"C\"\nwaviness = 4.5")),
        "road.profile[0].waviness"
    );
    assert_eq!(
        path(&q.replace(
            "[road.profile]\ntype = \"iso8608\"\nclass = \"C\"",
            "[road.profile]\ntype = \"bump\"\nstart = 5.0\nlength = 1.0\nheight = 0.05"
        )),
        "road.profile"
    );
    assert_eq!(
        path(&q.replace(
            "speed = 20",
            "speed = { t = [0.0, 10.0], value = [10.0, 20.0] }"
        )),
        "road.speed"
    );
    assert_eq!(
        path(&q.replace(
            "preset = \"study002-quarter\"",
            "preset = \"study002-quarter\"\n[vehicle.corner_defaults.damper]\ntype = \"bilinear\"\nbump = 500.0\nrebound = 1500.0"
        )),
        "vehicle"
    );
    let e = covariance(&scenario(&q, 0), 13).expect_err("order 13");
    assert!(matches!(e, ridelab::Error::Invalid { ref path, .. } if path == "pade_order"));
}
