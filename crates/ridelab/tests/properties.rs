//! Property tests (issue 9): invariants that must hold for every valid input, checked on
//! random vehicles and signals drawn by proptest (its default 256 cases per property are cut
//! to keep the suite quick; each case is a full linearisation or run).

use proptest::prelude::*;
use ridelab::analysis::{linearize, modes};
use ridelab::scenario::{parse_text, Scenario};
use std::path::Path;

fn scenario(text: &str) -> Scenario {
    Scenario::from_tree(
        parse_text(text).expect("TOML"),
        Path::new("."),
        "prop",
        &[],
        0,
    )
    .expect("valid scenario")
}

/// A study 002 vehicle with its masses, inertias, stiffnesses and dampings scaled.
fn scaled(preset: &str, mass: f64, k: f64) -> String {
    format!(
        r#"schema_version = 1
[vehicle]
preset = "{preset}"
[vehicle.body]
mass = {m}
pitch_inertia = {ip}
roll_inertia = {ir}
[vehicle.corner_defaults]
unsprung_mass = {mu}
spring = {{ stiffness = {ks} }}
damper = {{ type = "linear", coefficient = {c} }}
tire = {{ stiffness = {kt}, damping = 0.0, lift_off = false }}
[road]
speed = 20.0
profile = {{ type = "bump", start = 2.0, length = 1.0, height = 0.03 }}
[simulation]
duration = 1.5
output_rate = 200.0
"#,
        m = 1200.0 * mass,
        ip = 2100.0 * mass,
        ir = 1800.0 * mass,
        mu = 40.0 * mass,
        ks = 20_000.0 * k,
        c = 1_500.0 * k,
        kt = 180_000.0 * k,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Scaling every mass and inertia by s and every stiffness and damping by the same s
    /// leaves M⁻¹K and M⁻¹C, hence every mode (frequency and damping ratio), unchanged.
    #[test]
    fn scaling_masses_and_stiffnesses_together_keeps_the_modes(s in 0.1f64..10.0) {
        for preset in ["study002-half-pitch", "study002-full"] {
            let m0 = modes(&linearize(&scenario(&scaled(preset, 1.0, 1.0)).model).expect("linear").a).expect("modes");
            let m1 = modes(&linearize(&scenario(&scaled(preset, s, s)).model).expect("linear").a).expect("modes");
            prop_assert_eq!(m0.len(), m1.len());
            for (a, b) in m0.iter().zip(&m1) {
                prop_assert!((a.frequency_hz / b.frequency_hz - 1.0).abs() < 1e-8, "{preset}: {} vs {} Hz", a.frequency_hz, b.frequency_hz);
                prop_assert!((a.damping_ratio - b.damping_ratio).abs() < 1e-8);
            }
        }
    }

    /// A left-right symmetric full car on identical tracks does not roll: roll and roll
    /// acceleration stay at rounding level against heave, for any symmetric parameters.
    #[test]
    fn a_symmetric_full_car_on_identical_tracks_does_not_roll(mass in 0.5f64..2.0, k in 0.5f64..2.0) {
        let r = scenario(&scaled("study002-full", mass, k)).run().expect("run");
        let peak = |c: &str| r.channel(c).expect("channel").iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let heave = peak("body.heave_acc");
        prop_assert!(heave > 0.0);
        prop_assert!(peak("body.roll_acc") <= 1e-9 * heave, "roll {} vs heave {}", peak("body.roll_acc"), heave);
        let (fl, fr) = (r.channel("fl.travel").expect("fl"), r.channel("fr.travel").expect("fr"));
        for (a, b) in fl.iter().zip(fr) {
            prop_assert!((a - b).abs() <= 1e-9 * (1e-6 + a.abs()));
        }
    }

    /// Every metric of a finite signal is finite: the online metrics on arbitrary finite
    /// samples (up to ±1e6, any mix of constant and varying channels) never give NaN or inf.
    #[test]
    fn metrics_of_finite_signals_are_finite(
        a in prop::collection::vec(-1e6f64..1e6, 2..200),
        constant in -1e6f64..1e6,
    ) {
        use ridelab::metrics::OnlineMetrics;
        use ridelab::sim::Channel;
        let channels = vec![
            Channel::new("body.heave_acc", "m/s^2", "x"),
            Channel::new("wheel.tire_force", "N", "x"),
            Channel::new("wheel.travel", "m", "x"),
        ];
        let loads = vec![("wheel".to_string(), 3000.0)];
        let dt = 1e-3;
        let mut m = OnlineMetrics::new(&channels, &loads, dt, dt * (a.len() - 1) as f64).expect("valid");
        for v in &a {
            m.push_sample(&[*v, constant, 0.0]);
        }
        let metrics = m.finish().expect("finite");
        for k in metrics.iter() {
            prop_assert!(k.value.is_finite(), "{} = {}", k.name, k.value);
        }
    }
}

fn damper_of(table: &str) -> std::sync::Arc<dyn ridelab::element::DamperElement> {
    use ridelab::scenario::{build, deserialize_located, expand_damper_table};
    let mut v = parse_text(table).expect("toml");
    expand_damper_table(&mut v, "damper").expect("preset");
    let spec: ridelab::scenario::schema::DamperSpec = deserialize_located(v).expect("valid");
    build::damper(&spec, "damper").expect("valid damper")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    /// Every damper model dissipates over a closed cycle: the force loop under a sine
    /// stroke of any frequency (0.3–10 Hz), amplitude (1 mm–5 cm) and command in the
    /// damper's range encloses a positive area (the work done on the damper).
    #[test]
    fn every_damper_dissipates_over_a_cycle(
        f in 0.3f64..10.0,
        x in 1e-3f64..0.05,
        u in 0.0f64..1.0,
    ) {
        use ridelab::analysis::{characterize, SineTest};
        let models = [
            ("linear", "type = \"linear\"\ncoefficient = 1500.0\n", 0.0, 0.0),
            ("bilinear", "type = \"bilinear\"\nbump = 800.0\nrebound = 2400.0\n", 0.0, 0.0),
            ("spencer1997", "preset = \"spencer1997\"\n", 0.0, 2.25),
            ("study001", "preset = \"study001\"\n", 0.0, 2.0),
        ];
        for (name, table, lo, hi) in models {
            let d = damper_of(table);
            let test = SineTest { frequency: f, amplitude: x, cycles: 2.0, sample_rate: 400.0 * f };
            let command = lo + u * (hi - lo);
            let loops = characterize(
                d.as_ref(),
                &test,
                &[command],
                ridelab::sim::Method::Dopri5(ridelab::sim::Dopri5Settings { rtol: 1e-9, atol: 1e-12, max_step: 1e-3 }),
            )
            .expect("run");
            prop_assert!(loops[0].loop_area > 0.0, "{name} at {f} Hz, {x} m, command {command}: {} J", loops[0].loop_area);
        }
    }
}
