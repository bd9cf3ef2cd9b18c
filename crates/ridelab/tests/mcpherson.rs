//! The planar McPherson quarter car against the linear quarter car with its equivalent
//! wheel rate (source study 002 §6.4; Must-show of issue 5).

mod common;
use common::*;
use ridelab::analysis::{linearize, modes};

fn bump(preset: &str, height: f64) -> String {
    format!(
        "schema_version = 1\n[vehicle]\npreset = \"{preset}\"\n[road]\nspeed = 20.0\nprofile = {{ type = \"bump\", start = 2.0, length = 2.0, height = {height:e} }}\n[simulation]\nduration = 2.5\noutput_rate = 1000.0\nrtol = 1e-10\natol = 1e-13\n"
    )
}

#[test]
fn small_amplitude_response_matches_the_equivalent_linear_quarter_car() {
    // A 1 mm (1 − cos) bump: the kinematics stay linear to well under 1 %.
    let m = scenario(&bump("hong1999-mcpherson-quarter", 1e-3))
        .run()
        .expect("mcpherson");
    let l = scenario(&bump("hong1999-linear-equivalent", 1e-3))
        .run()
        .expect("linear");
    for ch in [
        "body.heave",
        "body.heave_acc",
        "wheel.wheel",
        "wheel.travel",
        "wheel.tire_force",
    ] {
        let e = max_abs_diff_rel_peak(m.channel(ch).expect("m"), l.channel(ch).expect("l"));
        assert!(e < 0.02, "{ch}: {e:e} of the peak (2 % allowed)");
        assert!(
            e < 5e-3,
            "{ch}: {e:e} — much closer than the 2 % bar at this amplitude"
        );
    }
    // Camber, strut length and track change are recorded channels.
    for ch in [
        "wheel.camber",
        "wheel.strut_length",
        "wheel.track_change",
        "wheel.strut_force",
    ] {
        assert!(m.channel(ch).is_some(), "{ch}");
    }
    let camber = m.channel("wheel.camber").expect("camber");
    assert!(
        camber.iter().any(|c| c.abs() > 1e-5),
        "camber moves with the wheel"
    );
}

#[test]
fn linearisation_gives_the_equivalent_wheel_rate_modes() {
    let m = scenario(&bump("hong1999-mcpherson-quarter", 1e-3));
    let l = scenario(&bump("hong1999-linear-equivalent", 1e-3));
    let (mm, ml) = (
        modes(&linearize(&m.model).expect("lin").a).expect("modes"),
        modes(&linearize(&l.model).expect("lin").a).expect("modes"),
    );
    assert_eq!(mm.len(), ml.len());
    for (a, b) in mm.iter().zip(&ml) {
        let e = (a.eigenvalue - b.eigenvalue).norm() / b.eigenvalue.norm();
        assert!(e < 1e-6, "{} vs {} ({e:e})", a.eigenvalue, b.eigenvalue);
    }
}

#[test]
fn large_bump_shows_the_kinematic_nonlinearity() {
    let m = scenario(&bump("hong1999-mcpherson-quarter", 0.1))
        .run()
        .expect("m");
    let l = scenario(&bump("hong1999-linear-equivalent", 0.1))
        .run()
        .expect("l");
    let e = max_abs_diff_rel_peak(
        m.channel("wheel.travel").expect("m"),
        l.channel("wheel.travel").expect("l"),
    );
    assert!(e > 0.02, "at 0.1 m the geometry matters ({e:e})");
    // At rest everything is at equilibrium.
    let s = scenario(&bump("hong1999-mcpherson-quarter", 0.0))
        .run()
        .expect("flat");
    assert!(s
        .channel("body.heave")
        .expect("z")
        .iter()
        .all(|z| z.abs() < 1e-12));
}

#[test]
fn mcpherson_input_is_validated() {
    let half = "schema_version = 1\n[vehicle]\npreset = \"study002-half-pitch\"\n[vehicle.corner_defaults]\nmcpherson = { alpha_deg = 75.0, l12 = 0.66, l23 = 0.35, l24 = 0.35 }\n[road]\nspeed = 20.0\n[simulation]\nduration = 1.0\n";
    assert!(scenario_err(half)
        .to_string()
        .contains("available on the quarter car"));
    let bad = bump("hong1999-mcpherson-quarter", 1e-3).replace(
        "[road]",
        "[vehicle.corner_defaults.mcpherson]\nl24 = -0.35\n[road]",
    );
    assert!(scenario_err(&bad)
        .to_string()
        .contains("mcpherson.l24: must be a finite number > 0"));
}
