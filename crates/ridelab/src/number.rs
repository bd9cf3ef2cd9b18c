//! Number text for every ridelab CSV, table and label: the shortest text that reads back
//! as the same f64, `0` for ±0, plain decimal for 1e-5 ≤ |v| < 1e16 (`0.25`, `2701`) and
//! exponent form outside it (`1.4020053960178293e-18`, `3e20`).
//!
//! The exponent form bounds the text at 24 characters (`-1.2345678901234567e-308`);
//! Rust's plain `{}` would write a value near 1e-300 with 300 zeros. That bound is what
//! the size check before a long run relies on (`sim::timeseries::CSV_BYTES_PER_VALUE`).

use std::fmt::Write as _;

/// Below this magnitude (and at or above [`LARGE`]) numbers are written in exponent form.
pub const SMALL: f64 = 1e-5;
/// See [`SMALL`].
pub const LARGE: f64 = 1e16;

/// Appends the text of `v` to `s`.
pub fn push(s: &mut String, v: f64) {
    if v == 0.0 {
        s.push('0');
    } else if v.abs() < SMALL || v.abs() >= LARGE {
        let _ = write!(s, "{v:e}");
    } else {
        let _ = write!(s, "{v}");
    }
}

/// The text of `v`.
pub fn format(v: f64) -> String {
    let mut s = String::new();
    push(&mut s, v);
    s
}

/// [`format`] of `v` rounded to 3 significant digits, for sizes quoted in messages
/// (`6e303` rather than `6.000000000000001e303`).
pub fn format_approx(v: f64) -> String {
    format(format!("{v:.2e}").parse::<f64>().unwrap_or(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_exactly_and_stay_short() {
        for (v, text) in [
            (0.0, "0"),
            (-0.0, "0"),
            (2701.0, "2701"),
            (0.25, "0.25"),
            (-0.000012345678901234568, "-0.000012345678901234568"),
            (1.4020053960178293e-18, "1.4020053960178293e-18"),
            (3e20, "3e20"),
            (-1.2345678901234567e-308, "-1.2345678901234567e-308"),
        ] {
            assert_eq!(format(v), text);
        }
        // Round trip and the 24-character bound over many magnitudes.
        let mut x = 1.2345678901234567e-308_f64;
        while x < 1e308 {
            for v in [x, -x, x * 0.987654321] {
                let t = format(v);
                assert_eq!(t.parse::<f64>().ok(), Some(v), "{t}");
                assert!(t.len() <= 24, "{t} is {} characters", t.len());
            }
            x *= 7.3;
        }
    }
}
