//! One run from Rust, without a scenario file: study 002's quarter car (300 kg body,
//! 60 kg wheel, 16 kN/m spring, 1 kN·s/m damper, 190 kN/m tyre) over a 5 cm, 2 m long
//! bump at 10 m/s, passive, integrated by DOPRI5. The vehicle validates itself: a
//! negative mass here would be an `Error::Invalid` naming `vehicle.body.mass`.
//!
//! `cargo run -p ridelab --example run_from_rust` (also run by `cargo test`).

use ridelab::control::Passive;
use ridelab::element::{LinearDamper, LinearSpring};
use ridelab::road::{Bump, Motion, Road};
use ridelab::sim::{Dopri5Settings, Method, RunSettings, Runner};
use ridelab::vehicle::{Body, Corner, Loads, Tire, Topology, Vehicle, VehicleModel};
use std::sync::Arc;

fn main() -> ridelab::Result<()> {
    let vehicle = Vehicle {
        topology: Topology::Quarter,
        body: Body {
            mass: 300.0,
            pitch_inertia: 0.0,
            roll_inertia: 0.0,
        },
        corners: vec![Corner {
            id: "wheel".into(),
            x: 0.0,
            y: 0.0,
            unsprung_mass: 60.0,
            tire: Tire {
                stiffness: 190_000.0,
                damping: 0.0,
                lift_off: true,
            },
            spring: Some(LinearSpring::new(16_000.0)?),
            damper: Some(Arc::new(LinearDamper::new(1_000.0)?)),
            actuator: None,
            mcpherson: None,
        }],
        seat: None,
        anti_roll_bars: Vec::new(),
        gravity: ridelab::vehicle::STANDARD_GRAVITY,
    };
    let bump = Arc::new(Bump {
        start: 5.0,
        length: 2.0,
        height: 0.05,
    });
    let road = Road {
        left: bump.clone(),
        right: bump,
        motion: Motion::constant(0.0, 10.0)?,
    };
    let model = VehicleModel::new(vehicle, road, Loads::default())?;
    let settings = RunSettings {
        duration: 3.0,
        output_rate: 1000.0,
        method: Method::Dopri5(Dopri5Settings::default()),
    };
    let rec = Runner::run(&model, &mut Passive, &settings)?;
    let k = rec
        .channels
        .iter()
        .position(|c| c.name == "body.heave_acc")
        .ok_or(ridelab::Error::invalid("channels", "no body.heave_acc"))?;
    let peak = rec.data[k].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!(
        "body.heave_acc peak {peak:.3} m/s² over {} samples, {} steps",
        rec.t.len(),
        rec.stats.steps
    );
    // The bump must move the body, and the recording must span the run.
    assert_eq!(rec.t.len(), 3001);
    assert!(peak > 0.5 && peak.is_finite(), "peak {peak}");
    Ok(())
}

/// `cargo test` builds examples with `test = true` as test binaries: run `main` there.
#[test]
fn example_runs() -> ridelab::Result<()> {
    main()
}
