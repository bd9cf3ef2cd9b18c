//! Criterion benches of the T-S layer (docs/performance.md, "Takagi–Sugeno"): building the
//! 16-rule model, one validation case (the nonlinear model and its T-S model side by side,
//! 5 s each at rtol 1e-10), and, with the `lmi` feature, the H∞ PDC synthesis of
//! studies/halfcar-mr-ts (17 LMIs of order 18).

use criterion::{criterion_group, criterion_main, Criterion};
use ridelab::fuzzy::halfcar_mr::HalfCarMr;
use ridelab::fuzzy::takagi_sugeno::build;
use ridelab::fuzzy::ts_validation::{envelope_bounds, validate, TestInput};
use std::hint::black_box;

fn model() -> HalfCarMr {
    let mut m = HalfCarMr::study002_substitute();
    // The study file's envelope sectors (ts build), rounded.
    m.bounds = [
        (-1641.0, 2282.0),
        (-5101.0, 0.0),
        (-1837.0, 2261.0),
        (-4912.0, 0.0),
    ];
    m
}

fn ts(c: &mut Criterion) {
    let m = model();
    let mut g = c.benchmark_group("ts");
    g.sample_size(10);
    g.bench_function("build_16_rules", |b| {
        b.iter(|| build(black_box(&m)).map(|t| t.rules.len()))
    });
    let sys = match build(&m) {
        Ok(s) => s,
        Err(e) => panic!("build: {e}"),
    };
    let bump = TestInput::Bump {
        height: 0.04,
        t_front: 0.5,
        t_rear: 3.0,
        width: 0.25,
    };
    // The nonlinear model alone, 5 s on the bump (what bench/scipy/bench_ts_halfcar.py
    // times with solve_ivp): envelope_bounds makes exactly one such run (1 kHz output).
    g.bench_function("nonlinear_bump_5s", |b| {
        b.iter(|| envelope_bounds(&m, &m, std::slice::from_ref(black_box(&bump)), 5.0, 0.25))
    });
    g.bench_function("validate_bump_2x5s", |b| {
        b.iter(|| validate(&m, &sys, black_box(&bump), 5.0, 500.0).map(|r| r.t.len()))
    });
    #[cfg(feature = "lmi")]
    {
        use ridelab::lmi::{synthesize, PdcProblem, PdcSpec, Performance, SdpSettings};
        let mut design = m.clone();
        design.bounds[1] = (-7700.0, -20.0);
        design.bounds[3] = (-7700.0, -20.0);
        let dts = match build(&design) {
            Ok(s) => s,
            Err(e) => panic!("build: {e}"),
        };
        let outputs: Vec<(String, f64)> = [
            ("body.heave_acc", 1.0),
            ("body.pitch_acc", 1.0),
            ("front.travel", 10.0),
            ("rear.travel", 10.0),
        ]
        .iter()
        .map(|(n, w)| (n.to_string(), *w))
        .collect();
        let perf = match Performance::from_outputs(&design, &dts, &outputs) {
            Ok(p) => p,
            Err(e) => panic!("performance: {e}"),
        };
        // The envelope peaks of the study's passive runs, rounded.
        let scale = vec![
            0.021, 0.017, 0.046, 0.044, 0.25, 0.18, 0.77, 0.74, 0.01, 0.01, 0.71, 0.71,
        ];
        let spec = PdcSpec {
            problem: PdcProblem::Hinf,
            decay_rate: 0.0,
            performance: Some(perf),
            input_bound: None,
            margin: None,
            state_scale: Some(scale),
            fixed_gamma: None,
            refine_gamma: true,
            settings: SdpSettings::default(),
        };
        g.bench_function("synthesize_hinf_halfcar", |b| {
            b.iter(|| synthesize(&dts, black_box(&spec)).map(|d| d.gamma))
        });
    }
    g.finish();
}

criterion_group!(benches, ts);
criterion_main!(benches);
