//! Responses against independent SciPy solutions (tests/fixtures/make_fixtures.py).

mod common;
use common::*;

fn compare(rec: &ridelab::sim::Recording, csv: &str, tol: f64) {
    let (names, cols) = read_csv(&fixture(csv));
    assert_eq!(rec.t.len(), cols[0].len(), "sample count");
    for (k, t) in cols[0].iter().enumerate() {
        assert!((rec.t[k] - t).abs() < 1e-12, "time grid");
    }
    for (name, col) in names.iter().zip(&cols).skip(1) {
        let ours = rec
            .channel(name)
            .unwrap_or_else(|| panic!("channel {name} missing"));
        let e = max_abs_diff_rel_peak(ours, col);
        eprintln!("{csv} {name}: {e:e}");
        assert!(
            e < tol,
            "{name}: max error {e:e} of its peak (tolerance {tol:e})"
        );
    }
}

#[test]
fn quarter_car_bump_hole_matches_scipy_dop853() {
    let s = scenario(&format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[road]\nspeed = 30.0\nprofile = {}\n[simulation]\nduration = 3.0\noutput_rate = 500.0\nrtol = 1e-10\natol = 1e-12\n",
        bump_hole_a(3.0)
    ));
    let rec = s.run().expect("run");
    compare(&rec, "quarter_bump_hole.csv", 1e-8);
}

#[test]
fn quarter_car_rk4_matches_scipy() {
    let s = scenario(&format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[road]\nspeed = 30.0\nprofile = {}\n[simulation]\nduration = 3.0\noutput_rate = 500.0\nintegrator = \"rk4\"\nstep = 2e-4\n",
        bump_hole_a(3.0)
    ));
    let rec = s.run().expect("run");
    compare(&rec, "quarter_bump_hole.csv", 1e-6);
}

#[test]
fn quarter_car_rosenbrock_matches_scipy() {
    let s = scenario(&format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[road]\nspeed = 30.0\nprofile = {}\n[simulation]\nduration = 3.0\noutput_rate = 500.0\nintegrator = \"rosenbrock\"\nrtol = 1e-10\natol = 1e-12\n",
        bump_hole_a(3.0)
    ));
    let rec = s.run().expect("run");
    compare(&rec, "quarter_bump_hole.csv", 1e-6);
}

#[test]
fn full_car_two_tracks_matches_scipy_dop853() {
    let s = scenario(&format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-full\"\n[road]\nspeed = 30.0\nleft = {}\nright = {}\n[simulation]\nduration = 3.0\noutput_rate = 500.0\nrtol = 1e-10\natol = 1e-12\n",
        bump_hole_a(3.0),
        bump_hole_a(12.0)
    ));
    let rec = s.run().expect("run");
    compare(&rec, "full_two_track.csv", 1e-8);
}
