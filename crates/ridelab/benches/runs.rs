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

criterion_group!(benches, runs);
criterion_main!(benches);
