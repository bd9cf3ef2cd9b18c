//! A sweep from Rust: study 002's quarter car on the bump-and-hole with the suspension
//! damping at ×0.5, ×1 and ×2, built as a `SweepSpec` in code (no sweep file), run in
//! parallel by `ridelab::study`, one row of metrics per run. Softer damping must give a
//! larger body peak travel than stiffer damping on this road.
//!
//! `cargo run -p ridelab --example sweep_from_rust` (also run by `cargo test`).

use ridelab::study::sweep::{ParameterSpec, SweepPlan, SweepSpec};
use std::path::Path;

fn main() -> ridelab::Result<()> {
    // Paths in a sweep are relative to the sweep file; here, a notional file in the
    // studies' sensitivity folder.
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../studies/sensitivity/from-rust.toml");
    let spec = SweepSpec {
        schema_version: 1,
        name: Some("damping-from-rust".into()),
        description: None,
        scenario: "../model-comparison/quarter-bump-hole.toml".into(),
        mode: None,
        set: Default::default(),
        parameter: vec![ParameterSpec {
            path: "vehicle.corner_defaults.damper.coefficient".into(),
            values: None,
            factors: Some(vec![0.5, 1.0, 2.0]),
        }],
        plots: None,
    };
    let sweep = SweepPlan::new(spec, &file)?.run(&|| {})?;
    let travel = |i: usize| sweep.runs[i].1.metrics.get("wheel.travel.peak");
    for i in 0..sweep.runs.len() {
        println!(
            "damper {:.0} N·s/m: wheel.travel.peak {:.4} {}, body.heave_acc.rms {:.3}",
            sweep.plan.value(i, 0).unwrap_or(f64::NAN),
            travel(i).unwrap_or(f64::NAN),
            sweep.runs[i]
                .1
                .metrics
                .unit("wheel.travel.peak")
                .unwrap_or("?"),
            sweep.runs[i]
                .1
                .metrics
                .get("body.heave_acc.rms")
                .unwrap_or(f64::NAN)
        );
    }
    assert_eq!(sweep.runs.len(), 3);
    let (soft, stiff) = (travel(0).unwrap_or(0.0), travel(2).unwrap_or(0.0));
    assert!(
        soft > stiff,
        "soft {soft} should travel more than stiff {stiff}"
    );
    Ok(())
}

/// `cargo test` builds examples with `test = true` as test binaries: run `main` there.
#[test]
fn example_runs() -> ridelab::Result<()> {
    main()
}
