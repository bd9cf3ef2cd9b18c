//! Deterministic text formats for output files: numbers, CSV and JSON.

use std::fmt::Write as _;

/// Formats a number for CSV text and messages ([`ridelab::number::format`]): shortest
/// round-trip text, `0` for ±0, exponent form for tiny and huge magnitudes.
pub fn num(v: f64) -> String {
    ridelab::number::format(v)
}

/// CSV text from a header and columns of equal length. Cells that are `None` stay empty.
pub fn csv(header: &[String], columns: &[Vec<Option<f64>>]) -> String {
    let rows = columns.first().map_or(0, |c| c.len());
    let mut s = header
        .iter()
        .map(|h| ridelab::study::batch::table::csv_field(h))
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    for r in 0..rows {
        for (j, col) in columns.iter().enumerate() {
            if j > 0 {
                s.push(',');
            }
            if let Some(v) = col[r] {
                let _ = write!(s, "{}", num(v));
            }
        }
        s.push('\n');
    }
    s
}

/// Pretty JSON with a trailing newline.
pub fn json(v: &serde_json::Value) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_else(|_| "null".into());
    s.push('\n');
    s
}
