//! The batch engine's contract: run i's parameters and road come from its own streams
//! (independent of the run count and of the other runs), draws follow their
//! distributions (Kolmogorov–Smirnov at 99 %, closed-form means), `road = "common"` gives
//! every run the same road, and a failed run is a row.
#![allow(clippy::unwrap_used)]

use ridelab::study::batch::distribution::normal_cdf;
use ridelab::study::batch::{self, BatchOptions, BatchPlan, BatchSpec};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Writes a batch file into a fresh temporary directory and plans it.
fn plan(tag: &str, top: &str, params: &str) -> BatchPlan {
    let dir = std::env::temp_dir().join(format!("ridelab-batch-lib-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = root()
        .join("studies/model-comparison/quarter-random.toml")
        .canonicalize()
        .unwrap();
    let text = format!(
        "schema_version = 1\nscenario = \"{}\"\n{top}\n[set]\n\"simulation.duration\" = 0.3\n{params}",
        scenario.display()
    );
    let f = dir.join("b.toml");
    std::fs::write(&f, text).unwrap();
    let spec: BatchSpec = ridelab::study::load(&f).unwrap();
    BatchPlan::new(spec, &f).unwrap()
}

const PARAMS: &str = r#"
[[parameter]]
path = "vehicle.body.mass"
distribution = "normal"
mean = 300.0
std = 30.0
[[parameter]]
path = "vehicle.corner_defaults.damper.coefficient"
distribution = "lognormal"
median = 1200.0
sigma = 0.2
low = 900.0
[[parameter]]
path = "vehicle.corner_defaults.spring.stiffness"
distribution = "uniform"
low = 15000.0
high = 21000.0
"#;

/// Kolmogorov–Smirnov distance between a sample and a CDF.
fn ks(mut x: Vec<f64>, cdf: impl Fn(f64) -> f64) -> f64 {
    x.sort_by(f64::total_cmp);
    let n = x.len() as f64;
    x.iter()
        .enumerate()
        .map(|(i, v)| {
            let f = cdf(*v);
            (f - i as f64 / n).abs().max(((i + 1) as f64 / n - f).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn draws_follow_their_distributions_and_depend_only_on_the_run() {
    let p = plan("draws", "runs = 20000\nseed = 5", PARAMS);
    let n = 20000;
    let draws: Vec<Vec<f64>> = (0..n).map(|i| p.draw(i)).collect();
    let col = |k: usize| draws.iter().map(|d| d[k]).collect::<Vec<f64>>();
    // KS critical value at 99 %: 1.628 / sqrt(n).
    let crit = 1.628 / (n as f64).sqrt();
    let d_mass = ks(col(0), |x| normal_cdf((x - 300.0) / 30.0));
    assert!(d_mass < crit, "mass KS {d_mass} >= {crit}");
    // Truncated log-normal: F(x) = (Φ(z) − Φ(z_low)) / (1 − Φ(z_low)), z = ln(x/1200)/0.2.
    let z = |x: f64| (x / 1200.0).ln() / 0.2;
    let (f0, mass) = (normal_cdf(z(900.0)), 1.0 - normal_cdf(z(900.0)));
    let c = col(1);
    assert!(c.iter().all(|x| *x >= 900.0));
    let d_c = ks(c.clone(), |x| (normal_cdf(z(x)) - f0) / mass);
    assert!(d_c < crit, "damper KS {d_c} >= {crit}");
    // Sample means within 4 standard errors of the closed-form means.
    for (k, d) in p.parameters.iter().enumerate() {
        let v = col(k);
        let m = v.iter().sum::<f64>() / n as f64;
        let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        let want = d.distribution.mean();
        assert!(
            (m - want).abs() < 4.0 * s / (n as f64).sqrt(),
            "{}: {m} vs {want}",
            d.path
        );
    }
    // Run 7's draws do not depend on the run count; each parameter takes the next number
    // of the run's stream, so appending a parameter leaves the earlier ones' draws alone.
    let q = plan("draws-few", "runs = 10\nseed = 5", PARAMS);
    assert_eq!(q.draw(7), p.draw(7));
    let two = PARAMS.rsplit_once("[[parameter]]").unwrap().0;
    let r = plan("draws-two", "runs = 10\nseed = 5", two);
    assert_eq!(r.draw(7)[..], p.draw(7)[..2]);
    // Another seed, other draws.
    let s = plan("draws-seed", "runs = 10\nseed = 6", PARAMS);
    assert_ne!(s.draw(7), p.draw(7));
}

#[test]
fn roads_are_per_run_or_common_and_runs_equal_their_single_scenarios() {
    let per = plan("roads", "runs = 3\nseed = 9", PARAMS);
    let common = plan(
        "roads-common",
        "runs = 3\nseed = 9\nroad = \"common\"",
        PARAMS,
    );
    let road = |p: &BatchPlan, i: u64| {
        let rec = p.scenario(i).unwrap().run().unwrap();
        rec.channel("wheel.road").unwrap().to_vec()
    };
    assert_ne!(road(&per, 1), road(&per, 2));
    assert_eq!(road(&common, 1), road(&common, 2));
    assert_eq!(road(&per, 0), road(&common, 0));
    // The engine's row for run 2 is the metrics of run 2's scenario run alone.
    let stop = AtomicBool::new(false);
    let result = batch::run(
        &per,
        &BatchOptions {
            journal: None,
            stop: &stop,
            on_done: &|_, _| {},
        },
    )
    .unwrap();
    assert!(result.complete && result.failed() == 0);
    assert_eq!(
        result.rows.iter().map(|r| r.run).collect::<Vec<_>>(),
        [0, 1, 2]
    );
    let alone = ridelab::study::execute(&per.scenario(2).unwrap()).unwrap();
    let row = result.rows[2].metrics.as_ref().unwrap();
    for (k, (name, unit)) in result.metrics.iter().enumerate() {
        assert_eq!(row[k], alone.metrics.get(name), "{name}");
        assert_eq!(Some(unit.as_str()), alone.metrics.unit(name));
    }
    // A stop set before the start runs nothing and says the batch is incomplete.
    let stop = AtomicBool::new(true);
    let r = batch::run(
        &per,
        &BatchOptions {
            journal: None,
            stop: &stop,
            on_done: &|_, _| {},
        },
    )
    .unwrap();
    assert!(!r.complete && r.rows.is_empty());
}
