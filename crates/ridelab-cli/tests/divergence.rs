//! Issue 9, "Also build: divergence": a run that diverges stops with the time, the
//! name of the state or channel and its value, writes no output directory and leaves no
//! staging behind, for a linear model (a sampled state-feedback loop made unstable by
//! its gain), an MR model and the McPherson model (roads no model can follow).
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `ridelab run` on `scenario` with `sets` into a fresh directory; returns stderr
/// after checking that the run failed and left nothing behind.
fn fails_cleanly(test: &str, scenario: &Path, sets: &[&str]) -> String {
    let dir = std::env::temp_dir().join(format!("ridelab-div-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out");
    let mut args: Vec<String> = vec![
        "run".into(),
        scenario.display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    for s in sets {
        args.push("--set".into());
        args.push(s.to_string());
    }
    let o = Command::new(env!("CARGO_BIN_EXE_ridelab"))
        .args(&args)
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{test}: {err}");
    assert!(!err.contains("panicked"), "{test}: {err}");
    assert!(!out.exists(), "{test}: an output directory was written");
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| !n.ends_with(".lock"))
        .collect();
    assert!(left.is_empty(), "{test}: left behind {left:?}");
    let _ = std::fs::remove_dir_all(&dir);
    err
}

/// The quarter car's PID at kp = 10¹⁰ N/m, sampled at 1 ms: kp T²/m ≈ 30, far past the
/// sampled loop's stability limit (about 4), so the state grows by an order of
/// magnitude per sample until it overflows.
#[test]
fn an_unstable_sampled_loop_stops_with_time_name_and_value() {
    let dir = std::env::temp_dir().join(format!("ridelab-div-{}-scenario", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("unstable.toml");
    std::fs::write(
        &f,
        r#"schema_version = 1
name = "unstable-pid"
[vehicle]
preset = "study002-quarter"
[vehicle.corner_defaults]
actuator = {}
[road]
speed = 30.0
profile = { type = "bump", start = 3.0, length = 3.0, height = 0.05 }
[control]
type = "pid"
sample_time = 0.001
measured = "body.heave"
kp = 1.0e10
ki = 0.0
kd = 0.0
[simulation]
duration = 20.0
output_rate = 100.0
"#,
    )
    .unwrap();
    let err = fails_cleanly("linear", &f, &[]);
    assert!(err.contains("simulation diverged at t = "), "{err}");
    // The name of what overflowed, in backticks, and its value.
    assert!(err.contains("`wheel.") || err.contains("`body."), "{err}");
    assert!(err.contains("inf") || err.contains("NaN"), "{err}");
    let t: f64 = err
        .split("at t = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    assert!(t > 0.0 && t < 5.0, "diverged at {t} s");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The MR half car and the McPherson quarter car on a 10³⁰⁰ m bump: the integrator
/// cannot follow and says where, with no output.
#[test]
fn an_mr_and_a_mcpherson_model_that_cannot_be_integrated_stop_cleanly() {
    for (name, file) in [
        ("mr", "studies/halfcar-mr-ts/halfcar.toml"),
        ("mcpherson", "studies/mcpherson/mcpherson-bump-hole.toml"),
    ] {
        let err = fails_cleanly(name, &root().join(file), &["road.profile.height=1e300"]);
        assert!(err.contains(file), "{name}: the file is named: {err}");
        assert!(err.contains("at t = "), "{name}: the time is named: {err}");
    }
}
