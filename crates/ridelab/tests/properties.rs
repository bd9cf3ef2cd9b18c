//! Property tests (issue 9): invariants that must hold for every valid input, checked on
//! random vehicles and signals drawn by proptest (its default 256 cases per property are cut
//! to keep the suite quick; each case is a full linearisation or run).

use proptest::prelude::*;
// Fixed seeds: the same cases on every run (deterministic CI); PROPTEST_RNG_SEED or a
// changed seed explores others.
use proptest::test_runner::RngSeed;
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
    #![proptest_config(ProptestConfig { cases: 24, rng_seed: RngSeed::Fixed(1), ..ProptestConfig::default() })]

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
    #![proptest_config(ProptestConfig { cases: 16, rng_seed: RngSeed::Fixed(2), ..ProptestConfig::default() })]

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

/// The quarter car of study 002 without any damping (suspension or tyre), masses and
/// stiffnesses scaled, driven over a bump.
fn undamped_quarter(mass: f64, k: f64) -> String {
    format!(
        r#"schema_version = 1
[vehicle]
preset = "study002-quarter"
[vehicle.body]
mass = {m}
[vehicle.corner_defaults]
unsprung_mass = {mu}
spring = {{ stiffness = {ks} }}
damper = {{ type = "linear", coefficient = 0.0 }}
tire = {{ stiffness = {kt}, damping = 0.0, lift_off = false }}
[road]
speed = 20.0
profile = {{ type = "bump", start = 1.0, length = 1.0, height = 0.02 }}
[simulation]
duration = 1.5
output_rate = 400.0
rtol = 1e-10
atol = 1e-13
"#,
        m = 300.0 * mass,
        mu = 50.0 * mass,
        ks = 18_000.0 * k,
        kt = 180_000.0 * k,
    )
}

/// The half car in pitch that is half of the full car of [`scaled`]: half the body mass
/// and pitch inertia on the same corners and axle positions.
fn half_of_full(mass: f64, k: f64) -> String {
    scaled("study002-half-pitch", mass, k)
        .replace(
            &format!("mass = {}", 1200.0 * mass),
            &format!("mass = {}", 600.0 * mass),
        )
        .replace(
            &format!("pitch_inertia = {}", 2100.0 * mass),
            &format!("pitch_inertia = {}", 1050.0 * mass),
        )
        .replace(&format!("roll_inertia = {}\n", 1800.0 * mass), "")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, rng_seed: RngSeed::Fixed(3), ..ProptestConfig::default() })]

    /// Energy balance of an undamped linear car: once the road is flat again (after the
    /// bump), ½ m_s ż_s² + ½ m_u ż_u² + ½ k_s (z_s − z_u)² + ½ k_t (z_u − z_r)² (deviations
    /// from static equilibrium, where gravity and the preloads cancel) stays constant, for
    /// any masses and stiffnesses ×0.5–2.
    #[test]
    fn an_undamped_car_keeps_its_energy(mass in 0.5f64..2.0, k in 0.5f64..2.0) {
        let r = scenario(&undamped_quarter(mass, k)).run().expect("run");
        let ch = |c: &str| r.channel(c).unwrap_or_else(|| panic!("{c}")).to_vec();
        let (vb, vw, travel, zw, zr) = (
            ch("body.heave_vel"),
            ch("wheel.wheel_vel"),
            ch("wheel.travel"),
            ch("wheel.wheel"),
            ch("wheel.road"),
        );
        let (ms, mu, ks, kt) = (300.0 * mass, 50.0 * mass, 18_000.0 * k, 180_000.0 * k);
        let energy: Vec<f64> = (0..r.t.len())
            .map(|j| {
                0.5 * ms * vb[j] * vb[j]
                    + 0.5 * mu * vw[j] * vw[j]
                    + 0.5 * ks * travel[j] * travel[j]
                    + 0.5 * kt * (zw[j] - zr[j]).powi(2)
            })
            .collect();
        // The bump ends at s = 2 m, t = 0.1 s; compare every later sample with the first.
        let after: Vec<f64> = r.t.iter().zip(&energy).filter(|(t, _)| **t >= 0.11).map(|(_, e)| *e).collect();
        prop_assert!(after[0] > 1.0, "the bump puts energy in: {} J", after[0]);
        for e in &after {
            prop_assert!((e / after[0] - 1.0).abs() < 1e-6, "{e} J vs {} J", after[0]);
        }
    }

    /// The full car on identical tracks pitches exactly as the half car with half its
    /// body mass and pitch inertia on the same corners, for any masses and stiffnesses
    /// ×0.5–2 (the full car is two such half cars side by side).
    #[test]
    fn the_full_car_on_identical_tracks_is_the_half_car_in_pitch(mass in 0.5f64..2.0, k in 0.5f64..2.0) {
        let full = scenario(&scaled("study002-full", mass, k)).run().expect("full");
        let half = scenario(&half_of_full(mass, k)).run().expect("half");
        for c in ["body.pitch", "body.heave", "body.pitch_acc"] {
            let (a, b) = (full.channel(c).expect("full"), half.channel(c).expect("half"));
            let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            prop_assert!(peak > 0.0);
            let err = a.iter().zip(b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
            // The two adaptive runs take different steps: agreement to the tolerance's
            // order (a pitch inertia 1 % off misses by 1e-3 and more).
            prop_assert!(err <= 1e-5 * peak, "{c}: {err} of {peak}");
        }
    }
}
