//! End-to-end tests of `ridelab optimize` on real processes: a CMA-ES optimisation killed
//! with SIGKILL part-way continues from its journal to byte-identical tables, its
//! best.toml runs as a scenario and reproduces the best objective, and an NSGA-II study
//! writes its Pareto front and plot.
#![allow(clippy::unwrap_used)]

mod common;
use common::{lines, ok, ridelab, root, stderr, Scratch};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn study(s: &Scratch, name: &str, body: &str) -> PathBuf {
    let text = format!(
        "schema_version = 1\nname = \"t\"\nscenario = \"{}\"\nseed = 3\n[set]\n\"road.profile.class\" = \"C\"\n\"simulation.duration\" = 2.0\n{body}",
        root().join("studies/model-comparison/quarter-random.toml").display()
    );
    let p = s.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const DAMPER: &str = r#"
[[parameter]]
path = "vehicle.corner_defaults.damper.coefficient"
low = 200.0
high = 8000.0
scale = "log"
[optimize]
objective = "body.heave_acc.wk_rms + 0.5 * wheel.tire_force.rel_rms"
constraints = ["wheel.travel.peak <= 0.08"]
max_evaluations = 90
"#;

const TABLES: [&str; 4] = [
    "evaluations.csv",
    "evaluations.parquet",
    "convergence.csv",
    "best.toml",
];

#[test]
fn a_killed_optimisation_resumes_to_the_same_tables_and_its_best_design_runs() {
    let s = Scratch::new("optimize-kill");
    let f = study(&s, "o.toml", DAMPER);
    let f_s = f.to_str().unwrap();
    let whole = s.join("whole");
    let o = ridelab(&["optimize", f_s, "--out", whole.to_str().unwrap()]);
    ok(&o);
    assert!(
        stderr(&o).contains("best: body.heave_acc.wk_rms + 0.5 * wheel.tire_force.rel_rms = "),
        "{}",
        stderr(&o)
    );
    for n in [
        "optimization.json",
        "report.html",
        "plots/convergence.svg",
        "plots/convergence.png",
    ] {
        assert!(whole.join(n).exists(), "{n}");
    }
    let out = s.join("killed");
    let journal = s.join(".killed.journal");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ridelab"))
        .args([
            "optimize",
            f_s,
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
        ])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while lines(&journal) < 2 + 30 {
        assert!(t0.elapsed() < Duration::from_secs(120), "no progress");
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before it could be killed"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!out.exists());
    let o = ridelab(&[
        "optimize",
        f_s,
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    ok(&o);
    assert!(stderr(&o).contains("from the journal"), "{}", stderr(&o));
    for n in TABLES {
        assert_eq!(
            std::fs::read(whole.join(n)).unwrap(),
            std::fs::read(out.join(n)).unwrap(),
            "{n} differs"
        );
    }
    assert!(!journal.exists());
    // best.toml is a scenario: run, it gives the best evaluation's metrics.
    let doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(whole.join("optimization.json")).unwrap()).unwrap();
    let best = &doc["best"];
    let run_out = s.join("best-run");
    ok(&ridelab(&[
        "run",
        whole.join("best.toml").to_str().unwrap(),
        "--out",
        run_out.to_str().unwrap(),
    ]));
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run_out.join("metrics.json")).unwrap()).unwrap();
    let wk = m["metrics"]["body.heave_acc.wk_rms"].as_f64().unwrap();
    assert_eq!(Some(wk), best["metrics"]["body.heave_acc.wk_rms"].as_f64());
    assert!(best["feasible"].as_bool().unwrap());
    assert!(best["metrics"]["wheel.travel.peak"].as_f64().unwrap() <= 0.08);
    // The baseline is the scenario's own damper, worse than the best.
    assert_eq!(
        doc["baseline"]["parameters"]["vehicle.corner_defaults.damper.coefficient"],
        1200.0
    );
    assert!(doc["baseline"]["objectives"][0].as_f64() > best["objectives"][0].as_f64());
}

#[test]
fn nsga2_writes_its_front_and_bad_studies_are_refused() {
    let s = Scratch::new("optimize-nsga");
    let body = r#"
[[parameter]]
path = "vehicle.corner_defaults.spring.stiffness"
low = 8000.0
high = 60000.0
scale = "log"
[[parameter]]
path = "vehicle.corner_defaults.damper.coefficient"
low = 200.0
high = 8000.0
scale = "log"
[optimize]
method = "nsga2"
objectives = ["body.heave_acc.wk_rms", "wheel.tire_force.rel_rms"]
constraints = ["wheel.travel.peak <= 0.08"]
population = 12
max_evaluations = 48
"#;
    let f = study(&s, "p.toml", body);
    let out = s.join("p");
    ok(&ridelab(&[
        "optimize",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    let front = std::fs::read_to_string(out.join("pareto.csv")).unwrap();
    assert!(front.starts_with("evaluation,vehicle.corner_defaults.spring.stiffness,vehicle.corner_defaults.damper.coefficient,\"body.heave_acc.wk_rms\",\"wheel.tire_force.rel_rms\"\n"), "{front}");
    assert!(front.lines().count() >= 3);
    assert!(out.join("plots/pareto.svg").exists() && !out.join("best.toml").exists());
    let bad = study(
        &s,
        "bad.toml",
        &DAMPER.replace("wheel.travel.peak <= 0.08", "wheel.travel.peak = 0.08"),
    );
    let o = ridelab(&[
        "optimize",
        bad.to_str().unwrap(),
        "--out",
        s.join("bad").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("bad.toml") && e.contains("optimize.constraints[0]") && e.contains("<= value"),
        "{e}"
    );
}
