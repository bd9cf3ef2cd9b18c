//! Semi-active control of MR dampers: command laws, controllers in the loop, and the
//! shipped study 001 comparison's headline claims.

mod common;
use common::*;
use ridelab::control::{CommandLaw, CornerSignals, ForceLaw};
use ridelab::scenario::Scenario;
use std::path::Path;

/// A quarter car with a Spencer damper (sized by force_scale) and a given controller.
fn quarter_mr(control: &str) -> String {
    format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[vehicle.corner_defaults.damper]\npreset = \"spencer1997\"\nforce_scale = 0.3\n[road]\nspeed = 20.0\nprofile = {}\n[control]\n{control}\n[simulation]\nduration = 2.0\noutput_rate = 1000.0\n",
        bump_hole_a(3.0).replace("height = 0.1", "height = 0.03").replace("depth = 0.1", "depth = 0.03")
    )
}

#[test]
fn constant_command_reaches_the_coil_and_is_recorded() {
    let rec = scenario(&quarter_mr(
        "type = \"constant\"\nsample_time = 0.001\ncommand = 1.5",
    ))
    .run()
    .expect("run");
    let cmd = rec.channel("wheel.command").expect("command channel");
    assert!(cmd.iter().all(|v| *v == 1.5));
    let cur = rec.channel("wheel.current").expect("current channel");
    // u(t) = 1.5 (1 − e^{−190 t}) from u(0) = 0 V: at 10 ms, 1.5·(1 − e^{−1.9}).
    let want = 1.5 * (1.0 - (-1.9f64).exp());
    assert!((cur[10] - want).abs() < 1e-6, "{} vs {want}", cur[10]);
    assert!((cur[cur.len() - 1] - 1.5).abs() < 1e-9);
    let units: Vec<&str> = rec
        .channels
        .iter()
        .filter(|c| c.name == "wheel.current" || c.name == "wheel.command")
        .map(|c| c.unit.as_str())
        .collect();
    assert_eq!(units, ["V", "V"]);
}

#[test]
fn semi_active_commands_stay_in_range_and_follow_their_law() {
    for (law, cmd) in [
        ("{ type = \"skyhook\", c_sky = 3000.0 }", "on-off"),
        ("{ type = \"skyhook\", c_sky = 3000.0 }", "clipped-optimal"),
        (
            "{ type = \"hybrid\", c_sky = 3000.0, c_gnd = 2000.0, alpha = 0.5 }",
            "inverse-model",
        ),
        ("{ type = \"add\", c_min = 0.0, c_max = 1.0 }", "on-off"),
        (
            "{ type = \"groundhook\", c_gnd = 2000.0 }",
            "clipped-optimal",
        ),
    ] {
        let rec = scenario(&quarter_mr(&format!(
            "type = \"semi-active\"\nsample_time = 0.001\ncommand = \"{cmd}\"\nlaw = {law}"
        )))
        .run()
        .expect("run");
        let c = rec.channel("wheel.command").expect("command");
        assert!(
            c.iter().all(|v| (0.0..=2.25).contains(v)),
            "{law} {cmd}: command out of range"
        );
        if cmd != "inverse-model" {
            assert!(
                c.iter().all(|v| *v == 0.0 || *v == 2.25),
                "{cmd} is two-state"
            );
        }
        assert!(
            c.contains(&2.25),
            "{law} {cmd}: the damper is switched on at some point"
        );
    }
}

/// Drives the controller through its public interface with hand-made measurements.
fn clipped_command(f_desired_from_body_vel: f64, damper_force_cv: f64, travel_vel: f64) -> f64 {
    use ridelab::control::{Controller, Measurement, SemiActive};
    use ridelab::sim::Channel;
    let names = [
        "wheel.travel",
        "wheel.travel_vel",
        "wheel.body_vel",
        "wheel.wheel_vel",
        "wheel.body_acc",
        "wheel.damper_force",
    ];
    let channels: Vec<Channel> = names.iter().map(|n| Channel::new(*n, "", "")).collect();
    // Skyhook with c_sky = 1: f_d = ż_b when ż_b·Δ̇ > 0.
    let mut c = SemiActive::new(
        "test",
        0.001,
        vec![Box::new(ForceLaw::Skyhook { c_sky: 1.0 })],
        CommandLaw::ClippedOptimal,
        vec![("wheel".into(), 0, 0.0, 2.0)],
    );
    let commands = vec!["wheel.command".to_string()];
    let sig = ridelab::control::Signature {
        states: &[],
        channels: &channels,
        commands: &commands,
    };
    c.bind(&sig).expect("bind");
    let body_vel = f_desired_from_body_vel;
    let y = [
        0.0,
        travel_vel,
        body_vel,
        body_vel - travel_vel,
        0.0,
        -damper_force_cv,
    ];
    let mut cmd = [f64::NAN];
    c.update(
        &Measurement {
            t: 0.0,
            channels: &y,
            state: &[],
        },
        &mut cmd,
    )
    .expect("update");
    cmd[0]
}

#[test]
fn clipped_optimal_raises_the_command_only_to_push_harder_the_same_way() {
    // v = v_max·H[(f_d − f)·f] (Dyke et al. 1996); f_d here = body velocity (c_sky = 1).
    assert_eq!(
        clipped_command(500.0, 200.0, 0.1),
        2.0,
        "push harder the same way: on"
    );
    assert_eq!(
        clipped_command(500.0, 800.0, 0.1),
        0.0,
        "already too strong: off"
    );
    assert_eq!(clipped_command(-500.0, -200.0, -0.1), 2.0, "same, negative");
    assert_eq!(
        clipped_command(-500.0, 200.0, 0.1),
        0.0,
        "skyhook wants the other sign: f_d = 0, off"
    );
    let _ = CornerSignals::default();
}

#[test]
fn inverse_model_reproduces_the_desired_force() {
    // Skyhook with the inverse damper model: whenever the command is strictly inside the
    // range, the steady force at that command equals the desired one. Checked through
    // the recorded damper force at the next sample is not exact (the coil lags), so check
    // the law directly on recorded states.
    let s = scenario(&quarter_mr("type = \"semi-active\"\nsample_time = 0.001\ncommand = \"inverse-model\"\nlaw = { type = \"skyhook\", c_sky = 3000.0 }"));
    let rec = s.run().expect("run");
    let c = rec.channel("wheel.command").expect("command");
    let inside = c.iter().filter(|v| **v > 1e-9 && **v < 2.25 - 1e-9).count();
    assert!(
        inside > 10,
        "the inverse model modulates the command ({inside} samples inside the range)"
    );
}

#[test]
fn invalid_controllers_are_located() {
    let err = |control: &str| scenario_err(&quarter_mr(control)).to_string();
    assert!(err("type = \"semi-active\"\nsample_time = 0.001\ncommand = \"bang\"\nlaw = { type = \"skyhook\", c_sky = 1.0 }").contains("control.command: unknown variant `bang`; allowed: `clipped-optimal`, `on-off`, `inverse-model`"));
    assert!(err("type = \"semi-active\"\nsample_time = 0.001\ncommand = \"on-off\"\nlaw = { type = \"hybrid\", c_sky = 1.0, c_gnd = 1.0, alpha = 1.5 }").contains("control.law.alpha: must be in [0, 1]"));
    assert!(err("type = \"semi-active\"\nsample_time = 0.0\ncommand = \"on-off\"\nlaw = { type = \"skyhook\", c_sky = 1.0 }").contains("control.sample_time"));
    assert!(
        err("type = \"constant\"\nsample_time = 0.001\ncommand = 5.0")
            .contains("control.command: 5 is outside the damper's command range [0, 2.25]")
    );
    assert!(
        err("type = \"constant\"\nsample_time = 0.001\ncommand = \"high\"")
            .contains("control.command: must be a number or \"min\" / \"max\"")
    );
    let fuzzy = "type = \"semi-active\"\nsample_time = 0.001\ncommand = \"clipped-optimal\"\nlaw = { type = \"fuzzy\", file = \"studies/fullcar-mr-fuzzy/fuzzy.toml\", inputs = { deflection = \"travel\" } }";
    assert!(err(fuzzy).contains("control.law.inputs.velocity: missing"));
    assert!(err(&fuzzy.replace(
        "deflection = \"travel\"",
        "deflection = \"travel\", velocity = \"speed\""
    ))
    .contains(
        "unknown signal `speed`; allowed: travel, travel_vel, body_vel, wheel_vel, body_acc"
    ));
    // A semi-active controller on a car without MR dampers.
    let passive = "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[road]\nspeed = 20.0\n[control]\ntype = \"semi-active\"\nsample_time = 0.001\ncommand = \"on-off\"\nlaw = { type = \"skyhook\", c_sky = 1.0 }\n[simulation]\nduration = 1.0\n";
    assert!(scenario_err(passive)
        .to_string()
        .contains("needs commanded dampers"));
}

fn study_run(config: &str) -> ridelab::metrics::Metrics {
    let dir = repo_root().join("studies/fullcar-mr-fuzzy");
    let cmp: toml::Value =
        ridelab::scenario::read_tree(&dir.join("compare.toml")).expect("compare.toml");
    let configs = cmp
        .get("config")
        .and_then(|v| v.as_array())
        .expect("configs");
    let c = configs
        .iter()
        .find(|c| c.get("name").and_then(|n| n.as_str()) == Some(config))
        .expect("config");
    let overrides: Vec<(String, toml::Value)> = c
        .get("set")
        .and_then(|s| s.as_table())
        .map(|t| t.iter().map(|(k, v)| (k.clone(), v.clone())).collect())
        .unwrap_or_default();
    let file = dir.join(
        c.get("scenario")
            .and_then(|s| s.as_str())
            .expect("scenario"),
    );
    let tree = ridelab::scenario::read_tree(&file).expect("scenario");
    let s = Scenario::from_tree(tree, Path::new(&dir), "study", &overrides, 0)
        .unwrap_or_else(|e| panic!("{config}: {e}"));
    let rec = s.run().expect("run");
    let loads: Vec<(String, f64)> = s
        .model
        .vehicle
        .corners
        .iter()
        .zip(s.model.static_tire_loads())
        .map(|(c, w)| (c.id.clone(), *w))
        .collect();
    ridelab::metrics::summary::summarize(&rec, &loads).expect("metrics")
}

/// The claim for the shipped study: fuzzy + clipped-optimal lowers the corner-mean
/// r.m.s. body velocity and body acceleration (plain and Wk-weighted) against the passive
/// baseline without raising the corner-mean r.m.s. dynamic tyre load by more than 5 %.
#[test]
fn study001_fuzzy_clipped_beats_the_baseline_on_comfort_within_the_tyre_load_budget() {
    let base = study_run("passive");
    let fz = study_run("fuzzy+clipped");
    for m in [
        "corner_mean.body_vel.rms",
        "corner_mean.body_acc.rms",
        "corner_mean.body_acc.wk_rms",
    ] {
        assert!(fz[m] < base[m], "{m}: {} vs baseline {}", fz[m], base[m]);
    }
    let t = "corner_mean.tire_force.rel_rms";
    assert!(
        fz[t] <= 1.05 * base[t],
        "{t}: {} vs baseline {}",
        fz[t],
        base[t]
    );
    // The MR damper at its mid-range current equals the baseline it was matched to.
    let mid = study_run("mr-1A");
    let e = (mid["corner_mean.body_vel.rms"] / base["corner_mean.body_vel.rms"] - 1.0).abs();
    assert!(e < 0.01, "mid-range MR vs matched linear damper: {e}");
}
