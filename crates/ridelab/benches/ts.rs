//! Criterion benches of the T-S layer (docs/performance.md, "Takagi–Sugeno") on
//! studies/halfcar-mr-ts/model.toml: building the 16-rule model from the vehicle, one
//! nonlinear run and one validation case (the vehicle and its T-S model side by side,
//! 5 s each at rtol 1e-10), and, with the `lmi` feature, the H∞ PDC synthesis (17 LMIs
//! of order 18, and the 137 of the all-pairs form).

use criterion::{criterion_group, criterion_main, Criterion};
use ridelab::fuzzy::takagi_sugeno::build;
use ridelab::ts::study::VehicleTsStudy;
use ridelab::ts::validate::{envelope_bounds, validate_case};
use std::hint::black_box;
use std::path::Path;

fn study() -> VehicleTsStudy {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../studies/halfcar-mr-ts/model.toml");
    let tree = match ridelab::scenario::read_tree(&file) {
        Ok(t) => t,
        Err(e) => panic!("{e}"),
    };
    match VehicleTsStudy::load(tree, &file) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn ts(c: &mut Criterion) {
    let st = study();
    let mut g = c.benchmark_group("ts");
    g.sample_size(10);
    g.bench_function("build_16_rules", |b| {
        b.iter(|| build(black_box(&st.model)).map(|t| t.rules.len()))
    });
    let bump = &st.cases[0].1.model;
    // The nonlinear vehicle alone, 5 s on the bump under the command sweep (what
    // bench/scipy/bench_ts_halfcar.py times with solve_ivp): envelope_bounds makes exactly
    // one such run (1 kHz output).
    g.bench_function("nonlinear_bump_5s", |b| {
        b.iter(|| envelope_bounds(&[black_box(bump)], &st.model, &st.command0, 5.0, 0.25))
    });
    g.bench_function("validate_bump_2x5s", |b| {
        b.iter(|| {
            validate_case(bump, &st.model, &st.system, &st.command0, 5.0, 500.0).map(|r| r.t.len())
        })
    });
    #[cfg(feature = "lmi")]
    {
        use ridelab::fuzzy::takagi_sugeno::TsModel;
        use ridelab::lmi::{synthesize, PdcProblem, PdcSpec, Performance, SdpSettings};
        let mut bounds = st.bounds.clone();
        let names: Vec<String> = st.model.premises().into_iter().map(|p| p.name).collect();
        for (j, n) in names.iter().enumerate() {
            if n.ends_with(".epsilon") {
                bounds[j] = (-7700.0, -20.0);
            }
        }
        let design = match st.model.clone().with_bounds(&bounds) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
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
        // Each state's typical magnitude (its unit where it is a few of them).
        let scale = vec![0.05; dts.states.len()];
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
        // The form a model with premise-dependent B takes: every rule's B scaled by
        // 1 + 10⁻³·i, so no two agree and all 136 pair LMIs are listed (the half car's
        // own B is common and needs only the 16 diagonal ones).
        let mut pairs = dts.clone();
        for (i, r) in pairs.rules.iter_mut().enumerate() {
            r.b *= 1.0 + 1e-3 * i as f64;
        }
        g.bench_function("synthesize_hinf_halfcar_136_pairs", |b| {
            b.iter(|| synthesize(&pairs, black_box(&spec)).map(|d| d.gamma))
        });
    }
    g.finish();
}

criterion_group!(benches, ts);
criterion_main!(benches);
