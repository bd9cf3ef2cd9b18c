//! Criterion benches of whole runs (docs/performance.md). Each case is a scenario file
//! under studies/bench/ (or a study scenario), loaded once; the timed part is one
//! complete run (integration + output sampling), not parsing.

use criterion::{criterion_group, criterion_main, Criterion};
use ridelab::scenario::Scenario;
use std::hint::black_box;
use std::path::Path;

fn load(rel: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel);
    match Scenario::from_file(&p, &[]) {
        Ok(s) => s,
        Err(e) => panic!("{rel}: {e}"),
    }
}

fn runs(c: &mut Criterion) {
    let cases = [
        ("quarter_10s_dopri5", load("studies/bench/quarter-10s.toml")),
        ("full_10s_dopri5", load("studies/bench/full-10s.toml")),
        (
            "quarter_10s_rk4_1ms",
            load("studies/bench/quarter-10s.toml"),
        ),
        (
            "full_random_10s_dopri5",
            load("studies/model-comparison/full-random.toml"),
        ),
    ];
    let mut g = c.benchmark_group("run");
    g.sample_size(30);
    for (name, s) in &cases {
        let s = if name.contains("rk4") {
            rk4_variant(s)
        } else {
            None
        }
        .unwrap_or_else(|| clone_scenario(s));
        g.bench_function(*name, |b| b.iter(|| black_box(s.run().expect("run"))));
    }
    g.finish();
}

fn clone_scenario(s: &Scenario) -> Scenario {
    match Scenario::from_tree(s.tree.clone(), &s.base_dir, &s.name, &[], 0) {
        Ok(x) => x,
        Err(e) => panic!("{e}"),
    }
}

/// The same scenario with fixed-step RK4 at 1 ms (outputs at 1 kHz).
fn rk4_variant(s: &Scenario) -> Option<Scenario> {
    let mut t = s.tree.clone();
    if let Some(sim) = t.get_mut("simulation").and_then(|v| v.as_table_mut()) {
        sim.remove("rtol");
        sim.remove("atol");
        sim.insert("integrator".into(), toml::Value::String("rk4".into()));
        sim.insert("step".into(), toml::Value::Float(1e-3));
    }
    Scenario::from_tree(t, &s.base_dir, &s.name, &[], 0).ok()
}

/// MR damper cases: the explicit and the linearly implicit method on the same stiff
/// problems at the same tolerance (docs/performance.md, "Stiff MR hysteresis").
fn mr(c: &mut Criterion) {
    use ridelab::analysis::{characterize, SineTest};
    use ridelab::scenario::schema::DamperSpec;
    use ridelab::scenario::{build, deserialize_located, expand_damper_table, parse_text};
    use ridelab::sim::{Dopri5Settings, Method};
    let mut v = parse_text("preset = \"spencer1997\"").expect("toml");
    expand_damper_table(&mut v, "damper").expect("preset");
    let spec: DamperSpec = deserialize_located(v).expect("damper");
    let damper = build::damper(&spec, "damper").expect("damper");
    let test = SineTest {
        frequency: 2.5,
        amplitude: 0.015,
        cycles: 3.0,
        sample_rate: 2000.0,
    };
    let set = Dopri5Settings {
        rtol: 1e-6,
        atol: 1e-10,
        max_step: 0.008,
    };
    let mut g = c.benchmark_group("mr");
    g.sample_size(20);
    for (name, m) in [
        ("spencer_loops_dopri5", Method::Dopri5(set)),
        ("spencer_loops_rosenbrock", Method::Rosenbrock(set)),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(characterize(damper.as_ref(), &test, &[0.0, 2.25], m).expect("run"))
            })
        });
    }
    let sedan = load("studies/fullcar-mr-fuzzy/sedan-mr.toml");
    for (name, integ, stiff) in [
        ("sedan_study001_dopri5", "dopri5", false),
        ("sedan_study001_rosenbrock", "rosenbrock", false),
        ("sedan_spencer_dopri5", "dopri5", true),
        ("sedan_spencer_rosenbrock", "rosenbrock", true),
    ] {
        let mut o = vec![(
            "simulation.integrator".to_string(),
            toml::Value::String(integ.into()),
        )];
        if stiff {
            o.push((
                "vehicle.corner_defaults.damper".into(),
                parse_text("preset = \"spencer1997\"\nforce_scale = 0.555").expect("toml"),
            ));
            o.push(("control.command".into(), toml::Value::Float(1.125)));
        }
        let s = match Scenario::from_tree(sedan.tree.clone(), &sedan.base_dir, &sedan.name, &o, 0) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        g.bench_function(name, |b| b.iter(|| black_box(s.run().expect("run"))));
    }
    g.finish();
}

/// Streamed against in-memory runs of the 10 s full car (docs/performance.md, "Long
/// runs"): the recording plus `summarize`, the online metrics alone, and the online
/// metrics with the CSV or the Parquet writer (to `io::sink`, so no disk in the timing).
fn stream(c: &mut Criterion) {
    use ridelab::sim::timeseries::{TimeseriesCsv, TimeseriesParquet};
    use ridelab::sim::{Plant, SampleSink};
    struct Nothing;
    impl SampleSink for Nothing {
        fn sample(&mut self, _t: f64, _y: &[f64]) -> ridelab::Result<()> {
            Ok(())
        }
    }
    let s = load("studies/bench/full-10s.toml");
    let ch = s.model.channels().to_vec();
    let mut g = c.benchmark_group("stream");
    g.sample_size(20);
    g.bench_function("full_10s_recording_and_metrics", |b| {
        b.iter(|| black_box(ridelab::study::execute(&s).expect("run").metrics.len()))
    });
    g.bench_function("full_10s_online_metrics", |b| {
        b.iter(|| black_box(ridelab::study::execute_into(&s, &mut Nothing).expect("run")))
    });
    g.bench_function("full_10s_online_metrics_csv", |b| {
        b.iter(|| {
            let mut w = TimeseriesCsv::new(std::io::sink(), &ch, &s.output, "bench").expect("csv");
            let r = ridelab::study::execute_into(&s, &mut w).expect("run");
            w.finish().expect("flush");
            black_box(r)
        })
    });
    g.bench_function("full_10s_online_metrics_parquet", |b| {
        b.iter(|| {
            let mut w = TimeseriesParquet::new(std::io::sink(), &ch, &s.output, &[], "bench")
                .expect("parquet");
            let r = ridelab::study::execute_into(&s, &mut w).expect("run");
            w.finish().expect("footer");
            black_box(r)
        })
    });
    g.finish();
}

/// The covariance analysis of the shipped random-road scenarios (docs/performance.md,
/// "Covariance analysis"): one solve, Padé order 6 (its p + 2 check included).
fn covariance(c: &mut Criterion) {
    let mut g = c.benchmark_group("covariance");
    g.sample_size(30);
    for (name, rel) in [
        (
            "quarter_random",
            "studies/model-comparison/quarter-random.toml",
        ),
        ("full_random", "studies/model-comparison/full-random.toml"),
    ] {
        let s = load(rel);
        g.bench_function(name, |b| {
            b.iter(|| black_box(ridelab::study::covariance::covariance(&s, 6).expect("linear")))
        });
    }
    g.finish();
}

/// Whole MPC runs (a QP per 5 ms sample): the quarter car without and with 0.2 s preview
/// (4 s, 800 QPs) and the full car's four actuators with preview (10 s, 2 000 QPs of 160
/// forces).
fn mpc(c: &mut Criterion) {
    let mut g = c.benchmark_group("mpc");
    g.sample_size(10);
    for (name, rel) in [
        ("quarter_4s", "studies/active-quarter-car/mpc.toml"),
        (
            "quarter_preview_4s",
            "studies/active-quarter-car/mpc-preview.toml",
        ),
        ("full_random_10s", "studies/active-full-car/mpc.toml"),
        (
            "full_random_preview_10s",
            "studies/active-full-car/mpc-preview.toml",
        ),
    ] {
        let s = load(rel);
        g.bench_function(name, |b| b.iter(|| black_box(s.run().expect("run"))));
    }
    g.finish();
}

criterion_group!(benches, runs, mr, stream, covariance, mpc);
criterion_main!(benches);
