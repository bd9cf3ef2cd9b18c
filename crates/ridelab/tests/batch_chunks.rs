//! A batch run in chunks elsewhere equals the batch run here: the plan survives its
//! payload (same fingerprint, draws and scenarios), a chunk's Arrow table decodes to the
//! outcomes bit for bit (failed runs included), and chunks placed into a session in any
//! order, some twice, some resumed from a journal, give the rows of `batch::run`.
#![allow(clippy::unwrap_used)]

use ridelab::study::batch::journal::RunRecord;
use ridelab::study::batch::{self, chunk, BatchOptions, BatchPlan, BatchSpec, Session};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ridelab-chunks-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A batch of the random-road quarter car in which some runs fail (a body mass drawn
/// below zero).
fn plan(tag: &str, runs: u64) -> BatchPlan {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../studies/model-comparison/quarter-random.toml")
        .canonicalize()
        .unwrap();
    let text = format!(
        r#"schema_version = 1
scenario = "{}"
runs = {runs}
seed = 11
metrics = ["body.*", "wheel.tire_force.rel_rms"]
[set]
"simulation.duration" = 0.3
[[parameter]]
path = "vehicle.body.mass"
distribution = "normal"
mean = 200.0
std = 200.0
[[parameter]]
path = "vehicle.corner_defaults.damper.coefficient"
distribution = "log-uniform"
low = 500.0
high = 4000.0
"#,
        scenario.display()
    );
    let f = dir(tag).join("b.toml");
    std::fs::write(&f, text).unwrap();
    let spec: BatchSpec = ridelab::study::load(&f).unwrap();
    BatchPlan::new(spec, &f).unwrap()
}

/// A row without its wall time, which no two runs share.
fn timeless(rows: &[RunRecord]) -> Vec<RunRecord> {
    rows.iter()
        .map(|r| RunRecord {
            wall_s: 0.0,
            ..r.clone()
        })
        .collect()
}

fn local(plan: &BatchPlan) -> batch::BatchResult {
    let stop = AtomicBool::new(false);
    batch::run(
        plan,
        &BatchOptions {
            journal: None,
            stop: &stop,
            on_done: &|_, _| {},
        },
    )
    .unwrap()
}

#[test]
fn a_plan_survives_its_payload_and_a_changed_payload_is_refused() {
    let p = plan("payload", 8);
    let text = p.to_payload().unwrap();
    let q = BatchPlan::from_payload(&text).unwrap();
    assert_eq!(p.fingerprint(), q.fingerprint());
    for i in 0..8 {
        assert_eq!(p.draw(i), q.draw(i));
    }
    let a = batch::run_one(&p, 3);
    let b = batch::run_one(&q, 3);
    assert_eq!(timeless(&[a.record]), timeless(&[b.record]));
    assert_eq!(a.kept, b.kept);
    // Another base scenario (a number changed in transit) is another batch.
    let changed = text.replacen("0.3", "0.31", 1);
    assert_ne!(changed, text);
    let e = BatchPlan::from_payload(&changed).unwrap_err().to_string();
    assert!(e.contains("different ridelab builds"), "{e}");
    let e = BatchPlan::from_payload("{}").unwrap_err().to_string();
    assert!(e.contains("not a ridelab batch payload"), "{e}");
}

#[test]
fn a_chunk_table_decodes_to_its_outcomes_bit_for_bit() {
    let p = plan("codec", 12);
    let runs: Vec<u64> = vec![9, 0, 4, 11, 2, 7, 1, 10, 3, 8, 5, 6];
    let outcomes = chunk::run_chunk(&p, &runs).unwrap();
    assert!(
        outcomes.iter().any(|o| o.record.error.is_some()),
        "no run failed"
    );
    assert!(
        outcomes.iter().any(|o| o.record.error.is_none()),
        "every run failed"
    );
    assert_eq!(
        outcomes.iter().map(|o| o.record.run).collect::<Vec<_>>(),
        runs
    );
    let bytes = chunk::encode(&p, &outcomes).unwrap();
    assert_eq!(chunk::decode(&p, &bytes).unwrap(), outcomes);
    // Not a stream, a stream of another batch, a run outside the batch: refused.
    assert!(chunk::decode(&p, b"not arrow").is_err());
    let other = plan("codec-other", 12);
    let fewer = {
        let f = other.file.clone();
        let text = std::fs::read_to_string(&f)
            .unwrap()
            .split("[[parameter]]")
            .take(2)
            .collect::<Vec<_>>()
            .join("[[parameter]]");
        std::fs::write(&f, text).unwrap();
        BatchPlan::new(ridelab::study::load(&f).unwrap(), &f).unwrap()
    };
    let theirs = chunk::encode(&fewer, &chunk::run_chunk(&fewer, &[1]).unwrap()).unwrap();
    let e = chunk::decode(&p, &theirs).unwrap_err().to_string();
    assert!(e.contains("not this batch's"), "{e}");
    assert!(chunk::run_chunk(&p, &[12]).is_err());
}

#[test]
fn chunks_in_any_order_some_twice_some_resumed_give_the_local_rows() {
    let p = plan("session", 23);
    let want = local(&p);
    assert!(want.complete && want.failed() > 0);
    let journal = dir("session-journal").join("j");
    // First driver: places two chunks, one of them twice, then dies.
    let mut s = Session::open(&p, Some(&journal)).unwrap();
    let pending: Vec<u64> = s.pending().collect();
    assert_eq!(pending.len(), 23);
    let chunks: Vec<&[u64]> = pending.chunks(5).collect();
    for (c, new) in [(chunks[3], 5), (chunks[0], 5), (chunks[3], 0)] {
        let bytes = chunk::encode(&p, &chunk::run_chunk(&p, c).unwrap()).unwrap();
        let placed = chunk::decode(&p, &bytes)
            .unwrap()
            .into_iter()
            .map(|o| s.add(&p, o).unwrap())
            .filter(|&added| added)
            .count();
        assert_eq!(placed, new);
    }
    assert_eq!(s.finished(), 10);
    drop(s);
    // Second driver: resumes, runs only what is left, in reverse chunk order.
    let mut s = Session::open(&p, Some(&journal)).unwrap();
    assert_eq!(s.resumed(), 10);
    let left: Vec<u64> = s.pending().collect();
    assert_eq!(left.len(), 13);
    assert!(left
        .iter()
        .all(|r| !(0..5).contains(r) && !(15..20).contains(r)));
    for c in left.chunks(4).rev() {
        for o in chunk::run_chunk(&p, c).unwrap() {
            assert!(s.add(&p, o).unwrap());
        }
    }
    let got = s.finish().unwrap();
    assert!(got.complete);
    assert_eq!(got.metrics, want.metrics);
    assert_eq!(timeless(&got.rows), timeless(&want.rows));
    assert_eq!(
        batch::table::to_csv(&got),
        batch::table::to_csv(&want),
        "batch.csv differs"
    );
    // A row of a run outside the batch is an error, not a silent row.
    let mut s = Session::open(&p, None).unwrap();
    let mut o = batch::run_one(&p, 0);
    o.record.run = 23;
    assert!(s.add(&p, o).is_err());
}
