//! Controllers bind to a plant by name (issue 14, "Binding by name"): a gain designed on
//! one state order applies unchanged to a plant that orders its states differently, and a
//! design on other names is refused with a typed error that lists both sides.
#![allow(clippy::unwrap_used)]

use ridelab::control::{Controller, PdcController, StateFeedback};
use ridelab::scenario::Scenario;
use ridelab::sim::{Channel, Plant, Recording, Runner};
use ridelab::Error;
use std::path::Path;

fn lqr_scenario() -> Scenario {
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../studies/active-quarter-car/lqr.toml");
    Scenario::from_file(&file, &[]).unwrap()
}

/// The same plant with its state vector reversed and its commands named in the same
/// way: only the order of the states differs.
struct Reversed<'a> {
    inner: &'a dyn Plant,
    names: Vec<String>,
}

impl<'a> Reversed<'a> {
    fn new(inner: &'a dyn Plant) -> Self {
        let mut names = inner.state_names().to_vec();
        names.reverse();
        Self { inner, names }
    }
    fn to_inner(x: &[f64]) -> Vec<f64> {
        x.iter().rev().copied().collect()
    }
}

impl Plant for Reversed<'_> {
    fn state_names(&self) -> &[String] {
        &self.names
    }
    fn command_names(&self) -> &[String] {
        self.inner.command_names()
    }
    fn initial_state(&self) -> Vec<f64> {
        Self::to_inner(&self.inner.initial_state())
    }
    fn rhs(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let mut d = vec![0.0; dx.len()];
        self.inner.rhs(t, &Self::to_inner(x), u, &mut d);
        for (o, v) in dx.iter_mut().zip(d.iter().rev()) {
            *o = *v;
        }
    }
    fn channels(&self) -> &[Channel] {
        self.inner.channels()
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        self.inner.outputs(t, &Self::to_inner(x), u, y);
    }
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        self.inner.breakpoints(t0, t1)
    }
    fn n_events(&self) -> usize {
        self.inner.n_events()
    }
    fn events(&self, t: f64, x: &[f64], u: &[f64], g: &mut [f64]) {
        self.inner.events(t, &Self::to_inner(x), u, g);
    }
}

fn column<'r>(r: &'r Recording, name: &str) -> &'r [f64] {
    let k = r.channels.iter().position(|c| c.name == name).unwrap();
    &r.data[k]
}

#[test]
fn an_lqr_gain_applies_by_name_to_a_plant_with_another_state_order() {
    let s = lqr_scenario();
    let design = s.lqr().cloned().unwrap();
    let mut direct = StateFeedback::from_design(0.001, &design).unwrap();
    let a = Runner::run(&s.model, &mut direct, &s.settings).unwrap();
    // The scenario's own controller is the same law.
    let own = s.run().unwrap();
    assert_eq!(own.data, a.data);

    let reversed = Reversed::new(&s.model);
    assert_ne!(reversed.state_names(), s.model.state_names());
    let mut by_name = StateFeedback::from_design(0.001, &design).unwrap();
    let b = Runner::run(&reversed, &mut by_name, &s.settings).unwrap();
    for ch in ["body.heave_acc", "wheel.travel", "wheel.actuator_force"] {
        let (ya, yb) = (column(&a, ch), column(&b, ch));
        let peak = ya.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(peak > 0.0, "{ch} is zero: the test would prove nothing");
        let worst = ya
            .iter()
            .zip(yb)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 1e-9 * peak, "{ch}: {worst} of {peak}");
    }

    // The same gain applied by position (the old binding by count) is wrong on the
    // reversed plant: that is what binding by name prevents.
    let mut rev_names = design.states.clone();
    rev_names.reverse();
    let mut by_position = StateFeedback::new(
        0.001,
        design.solution.k.clone(),
        rev_names,
        design.inputs.clone(),
    )
    .unwrap();
    let c = Runner::run(&reversed, &mut by_position, &s.settings);
    let differs = match c {
        Err(_) => true,
        Ok(c) => column(&c, "body.heave_acc") != column(&a, "body.heave_acc"),
    };
    assert!(differs, "misapplied gain gave the same trajectory");
}

#[test]
fn a_gain_on_other_state_names_is_refused_with_both_lists() {
    let s = lqr_scenario();
    let design = s.lqr().cloned().unwrap();
    let mut states = design.states.clone();
    states[0] = "z_f".into();
    let mut wrong = StateFeedback::new(
        0.001,
        design.solution.k.clone(),
        states,
        design.inputs.clone(),
    )
    .unwrap();
    let e = match Runner::new(&s.model, &mut wrong, s.settings.method, 1.0) {
        Err(e) => e,
        Ok(_) => panic!("bound to the wrong states"),
    };
    match &e {
        Error::Binding(b) => {
            assert_eq!(b.controller, "lqr");
            assert_eq!(b.kind, "state");
            assert_eq!(b.missing, vec!["z_f".to_string()]);
            assert_eq!(b.offered, s.model.state_names());
        }
        other => panic!("not a binding error: {other:?}"),
    }
    assert!(e.to_string().contains("no state `z_f`"), "{e}");

    // A command the design does not know is refused too.
    let mut wrong = StateFeedback::new(
        0.001,
        design.solution.k.clone(),
        design.states.clone(),
        vec!["front.command".into()],
    )
    .unwrap();
    let e = Runner::new(&s.model, &mut wrong, s.settings.method, 1.0)
        .err()
        .unwrap();
    assert!(e.to_string().contains("no command `front.command`"), "{e}");
}

#[test]
fn a_pdc_law_designed_on_the_ts_half_car_is_refused_by_a_plant_without_its_states() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let half = Scenario::from_file(&root.join("studies/halfcar-mr-ts/halfcar.toml"), &[]).unwrap();
    let model = ridelab::ts::VehicleTs::new(&half.model, &[0.965, 0.965]).unwrap();
    let ts = ridelab::fuzzy::takagi_sugeno::build(&model).unwrap();
    let gains = vec![nalgebra::DMatrix::zeros(ts.inputs.len(), ts.states.len()); ts.rules.len()];
    let mut pdc = PdcController::new("pdc", model, ts, gains, 0.001, None, false).unwrap();
    // The quarter car has none of the half car's states.
    let s = lqr_scenario();
    let e = Runner::new(&s.model, &mut pdc, s.settings.method, 1.0)
        .err()
        .unwrap();
    match &e {
        Error::Binding(b) => {
            assert_eq!(b.controller, "pdc");
            assert!(
                b.missing.contains(&"front.damper.z".to_string()),
                "{:?}",
                b.missing
            );
        }
        other => panic!("not a binding error: {other:?}"),
    }
    assert_eq!(pdc.name(), "pdc");
}
