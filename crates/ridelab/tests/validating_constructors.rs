//! The library's own types refuse invalid physical values (issue 14, "Validating
//! constructors"): a `VehicleModel` or an element built from Rust, without any TOML, with
//! a negative mass, a NaN or negative stiffness or a negative damping coefficient is a
//! typed error naming the value, not a model that runs.

use ridelab::element::{Affine, BilinearDamper, BoucWenMr, Coil, CommandUnit, LinearDamper};
use ridelab::element::{DamperElement, LinearSpring};
use ridelab::road::{Motion, Road, Step};
use ridelab::vehicle::{Body, Corner, Loads, Tire, Topology, Vehicle, VehicleModel};
use ridelab::Error;
use std::sync::Arc;

/// Study 002's quarter car (300 kg, 60 kg, 16 kN/m, 1 kN·s/m, 190 kN/m), built in Rust.
fn quarter() -> Vehicle {
    Vehicle {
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
                lift_off: false,
            },
            spring: Some(LinearSpring {
                stiffness: 16_000.0,
            }),
            damper: Some(Arc::new(LinearDamper {
                coefficient: 1_000.0,
            })),
            actuator: None,
            mcpherson: None,
        }],
        seat: None,
        anti_roll_bars: Vec::new(),
        gravity: ridelab::vehicle::STANDARD_GRAVITY,
    }
}

fn road() -> Road {
    let step = Arc::new(Step {
        at: 1.0,
        height: 0.05,
        rise_length: 0.5,
    });
    Road {
        left: step.clone(),
        right: step,
        motion: Motion::constant(0.0, 10.0).expect("motion"),
    }
}

fn refused(v: Vehicle) -> (String, String) {
    match VehicleModel::new(v, road(), Loads::default()) {
        Err(Error::Invalid { path, message }) => (path, message),
        Err(other) => panic!("not a located error: {other}"),
        Ok(_) => panic!("an invalid vehicle was accepted"),
    }
}

#[test]
fn the_valid_quarter_car_builds() {
    assert!(VehicleModel::new(quarter(), road(), Loads::default()).is_ok());
}

#[test]
fn a_negative_body_mass_is_refused() {
    let mut v = quarter();
    v.body.mass = -600.0;
    let (path, message) = refused(v);
    assert_eq!(path, "vehicle.body.mass");
    assert!(message.contains("-600"), "{message}");
}

#[test]
fn nan_or_negative_stiffnesses_are_refused() {
    let mut v = quarter();
    v.corners[0].spring = Some(LinearSpring {
        stiffness: f64::NAN,
    });
    assert_eq!(refused(v).0, "vehicle.corners.wheel.spring.stiffness");
    let mut v = quarter();
    v.corners[0].spring = Some(LinearSpring { stiffness: -1.0 });
    assert_eq!(refused(v).0, "vehicle.corners.wheel.spring.stiffness");
    let mut v = quarter();
    v.corners[0].tire.stiffness = -190_000.0;
    assert_eq!(refused(v).0, "vehicle.corners.wheel.tire.stiffness");
    let mut v = quarter();
    v.corners[0].unsprung_mass = f64::INFINITY;
    assert_eq!(refused(v).0, "vehicle.corners.wheel.unsprung_mass");
    assert!(LinearSpring::new(-5.0).is_err());
    assert!(LinearSpring::new(5.0).is_ok());
}

#[test]
fn negative_damping_is_refused() {
    let mut v = quarter();
    v.corners[0].damper = Some(Arc::new(LinearDamper {
        coefficient: -1_000.0,
    }));
    assert_eq!(refused(v).0, "vehicle.corners.wheel.damper.coefficient");
    let mut v = quarter();
    v.corners[0].tire.damping = -1.0;
    assert_eq!(refused(v).0, "vehicle.corners.wheel.tire.damping");
    assert!(LinearDamper::new(-1.0).is_err());
    assert!(BilinearDamper::new(1_000.0, f64::NAN).is_err());
    assert!(BilinearDamper::new(1_000.0, 3_000.0).is_ok());
}

#[test]
fn an_mr_damper_with_negative_damping_over_its_range_is_refused() {
    let coil = Coil {
        eta: 100.0,
        min: 0.0,
        max: 2.0,
        unit: CommandUnit::Ampere,
    };
    // c(i) = 500 − 400 i is negative at 2 A.
    let d = BoucWenMr {
        c: Affine {
            a: 500.0,
            b: -400.0,
        },
        k: Affine::constant(0.0),
        alpha: Affine { a: 100.0, b: 500.0 },
        gamma: 3e4,
        beta: 3e4,
        delta: 100.0,
        n: 2.0,
        coil,
    };
    let e = d.validate("damper").expect_err("negative damping accepted");
    assert!(e.to_string().starts_with("damper.c:"), "{e}");
    let mut v = quarter();
    v.corners[0].damper = Some(Arc::new(d.clone()));
    assert_eq!(refused(v).0, "vehicle.corners.wheel.damper.c");
    // A coil with no range, and an exponent below 1.
    let bad_coil = BoucWenMr {
        coil: Coil { max: 0.0, ..coil },
        c: Affine::constant(500.0),
        ..d.clone()
    };
    assert!(bad_coil.validate("d").is_err());
    let bad_n = BoucWenMr {
        n: 0.5,
        c: Affine::constant(500.0),
        ..d
    };
    assert_eq!(
        bad_n.validate("d").expect_err("n").to_string(),
        "d.n: must be a finite number >= 1, got 0.5"
    );
}
