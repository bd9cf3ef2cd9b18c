//! An LQR design bound to a model by name: the gain of `[design.lqr]` on the active
//! quarter car (studies/active-quarter-car/lqr.toml), with its closed-loop eigenvalues
//! (the design's own verification), applied as a `StateFeedback` that resolves the
//! design's state and command names on the plant. A gain on other names would be
//! refused with `Error::Binding`.
//!
//! `cargo run -p ridelab --example lqr_bound_by_name` (also run by `cargo test`).

use ridelab::control::StateFeedback;
use ridelab::scenario::Scenario;
use ridelab::sim::Runner;
use std::path::Path;

fn main() -> ridelab::Result<()> {
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../studies/active-quarter-car/lqr.toml");
    let s = Scenario::from_file(&file, &[])?;
    let design = ridelab::scenario::lqr_design(
        &s.model,
        s.spec
            .design
            .as_ref()
            .and_then(|d| d.lqr.as_ref())
            .ok_or(ridelab::Error::invalid("design.lqr", "missing"))?,
    )?;
    println!("states {:?}", design.states);
    println!("commands {:?}", design.inputs);
    println!("K = {:.4}", design.solution.k);
    for l in &design.solution.closed_loop_eigenvalues {
        println!("closed-loop eigenvalue {:.3} {:+.3}i", l.re, l.im);
        assert!(l.re < 0.0, "the LQR loop must be stable");
    }
    let mut lqr = StateFeedback::from_design(1e-3, &design)?;
    let rec = Runner::run(&s.model, &mut lqr, &s.settings)?;
    println!("{} samples, {} steps", rec.t.len(), rec.stats.steps);
    Ok(())
}

/// `cargo test` builds examples with `test = true` as test binaries: run `main` there.
#[test]
fn example_runs() -> ridelab::Result<()> {
    main()
}
