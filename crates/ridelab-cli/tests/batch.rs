//! End-to-end tests of `ridelab batch` and `ridelab montecarlo` on real processes: the
//! results do not depend on the thread count, a batch killed with SIGKILL part-way
//! continues from its journal to byte-identical files, a failed run is a row rather than
//! the end of the batch, and bad batch files are refused with the key path.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{ok, ridelab, root, stderr, Scratch};

/// A batch of the study 002 quarter car on class C roads, `runs` runs of `duration` s.
fn batch_file(dir: &Scratch, name: &str, runs: u64, duration: f64, extra: &str) -> PathBuf {
    let scenario = root().join("studies/model-comparison/quarter-random.toml");
    let text = format!(
        r#"schema_version = 1
name = "test"
scenario = "{}"
runs = {runs}
seed = 11
metrics = ["body.heave_acc.wk_rms", "wheel.tire_force.rel_rms", "wheel.travel.peak"]
[set]
"road.profile.class" = "C"
"simulation.duration" = {duration:?}
[[parameter]]
path = "vehicle.body.mass"
distribution = "normal"
mean = 300.0
std = 30.0
low = 200.0
high = 400.0
[[parameter]]
path = "vehicle.corner_defaults.damper.coefficient"
distribution = "log-uniform"
low = 600.0
high = 2400.0
{extra}"#,
        scenario.display()
    );
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const TABLES: [&str; 3] = ["batch.csv", "batch.parquet", "batch.json"];

fn same_files(a: &Path, b: &Path, names: &[&str]) {
    for n in names {
        let (x, y) = (
            std::fs::read(a.join(n)).unwrap(),
            std::fs::read(b.join(n)).unwrap(),
        );
        assert!(
            x == y,
            "{n} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn montecarlo_is_independent_of_threads_and_writes_its_statistics() {
    let s = Scratch::new("threads");
    let f = batch_file(&s, "b.toml", 24, 0.5, "");
    let (one, two) = (s.join("one"), s.join("two"));
    let f_s = f.to_str().unwrap();
    ok(&ridelab(&[
        "montecarlo",
        f_s,
        "--out",
        one.to_str().unwrap(),
        "--threads",
        "1",
    ]));
    ok(&ridelab(&[
        "montecarlo",
        f_s,
        "--out",
        two.to_str().unwrap(),
        "--threads",
        "2",
    ]));
    same_files(
        &one,
        &two,
        &[&TABLES[..], &["montecarlo.json", "statistics.csv"]].concat(),
    );
    let csv = std::fs::read_to_string(one.join("batch.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "run,vehicle.body.mass,vehicle.corner_defaults.damper.coefficient,status,body.heave_acc.wk_rms,wheel.tire_force.rel_rms,wheel.travel.peak,steps,rejected_steps,error"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 24);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], i.to_string());
        assert_eq!(r[3], "ok");
        let mass: f64 = r[1].parse().unwrap();
        let c: f64 = r[2].parse().unwrap();
        assert!((200.0..=400.0).contains(&mass) && (600.0..=2400.0).contains(&c));
    }
    // Runs drive different roads and cars: the comfort metric is not one number.
    let wk: Vec<f64> = rows.iter().map(|r| r[4].parse().unwrap()).collect();
    assert!(wk.iter().any(|w| (w - wk[0]).abs() > 1e-3 * wk[0]));
    // montecarlo.json's mean is the mean of the column.
    let mc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("montecarlo.json")).unwrap())
            .unwrap();
    let m = &mc["metrics"]["body.heave_acc.wk_rms"];
    let mean = wk.iter().sum::<f64>() / wk.len() as f64;
    assert!((m["mean"].as_f64().unwrap() - mean).abs() < 1e-12 * mean);
    assert_eq!(m["unit"], "m/s^2");
    let ci = m["mean_ci95"].as_array().unwrap();
    assert!(ci[0].as_f64().unwrap() < mean && mean < ci[1].as_f64().unwrap());
    for plot in ["histogram", "ecdf", "convergence"] {
        assert!(one
            .join(format!("plots/{plot}_body_heave_acc_wk_rms.svg"))
            .is_file());
    }
    assert!(std::fs::read_to_string(one.join("report.html"))
        .unwrap()
        .contains("<svg"));
    // No journal is left once the output is complete.
    assert!(!s.join(".one.journal").exists());
}

/// Counts complete journal lines.

#[test]
fn a_batch_killed_part_way_resumes_to_the_same_bytes() {
    let s = Scratch::new("kill");
    let runs = 120;
    let f = batch_file(&s, "b.toml", runs, 1.0, "");
    let f_s = f.to_str().unwrap();
    let whole = s.join("whole");
    ok(&ridelab(&[
        "batch",
        f_s,
        "--out",
        whole.to_str().unwrap(),
        "--threads",
        "2",
    ]));
    for threads in ["1", "2"] {
        let out = s.join(&format!("killed{threads}"));
        let journal = s.join(&format!(".killed{threads}.journal"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_ridelab"))
            .args([
                "batch",
                f_s,
                "--out",
                out.to_str().unwrap(),
                "--threads",
                "2",
            ])
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Kill it once about a third of the runs are journaled (header and columns are
        // two more lines).
        let t0 = Instant::now();
        while common::lines(&journal) < 2 + runs as usize / 3 {
            assert!(
                t0.elapsed() < Duration::from_secs(120),
                "the batch did not progress"
            );
            assert!(
                child.try_wait().unwrap().is_none(),
                "the batch finished before it could be killed"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        assert!(!out.exists(), "a killed batch left an output");
        let kept = common::lines(&journal) - 2;
        assert!(kept < runs as usize, "killed after the last run");
        let o = ridelab(&[
            "batch",
            f_s,
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
        ]);
        ok(&o);
        assert!(
            stderr(&o).contains("resumed from the journal"),
            "{}",
            stderr(&o)
        );
        same_files(&whole, &out, &TABLES);
        assert!(!journal.exists());
    }
}

#[test]
fn failed_runs_are_rows_and_bad_files_are_refused_with_their_key() {
    let s = Scratch::new("bad");
    // A spring drawn negative in about a third of the runs: those runs fail, the batch does not.
    let f = batch_file(
        &s,
        "neg.toml",
        8,
        0.2,
        "[[parameter]]\npath = \"vehicle.corner_defaults.spring.stiffness\"\ndistribution = \"uniform\"\nlow = -10000.0\nhigh = 20000.0\n",
    );
    let out = s.join("neg");
    ok(&ridelab(&[
        "batch",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    let csv = std::fs::read_to_string(out.join("batch.csv")).unwrap();
    let failed: Vec<&str> = csv.lines().filter(|l| l.contains(",failed,")).collect();
    let okays = csv.lines().filter(|l| l.contains(",ok,")).count();
    assert!(!failed.is_empty() && okays > 0, "{csv}");
    assert!(failed.iter().all(|l| l.contains("stiffness")), "{failed:?}");
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("batch.json")).unwrap()).unwrap();
    assert_eq!(meta["failed"].as_u64().unwrap() as usize, failed.len());

    let cases: &[(&str, &str, &[&str])] = &[
        (
            "distribution = \"log-uniform\"",
            "distribution = \"gauss\"",
            &["parameter[1].distribution", "uniform", "lognormal"],
        ),
        ("std = 30.0\n", "", &["parameter[0].std", "missing"]),
        (
            "mean = 300.0\n",
            "mean = 300.0\nmedian = 3.0\n",
            &["parameter[0].median", "not a parameter of `normal`"],
        ),
        ("low = 600.0", "low = 2400.0", &["parameter[1]", "low"]),
        ("runs = 8", "runs = 0", &["runs", "1 to"]),
        (
            "\"wheel.travel.peak\"",
            "\"wheel.travle.*\"",
            &["metrics", "wheel.travle.*", "matches no metric"],
        ),
        (
            "path = \"vehicle.body.mass\"",
            "path = \"vehicle.body.mas\"",
            &["vehicle.body.mas"],
        ),
    ];
    let good = std::fs::read_to_string(&f).unwrap();
    for (from, to, wants) in cases {
        assert!(good.contains(from), "{from}");
        let bad = s.join("bad.toml");
        std::fs::write(&bad, good.replacen(from, to, 1)).unwrap();
        let o = ridelab(&[
            "batch",
            bad.to_str().unwrap(),
            "--out",
            s.join("x").to_str().unwrap(),
        ]);
        assert!(!o.status.success());
        let e = stderr(&o);
        assert_eq!(e.lines().count(), 1, "one line: {e}");
        assert!(e.contains("bad.toml"), "names the file: {e}");
        for w in *wants {
            assert!(e.contains(w), "`{to}`: wanted `{w}` in: {e}");
        }
        assert!(!s.join("x").exists());
    }

    // A journal left by another batch is not resumed.
    let out = s.join("other");
    let journal = s.join(".other.journal");
    let other = batch_file(&s, "other.toml", 8, 0.3, "");
    std::fs::write(&journal, b"").unwrap();
    // An empty journal is simply started.
    ok(&ridelab(&[
        "batch",
        other.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    // A journal of another batch (killed part-way) put where `other` would look.
    let f3 = batch_file(&s, "other3.toml", 400, 0.4, "");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ridelab"))
        .args([
            "batch",
            f3.to_str().unwrap(),
            "--out",
            s.join("o3").to_str().unwrap(),
        ])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let j3 = s.join(".o3.journal");
    let t0 = Instant::now();
    while common::lines(&j3) < 4 && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    std::fs::rename(&j3, s.join(".o4.journal")).unwrap();
    let o = ridelab(&[
        "batch",
        other.to_str().unwrap(),
        "--out",
        s.join("o4").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("belongs to another batch"),
        "{}",
        stderr(&o)
    );
    assert!(
        s.join(".o4.journal").exists(),
        "the other batch's journal is kept"
    );
}
