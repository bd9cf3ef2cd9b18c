//! Arbitrary text through the CSV road reader (`parse_csv_road`: header, comments,
//! columns, numbers), then, for what is accepted, the table profile of each track
//! (`TableProfile::new`: ordering, finiteness) evaluated at and between its knots and
//! beyond both ends: heights and slopes must be finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ridelab::road::{Profile, TableProfile};
use ridelab::scenario::build::parse_csv_road;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok((s, l, r)) = parse_csv_road(text, "fuzz.csv", "road.profile.file") else {
        return;
    };
    for h in [l, r] {
        let Ok(p) = TableProfile::new(s.clone(), h, "road.profile.file") else {
            continue;
        };
        let mut xs: Vec<f64> = Vec::new();
        for w in s.windows(2) {
            xs.extend([w[0], 0.5 * (w[0] + w[1]), w[1]]);
        }
        if let (Some(&a), Some(&b)) = (s.first(), s.last()) {
            xs.extend([a - 1.0, b + 1.0, f64::MAX, f64::MIN]);
        }
        for x in xs {
            let (y, dy) = p.height_slope(x);
            assert!(
                y.is_finite() && dy.is_finite(),
                "h({x}) = {y}, h'({x}) = {dy}"
            );
        }
        for b in p.breakpoints() {
            assert!(b.is_finite(), "breakpoint {b}");
        }
    }
});
