//! Criterion benches of the batch engine (docs/performance.md, "Batches"): 200 runs of
//! the study 002 quarter car on class C roads (`studies/montecarlo/quarter-class-c.toml`,
//! 5 s each, every run building its scenario and synthesising its own road), once in
//! memory and once journaled to a file, on rayon's default pool. Per-run cost is the
//! median divided by 200; the 10^5-run Monte Carlo of issue 11 is that times 10^5.

use criterion::{criterion_group, criterion_main, Criterion};
use ridelab::study::batch::{self, BatchOptions, BatchPlan, BatchSpec};
use std::hint::black_box;
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn plan(runs: u64) -> BatchPlan {
    let f =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../studies/montecarlo/quarter-class-c.toml");
    let mut spec: BatchSpec = match ridelab::study::load(&f) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    spec.runs = runs;
    match BatchPlan::new(spec, &f) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    }
}

fn batches(c: &mut Criterion) {
    let p = plan(200);
    let stop = AtomicBool::new(false);
    let mut g = c.benchmark_group("batch");
    g.sample_size(10);
    g.bench_function("quarter_class_c_200x5s_memory", |b| {
        b.iter(|| {
            let r = batch::run(
                &p,
                &BatchOptions {
                    journal: None,
                    stop: &stop,
                    on_done: &|_, _| {},
                },
            );
            black_box(r.map(|r| r.rows.len()))
        })
    });
    let journal =
        std::env::temp_dir().join(format!("ridelab-bench-journal-{}", std::process::id()));
    g.bench_function("quarter_class_c_200x5s_journaled", |b| {
        b.iter(|| {
            let _ = std::fs::remove_file(&journal);
            let r = batch::run(
                &p,
                &BatchOptions {
                    journal: Some(&journal),
                    stop: &stop,
                    on_done: &|_, _| {},
                },
            );
            black_box(r.map(|r| r.rows.len()))
        })
    });
    let _ = std::fs::remove_file(&journal);
    g.finish();
}

criterion_group!(benches, batches);
criterion_main!(benches);
