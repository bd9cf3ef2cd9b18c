//! No allocation in any step loop: a run's heap allocations do not grow with its
//! duration. Each case streams into a sink that keeps nothing (online metrics only), once
//! for T and once for 4T after a warm-up run; the allocation counts must be equal up to a
//! few amortised growths of per-run buffers (`SLACK`), whereas one allocation per step or
//! per output sample would add thousands.

mod common;
use common::*;
use ridelab::scenario::Scenario;
use ridelab::sim::SampleSink;

/// Allocations allowed to differ between the T and 4T runs: vectors that double a few
/// more times over the longer run (e.g. the list of event times), not per-step work.
const SLACK: u64 = 32;

struct Nothing;
impl SampleSink for Nothing {
    fn sample(&mut self, _t: f64, _y: &[f64]) -> ridelab::Result<()> {
        Ok(())
    }
}

/// The study file at `path` run for `duration` s, with `key=value` overrides (TOML).
fn scenario(path: &str, duration: f64, set: &[&str]) -> Scenario {
    let mut o = vec![(
        "simulation.duration".to_string(),
        toml::Value::Float(duration),
    )];
    o.extend(overrides_kv(set));
    Scenario::from_file(&repo_root().join(path), &o).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Allocations of one streamed run (online metrics and the controller's report included).
fn allocations(s: &Scenario) -> (u64, u64) {
    let mut steps = 0;
    let info = allocation_counter::measure(|| {
        let r = ridelab::study::execute_into(s, &mut Nothing).expect("run");
        steps = r.stats.steps;
    });
    (info.count_total, steps)
}

fn check(path: &str, t: f64) {
    check_with(path, t, &[]);
}

fn check_with(path: &str, t: f64, set: &[&str]) {
    let (short, long) = (scenario(path, t, set), scenario(path, 4.0 * t, set));
    allocations(&short); // warm-up: per-thread scratch, lazily built tables
    let (a, steps_a) = allocations(&short);
    let (b, steps_b) = allocations(&long);
    assert!(
        steps_b > steps_a + 100,
        "{path}: the long run must take more steps ({steps_a} vs {steps_b})"
    );
    assert!(
        b <= a + SLACK,
        "{path}: {a} allocations over {t} s ({steps_a} steps) but {b} over {} s ({steps_b} steps)",
        4.0 * t
    );
}

#[test]
fn linear_runs_allocate_nothing_per_step() {
    check("studies/model-comparison/full-random.toml", 1.0); // DOPRI5, random road
    check("studies/model-comparison/quarter-bump-hole.toml", 1.0);
}

#[test]
fn fixed_step_and_rosenbrock_runs_allocate_nothing_per_step() {
    check_with(
        "studies/model-comparison/full-random.toml",
        1.0,
        &[r#"simulation.integrator="rk4""#, "simulation.step=0.001"],
    );
    check_with(
        "studies/fullcar-mr-fuzzy/sedan-mr.toml",
        1.0,
        &[r#"simulation.integrator="rosenbrock""#],
    );
}

#[test]
fn mr_runs_allocate_nothing_per_step() {
    check("studies/fullcar-mr-fuzzy/sedan-mr.toml", 1.0); // four MR dampers
                                                          // Study 001's Mamdani FIS with clipped-optimal commands, and skyhook on-off.
    check_with(
        "studies/fullcar-mr-fuzzy/sedan-mr.toml",
        1.0,
        &[
            r#"control={ type = "semi-active", sample_time = 0.001, command = "clipped-optimal", law = { type = "fuzzy", file = "fuzzy.toml", inputs = { deflection = "travel", velocity = "travel_vel" }, input_gains = { deflection = 0.1, velocity = 0.25 }, output_gain = 0.5 } }"#,
        ],
    );
    check_with(
        "studies/fullcar-mr-fuzzy/sedan-mr.toml",
        1.0,
        &[
            r#"control={ type = "semi-active", sample_time = 0.001, command = "on-off", law = { type = "skyhook", c_sky = 4000.0 } }"#,
        ],
    );
}

#[test]
fn controllers_allocate_nothing_per_sample() {
    for path in [
        "studies/active-quarter-car/pid.toml",
        "studies/active-quarter-car/lqr.toml",
        "studies/active-quarter-car/lqg.toml",
        "studies/active-quarter-car/nn.toml",
        "studies/active-quarter-car/mpc-preview.toml",
        "studies/active-full-car/mpc.toml",
    ] {
        check(path, 1.0);
    }
}
