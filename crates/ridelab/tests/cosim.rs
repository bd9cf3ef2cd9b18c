//! Co-simulation units (the model behind the FMUs) against native runs of the same
//! scenario: the plant on its own road, the plant fed the recorded road, and the study
//! 001 closed loop split into a plant unit and a controller unit.
#![allow(clippy::unwrap_used)]

use ridelab::cosim::{Causality, Connection, Role, Unit, UnitKind, ValueType};
use ridelab::scenario::Scenario;
use ridelab::sim::Recording;
use std::path::{Path, PathBuf};
use toml::Value;

fn study(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../studies")
        .join(rel)
}

fn scenario(rel: &str, set: &[(&str, Value)]) -> Scenario {
    let o: Vec<(String, Value)> = set
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    Scenario::from_file(&study(rel), &o).unwrap()
}

fn unit(s: &Scenario, kind: UnitKind) -> Unit {
    Unit::new(kind, &s.tree, &s.base_dir, &s.name).unwrap()
}

fn vr(u: &Unit, name: &str) -> u32 {
    u.interface
        .find(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .0
}

fn start(u: &mut Unit, stop: f64) {
    u.setup_experiment(0.0, Some(stop), None).unwrap();
    u.enter_initialization().unwrap();
    u.exit_initialization().unwrap();
}

/// Largest |unit − native| over the run relative to the channel's peak |native|, for
/// every channel, and the worst channel.
struct Worst {
    rel: f64,
    channel: String,
}

fn track(worst: &mut Worst, name: &str, got: f64, want: f64, peak: f64) {
    let rel = (got - want).abs() / peak.max(1e-300);
    if rel > worst.rel {
        worst.rel = rel;
        worst.channel = name.to_string();
    }
}

/// Steps the plant unit at `h` (s) over the recording, feeding each command input its
/// recorded `<c>.command` and, unless `embedded`, each wheel its recorded road height and
/// rate; compares every channel at each communication point.
fn plant_against(rec: &Recording, s: &Scenario, embedded: bool, derivatives: bool) -> Worst {
    let mut u = unit(s, UnitKind::Plant);
    if embedded {
        u.set(vr(&u, "road.embedded"), ValueType::Boolean, 1.0)
            .unwrap();
    }
    start(&mut u, rec.duration);
    let peaks: Vec<f64> = rec
        .data
        .iter()
        .map(|c| c.iter().fold(0.0_f64, |m, v| m.max(v.abs())))
        .collect();
    let outputs: Vec<(u32, usize)> = u
        .interface
        .variables
        .iter()
        .enumerate()
        .filter_map(|(k, v)| match v.role {
            Role::Channel(j) => Some((k as u32, j)),
            _ => None,
        })
        .collect();
    let inputs: Vec<(u32, usize)> = u
        .interface
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Input)
        .map(|(k, v)| {
            let ch = v.name.trim_start_matches("input.");
            (
                k as u32,
                rec.channels.iter().position(|c| c.name == ch).unwrap(),
            )
        })
        .collect();
    let mut worst = Worst {
        rel: 0.0,
        channel: String::new(),
    };
    let n = rec.t.len();
    for k in 0..n {
        for &(v, j) in &inputs {
            u.set(v, ValueType::Real, rec.data[j][k]).unwrap();
            // The rate's derivative as its slope to the next point: the rate then
            // follows the recorded one linearly, the height quadratically.
            if derivatives && rec.channels[j].name.ends_with(".road_rate") && k + 1 < n {
                let r = &rec.data[j];
                let a = (r[k + 1] - r[k]) / (rec.t[k + 1] - rec.t[k]);
                u.set_input_derivative(v, 1, a).unwrap();
            }
        }
        for &(v, j) in &outputs {
            let got = u.get(v, ValueType::Real).unwrap();
            track(
                &mut worst,
                &rec.channels[j].name,
                got,
                rec.data[j][k],
                peaks[j],
            );
        }
        if k + 1 < n {
            u.do_step(rec.t[k], rec.t[k + 1] - rec.t[k]).unwrap();
        }
    }
    worst
}

fn tight() -> Vec<(&'static str, Value)> {
    vec![
        ("simulation.rtol", Value::Float(1e-10)),
        ("simulation.atol", Value::Float(1e-13)),
    ]
}

/// The plant unit on its own road at the recording's 1 ms steps, tight tolerances: the
/// worst channel against the native run of `rel` over `duration` s.
fn own_road_worst(rel: &str, duration: f64) -> Worst {
    let mut set = tight();
    set.push(("simulation.duration", Value::Float(duration)));
    let s = scenario(rel, &set);
    let rec = s.run().unwrap();
    plant_against(&rec, &s, true, false)
}

#[test]
fn plant_unit_on_its_own_road_reproduces_the_native_linear_full_car() {
    let w = own_road_worst("model-comparison/full-random.toml", 3.0);
    assert!(
        w.rel < 1e-6,
        "worst {} at {:e} of its peak",
        w.channel,
        w.rel
    );
}

#[test]
fn plant_unit_on_its_own_road_reproduces_the_native_mr_sedan() {
    let w = own_road_worst("fullcar-mr-fuzzy/sedan-mr.toml", 4.5);
    assert!(
        w.rel < 1e-6,
        "worst {} at {:e} of its peak",
        w.channel,
        w.rel
    );
}

#[test]
fn plant_unit_fed_the_recorded_road_at_1_ms_matches_within_1e_3_with_input_derivatives() {
    for (rel, dur) in [
        ("model-comparison/full-random.toml", 3.0),
        ("fullcar-mr-fuzzy/sedan-mr.toml", 4.5),
    ] {
        let s = scenario(rel, &[("simulation.duration", Value::Float(dur))]);
        let rec = s.run().unwrap();
        // Held inputs (height first-order from the rate): 4.8e-3 and 1.8e-3 (docs/fmi.md).
        let w = plant_against(&rec, &s, false, false);
        eprintln!("{rel}: worst {} at {:e} of its peak", w.channel, w.rel);
        assert!(w.rel < 1e-2, "{rel}: worst {} at {:e}", w.channel, w.rel);
        // With the rate's derivative: 2.7e-4 and 5.2e-5.
        let w = plant_against(&rec, &s, false, true);
        eprintln!(
            "{rel} with derivatives: worst {} at {:e} of its peak",
            w.channel, w.rel
        );
        assert!(w.rel < 1e-3, "{rel}: worst {} at {:e}", w.channel, w.rel);
    }
}

/// The r.m.s. of a signal.
fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// The scenario's closed loop split into a plant unit (on its own road) and a controller
/// unit, connected by name and stepped at the controller's sample time in Gauss–Seidel
/// order; returns the r.m.s. of `channel` and the number of controller inputs.
fn co_simulated_rms(s: &Scenario, channel: &str) -> (f64, usize) {
    let dur = s.settings.duration;
    let mut plant = unit(s, UnitKind::Plant);
    let mut ctrl = unit(s, UnitKind::Controller);
    plant
        .set(vr(&plant, "road.embedded"), ValueType::Boolean, 1.0)
        .unwrap();
    start(&mut plant, dur);
    start(&mut ctrl, dur);
    let link = Connection::by_name(&plant, &ctrl).unwrap();
    let h = s.controller().unwrap().sample_time().unwrap();
    let n = (dur / h).round() as usize;
    let out = vr(&plant, channel);
    let mut y = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let t = k as f64 * h;
        link.exchange(&mut plant, &mut ctrl, t, h).unwrap();
        // Read after the commands of t_k are set, as a native run records its outputs
        // after the controller's sample (an ideal actuator's force feeds through).
        y.push(plant.get(out, ValueType::Real).unwrap());
        if k == n {
            break;
        }
        plant.do_step(t, h).unwrap();
    }
    (rms(&y), link.measurements.len())
}

#[test]
fn study_001_as_co_simulation_matches_the_native_closed_loop() {
    let fuzzy = toml::from_str::<toml::Table>(
        r#"control = { type = "semi-active", sample_time = 0.001, command = "clipped-optimal", law = { type = "fuzzy", file = "fuzzy.toml", inputs = { deflection = "travel", velocity = "travel_vel" }, input_gains = { deflection = 0.1, velocity = 0.25 }, output_gain = 0.5 } }"#,
    )
    .unwrap()["control"]
        .clone();
    let s = scenario(
        "fullcar-mr-fuzzy/sedan-mr.toml",
        &[
            ("simulation.duration", Value::Float(4.5)),
            ("control", fuzzy),
        ],
    );
    let want = rms(s.run().unwrap().channel("body.heave_vel").unwrap());
    let (got, inputs) = co_simulated_rms(&s, "body.heave_vel");
    // Six signals per corner; the clipped-optimal command needs no damper states.
    assert_eq!(inputs, 24);
    assert!(
        (got / want - 1.0).abs() < 0.01,
        "co-simulation {got} vs native {want} m/s r.m.s."
    );
}

/// Each active controller fed only the channels and states it declares (the rest of
/// its measurement zero) reproduces its native closed loop: `Controller::reads` is
/// complete.
#[test]
fn every_active_controller_reads_what_it_declares() {
    for (file, want_inputs) in [
        ("active-quarter-car/pid.toml", 1),
        ("active-quarter-car/lqr.toml", 4),
        // The measured channels, and the states for the estimation-error report.
        ("active-quarter-car/lqg.toml", 6),
        ("active-quarter-car/mpc.toml", 4),
        ("active-quarter-car/nn.toml", 4),
    ] {
        // 1 s at 30 m/s: over the bump and the hole.
        let s = scenario(file, &[("simulation.duration", Value::Float(1.0))]);
        // The native recording on the controller's grid (MPC samples at 5 ms).
        let every = (s.controller().unwrap().sample_time().unwrap() * s.settings.output_rate)
            .round() as usize;
        let native: Vec<f64> = s
            .run()
            .unwrap()
            .channel("body.heave_acc")
            .unwrap()
            .iter()
            .step_by(every)
            .copied()
            .collect();
        let want = rms(&native);
        let (got, inputs) = co_simulated_rms(&s, "body.heave_acc");
        eprintln!("{file}: {inputs} inputs, r.m.s. {got} vs native {want}");
        assert_eq!(inputs, want_inputs, "{file}");
        assert!((got / want - 1.0).abs() < 1e-6, "{file}: {got} vs {want}");
    }
}

#[test]
fn bad_sequences_and_values_are_errors() {
    let s = scenario(
        "model-comparison/quarter-bump-hole.toml",
        &[("simulation.duration", Value::Float(1.0))],
    );
    let mut u = unit(&s, UnitKind::Plant);
    let mass = vr(&u, "vehicle.body.mass");
    let heave = vr(&u, "body.heave");
    let road = vr(&u, "input.wheel.road");
    let e = u.do_step(0.0, 0.001).unwrap_err().to_string();
    assert!(e.contains("step mode"), "{e}");
    assert!(u.get(heave, ValueType::Real).is_err());
    let e = u.get(9999, ValueType::Real).unwrap_err().to_string();
    assert!(e.contains("9999"), "{e}");
    assert!(u.set(road, ValueType::Real, f64::NAN).is_err());
    assert!(u.set(heave, ValueType::Real, 1.0).is_err());
    assert!(u.set(mass, ValueType::Integer, 1.0).is_err());
    u.set(mass, ValueType::Real, 300.0).unwrap();
    start(&mut u, 1.0);
    let e = u.set(mass, ValueType::Real, 200.0).unwrap_err().to_string();
    assert!(e.contains("before initialisation"), "{e}");
    let e = u.do_step(0.5, 0.001).unwrap_err().to_string();
    assert!(e.contains("at 0 s"), "{e}");
    assert!(u.do_step(0.0, -1.0).is_err());
    u.do_step(0.0, 0.001).unwrap();
    // A body mass that makes the scenario invalid is refused when the model is built.
    u.reset();
    let e = u
        .setup_experiment(0.0, Some(1.0), Some(0.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("tolerance"), "{e}");
    assert!(u.setup_experiment(0.0, Some(-1.0), None).is_err());
    u.set(mass, ValueType::Real, -5.0).unwrap();
    u.setup_experiment(0.0, Some(1.0), None).unwrap();
    u.enter_initialization().unwrap();
    let e = u.exit_initialization().unwrap_err().to_string();
    assert!(e.contains("vehicle.body.mass"), "{e}");
}

#[test]
fn a_parameter_set_before_initialisation_changes_the_model() {
    let s = scenario(
        "model-comparison/quarter-bump-hole.toml",
        &[("simulation.duration", Value::Float(1.0))],
    );
    let heavy = scenario(
        "model-comparison/quarter-bump-hole.toml",
        &[
            ("simulation.duration", Value::Float(1.0)),
            ("vehicle.body.mass", Value::Float(400.0)),
        ],
    );
    let rec = heavy.run().unwrap();
    let mut u = unit(&s, UnitKind::Plant);
    u.set(vr(&u, "vehicle.body.mass"), ValueType::Real, 400.0)
        .unwrap();
    u.set(vr(&u, "road.embedded"), ValueType::Boolean, 1.0)
        .unwrap();
    start(&mut u, 1.0);
    let heave = vr(&u, "body.heave");
    for k in 0..1000 {
        u.do_step(k as f64 * 1e-3, 1e-3).unwrap();
    }
    let got = u.get(heave, ValueType::Real).unwrap();
    let want = *rec.channel("body.heave").unwrap().last().unwrap();
    assert!((got - want).abs() < 1e-5 * 0.05, "{got} vs {want}");
}

#[test]
fn units_of_different_scenarios_do_not_connect() {
    let quarter = scenario(
        "model-comparison/quarter-bump-hole.toml",
        &[("simulation.duration", Value::Float(1.0))],
    );
    let lqr = scenario("active-quarter-car/lqr.toml", &[]);
    let sedan = scenario("fullcar-mr-fuzzy/sedan-mr.toml", &[]);
    let e = Connection::by_name(
        &unit(&quarter, UnitKind::Plant),
        &unit(&sedan, UnitKind::Controller),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("same scenario"), "{e}");
    // The LQR reads the quarter car's states, but the passive quarter car has no
    // command input for its force.
    let e = Connection::by_name(
        &unit(&quarter, UnitKind::Plant),
        &unit(&lqr, UnitKind::Controller),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("input.wheel.command"), "{e}");
}

/// The master's tolerance is the integrator's: a loose one changes the result by about
/// its size, a tight one reproduces the tight native run.
#[test]
fn the_masters_tolerance_drives_the_plant_units_integrator() {
    let mut set = tight();
    set.push(("simulation.duration", Value::Float(1.0)));
    let s = scenario("model-comparison/quarter-bump-hole.toml", &set);
    let want = *s
        .run()
        .unwrap()
        .channel("body.heave")
        .unwrap()
        .last()
        .unwrap();
    let end = |tol: Option<f64>| {
        let mut u = unit(&s, UnitKind::Plant);
        u.set(vr(&u, "road.embedded"), ValueType::Boolean, 1.0)
            .unwrap();
        u.setup_experiment(0.0, Some(1.0), tol).unwrap();
        u.enter_initialization().unwrap();
        u.exit_initialization().unwrap();
        for k in 0..100 {
            u.do_step(k as f64 * 0.01, 0.01).unwrap();
        }
        u.get(vr(&u, "body.heave"), ValueType::Real).unwrap()
    };
    let loose = (end(Some(1e-3)) - want).abs();
    let tight = (end(Some(1e-10)) - want).abs();
    assert!(tight < 1e-9 && loose > 10.0 * tight, "{tight:e} {loose:e}");
}

/// Many small steps end exactly at the stop time (the master's clock, not a sum of
/// steps), and a failed step puts the unit in its error phase until reset.
#[test]
fn small_steps_reach_the_stop_time_and_a_failed_step_needs_a_reset() {
    let s = scenario(
        "model-comparison/quarter-bump-hole.toml",
        &[("simulation.duration", Value::Float(0.03))],
    );
    let mut u = unit(&s, UnitKind::Plant);
    u.set(vr(&u, "road.embedded"), ValueType::Boolean, 1.0)
        .unwrap();
    start(&mut u, 0.03);
    let h = 1e-5;
    let mut t = 0.0;
    for _ in 0..3000 {
        u.do_step(t, h).unwrap();
        t += h; // the master's own sum, as FMPy keeps it
    }
    let e = u.do_step(t, h).unwrap_err().to_string();
    assert!(e.contains("road.embedded"), "{e}");
    let e = u.do_step(t, h).unwrap_err().to_string();
    assert!(e.contains("earlier step failed"), "{e}");
    assert!(u
        .set(vr(&u, "input.wheel.road"), ValueType::Real, 0.0)
        .is_err());
    assert!(u.get(vr(&u, "body.heave"), ValueType::Real).is_ok());
    u.reset();
    start(&mut u, 0.03);
    u.do_step(0.0, h).unwrap();
}

/// Abrupt road edges (the study's `edge = 0`) on the embedded road: every jump, with its
/// tyre-damper impulse, is applied once across the communication points, as in the
/// native run (the quarter and the full car, whose wheels cross each edge in turn).
#[test]
fn plant_unit_on_an_abrupt_road_applies_every_jump_once() {
    for rel in [
        "model-comparison/quarter-bump-hole.toml",
        "model-comparison/full-bump-hole.toml",
    ] {
        let mut set = tight();
        set.push(("simulation.duration", Value::Float(1.5)));
        set.push(("road.profile.edge", Value::Float(0.0)));
        let s = scenario(rel, &set);
        let rec = s.run().unwrap();
        let w = plant_against(&rec, &s, true, false);
        eprintln!("{rel}, edge = 0: worst {} at {:e}", w.channel, w.rel);
        assert!(w.rel < 1e-6, "{rel}: worst {} at {:e}", w.channel, w.rel);
    }
}
