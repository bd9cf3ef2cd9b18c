//! Optimisation on the study 002 quarter car with a fixed road seed: CMA-ES and
//! Nelder–Mead find the damper coefficient that minimises the Wk-weighted body
//! acceleration under a travel limit to within 2 % of a dense scan's minimiser; a killed
//! optimisation resumed from its journal ends exactly as an uninterrupted one; NSGA-II's
//! front is non-dominated and feasible; bad files are refused by key.
#![allow(clippy::unwrap_used)]

use ridelab::study::optimize::{
    optimize, OptimizeOptions, OptimizePlan, OptimizeResult, OptimizeSpec,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ridelab-opt-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scenario() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../studies/model-comparison/quarter-random.toml")
        .canonicalize()
        .unwrap()
        .display()
        .to_string()
}

const DAMPER: &str = r#"
[[parameter]]
path = "vehicle.corner_defaults.damper.coefficient"
low = 200.0
high = 8000.0
scale = "log"
"#;

fn write(tag: &str, body: &str) -> PathBuf {
    let f = dir(tag).join("o.toml");
    let text = format!(
        "schema_version = 1\nscenario = \"{}\"\nseed = 7\n[set]\n\"road.profile.class\" = \"C\"\n\"simulation.duration\" = 4.0\n{body}",
        scenario()
    );
    std::fs::write(&f, text).unwrap();
    f
}

fn plan(tag: &str, body: &str) -> OptimizePlan {
    let f = write(tag, body);
    let spec: OptimizeSpec = ridelab::study::load(&f).unwrap();
    OptimizePlan::new(spec, &f).unwrap()
}

fn run(p: &OptimizePlan, journal: Option<&Path>, stop_after: Option<u64>) -> OptimizeResult {
    let stop = AtomicBool::new(false);
    let on = |used: u64, _: u64, _: Option<f64>, _: u64| {
        if stop_after.is_some_and(|n| used >= n) {
            stop.store(true, Ordering::Relaxed);
        }
    };
    optimize(
        p,
        &OptimizeOptions {
            journal,
            stop: &stop,
            on_progress: &on,
            evaluate: None,
        },
    )
    .unwrap()
}

fn best_coefficient(p: &OptimizePlan, r: &OptimizeResult) -> f64 {
    let b = r.best.unwrap();
    assert!(r.fitness[b].feasible());
    let c = r.evaluations.rows[b].params[0];
    // The best row's metrics are those of its own scenario run alone.
    let alone = ridelab::study::execute(&p.batch.scenario_with(0, &[c]).unwrap()).unwrap();
    assert_eq!(
        Some(r.fitness[b].objectives[0]),
        alone.metrics.get("body.heave_acc.wk_rms")
    );
    c
}

/// The minimiser of the objective over a geometric grid of `n` coefficients, among
/// those that meet the travel limit.
fn scan(p: &OptimizePlan, n: usize) -> f64 {
    use rayon::prelude::*;
    let grid: Vec<f64> = (0..n)
        .map(|i| 200.0 * 40f64.powf(i as f64 / (n - 1) as f64))
        .collect();
    let values: Vec<(f64, f64, f64)> = grid
        .par_iter()
        .map(|&c| {
            let r = ridelab::study::execute(&p.batch.scenario_with(0, &[c]).unwrap()).unwrap();
            (
                c,
                r.metrics.get("body.heave_acc.wk_rms").unwrap(),
                r.metrics.get("wheel.travel.peak").unwrap(),
            )
        })
        .collect();
    values
        .iter()
        .filter(|v| v.2 <= 0.08)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap()
        .0
}

const COMFORT: &str = r#"
[optimize]
method = "METHOD"
objective = "body.heave_acc.wk_rms"
constraints = ["wheel.travel.peak <= 0.08"]
max_evaluations = 120
"#;

#[test]
fn cma_es_and_nelder_mead_find_the_scanned_optimum_within_two_percent() {
    let cma = plan(
        "cma",
        &format!("{DAMPER}{}", COMFORT.replace("METHOD", "cma-es")),
    );
    let want = scan(&cma, 400);
    let got = best_coefficient(&cma, &run(&cma, None, None));
    assert!(
        (got / want - 1.0).abs() < 0.02,
        "CMA-ES {got} against the scan's {want}"
    );
    let nm = plan(
        "nm",
        &format!("{DAMPER}{}", COMFORT.replace("METHOD", "nelder-mead")),
    );
    let r = run(&nm, None, None);
    let got = best_coefficient(&nm, &r);
    assert!(
        (got / want - 1.0).abs() < 0.02,
        "Nelder–Mead {got} against the scan's {want} ({})",
        r.termination
    );
    // The baseline (the scenario's own 1200 N s/m) is evaluated and is worse.
    let b = r.baseline.unwrap();
    assert_eq!(r.evaluations.rows[b].params, [1200.0]);
    assert!(r.fitness[b].objectives[0] > r.fitness[r.best.unwrap()].objectives[0]);
}

#[test]
fn a_stopped_optimisation_resumes_to_the_uninterrupted_result() {
    let p = plan(
        "resume",
        &format!(
            "{DAMPER}{}",
            COMFORT.replace("METHOD", "cma-es").replace("120", "60")
        ),
    );
    let whole = run(&p, None, None);
    let journal = dir("resume-journal").join("j");
    let first = run(&p, Some(&journal), Some(20));
    assert!(first.stopped && first.evaluations.rows.len() < whole.evaluations.rows.len());
    let resumed = run(&p, Some(&journal), None);
    assert!(!resumed.stopped);
    assert_eq!(
        resumed.evaluations.resumed as usize,
        first.evaluations.rows.len()
    );
    let timeless = |r: &OptimizeResult| {
        r.evaluations
            .rows
            .iter()
            .map(|x| (x.run, x.params.clone(), x.metrics.clone(), x.error.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(timeless(&resumed), timeless(&whole));
    assert_eq!(resumed.best, whole.best);
    assert_eq!(resumed.termination, whole.termination);
    // An interrupted optimisation continued with a larger budget is the larger one's.
    let body = |n: &str| {
        format!(
            "{DAMPER}{}",
            COMFORT.replace("METHOD", "cma-es").replace("120", n)
        )
    };
    let f = write("resume-grow", &body("40"));
    let small = OptimizePlan::new(ridelab::study::load(&f).unwrap(), &f).unwrap();
    let journal = dir("resume-grow-journal").join("j");
    run(&small, Some(&journal), Some(12));
    std::fs::write(
        &f,
        std::fs::read_to_string(&f)
            .unwrap()
            .replace("max_evaluations = 40", "max_evaluations = 72"),
    )
    .unwrap();
    let grown = OptimizePlan::new(ridelab::study::load(&f).unwrap(), &f).unwrap();
    let continued = run(&grown, Some(&journal), None);
    assert!(continued.evaluations.resumed > 0);
    assert_eq!(timeless(&continued), timeless(&run(&grown, None, None)));
    // A journal of another optimisation (another objective) is refused.
    let other = plan(
        "resume-other",
        &format!(
            "{DAMPER}{}",
            COMFORT.replace("METHOD", "cma-es").replace("wk_rms", "rms")
        ),
    );
    let stop = AtomicBool::new(false);
    let e = optimize(
        &other,
        &OptimizeOptions {
            journal: Some(&journal),
            stop: &stop,
            on_progress: &|_, _, _, _| {},
            evaluate: None,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("journal"), "{e}");
}

#[test]
fn nsga2_front_is_non_dominated_and_feasible() {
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
population = 16
max_evaluations = 96
"#;
    let p = plan("nsga", body);
    let r = run(&p, None, None);
    assert_eq!(r.evaluations.rows.len(), 96 + 1);
    assert!(r.front.len() >= 4, "{} designs on the front", r.front.len());
    for &a in &r.front {
        assert!(r.fitness[a].feasible());
        assert!(r.metrics_of(a)["wheel.travel.peak"] <= 0.08);
        for k in 0..r.fitness.len() {
            assert!(
                !r.fitness[k].dominates(&r.fitness[a])
                    || !r.fitness[k].feasible()
                    || Some(k) == r.baseline,
                "evaluation {k} dominates front member {a}"
            );
        }
    }
    // Sorted by comfort, the front trades it against road holding.
    let f: Vec<&Vec<f64>> = r.front.iter().map(|&k| &r.fitness[k].objectives).collect();
    assert!(
        f.windows(2)
            .all(|w| w[0][0] <= w[1][0] && w[0][1] >= w[1][1]),
        "{f:?}"
    );
}

#[test]
fn bad_files_are_refused_by_key() {
    let cases = [
        (format!("{DAMPER}[optimize]\nobjective = \"1 +\"\nmax_evaluations = 5\n"), "optimize.objective: `1 +`"),
        (format!("{DAMPER}[optimize]\nmethod = \"nsga2\"\nobjective = \"body.heave_acc.rms\"\nmax_evaluations = 5\n"), "optimize.objectives"),
        (format!("{DAMPER}[optimize]\nobjectives = [\"a\", \"b\"]\nmax_evaluations = 5\n"), "optimize.objective"),
        (format!("{DAMPER}[optimize]\nobjective = \"a\"\nmax_evaluations = 0\n"), "optimize.max_evaluations"),
        (format!("{DAMPER}[optimize]\nobjective = \"a\"\nconstraints = [\"a < 1\"]\nmax_evaluations = 5\n"), "optimize.constraints[0]"),
        ("[[parameter]]\npath = \"vehicle.body.mass\"\nlow = 0.0\nhigh = 10.0\nscale = \"log\"\n[optimize]\nobjective = \"a\"\nmax_evaluations = 5\n".to_string(), "parameter[0].low"),
        ("[[parameter]]\npath = \"vehicle.body.mass\"\nlow = 5.0\nhigh = 1.0\n[optimize]\nobjective = \"a\"\nmax_evaluations = 5\n".to_string(), "parameter[0].high"),
        (format!("{DAMPER}[optimize]\nmethod = \"nsga2\"\nobjectives = [\"a\", \"b\"]\nmax_evaluations = 30\n"), "optimize.max_evaluations: 30 is less than the first generation (40 evaluations)"),
        (format!("{DAMPER}[optimize]\nobjective = \"a\"\npopulation = 1000000000000\nmax_evaluations = 50\n"), "optimize.max_evaluations: 50 is less than the first generation"),
        (format!("{DAMPER}[optimize]\nmethod = \"nelder-mead\"\nobjective = \"a\"\nstep = 0.8\nmax_evaluations = 50\n"), "optimize.step"),
    ];
    for (k, (body, want)) in cases.iter().enumerate() {
        let f = write(&format!("bad{k}"), body);
        let spec: OptimizeSpec = ridelab::study::load(&f).unwrap();
        let e = OptimizePlan::new(spec, &f).unwrap_err().to_string();
        assert!(e.contains(want), "case {k}: {e}");
    }
    // A metric the scenario does not have stops the optimisation with its name.
    let p = plan(
        "unknown",
        &format!("{DAMPER}[optimize]\nobjective = \"body.heave_acc.wkrms\"\nmax_evaluations = 8\n"),
    );
    let stop = AtomicBool::new(false);
    let e = optimize(
        &p,
        &OptimizeOptions {
            journal: None,
            stop: &stop,
            on_progress: &|_, _, _, _| {},
            evaluate: None,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("optimize.objective: `body.heave_acc.wkrms` is not a metric"),
        "{e}"
    );
}
