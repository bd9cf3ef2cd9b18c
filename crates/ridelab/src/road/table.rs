//! Measured profile from a table (distance, height), linearly interpolated.

use super::Profile;
use crate::error::{Error, Result};

/// Piecewise-linear profile through measured points (s_k, h_k), s strictly increasing.
/// Before the first point the height is h_0, after the last h_N (slope 0). Every row is a
/// breakpoint (the slope jumps there).
#[derive(Debug, Clone, PartialEq)]
pub struct TableProfile {
    s: Vec<f64>,
    h: Vec<f64>,
}

impl TableProfile {
    /// Builds the profile; `path` names the input in errors (e.g. `road.left.file`).
    pub fn new(s: Vec<f64>, h: Vec<f64>, path: &str) -> Result<Self> {
        if s.len() != h.len() {
            return Err(Error::invalid(
                path,
                "distance and height columns differ in length",
            ));
        }
        if s.len() < 2 {
            return Err(Error::invalid(
                path,
                format!("needs at least 2 rows, got {}", s.len()),
            ));
        }
        for (k, (si, hi)) in s.iter().zip(&h).enumerate() {
            if !si.is_finite() || !hi.is_finite() {
                return Err(Error::invalid(
                    path,
                    format!("row {}: non-finite value", k + 1),
                ));
            }
            if k > 0 && *si <= s[k - 1] {
                return Err(Error::invalid(
                    path,
                    format!(
                        "row {}: distance {} is not greater than the previous {} (distance must increase strictly)",
                        k + 1,
                        si,
                        s[k - 1]
                    ),
                ));
            }
        }
        Ok(Self { s, h })
    }

    /// Index k with s_k <= x < s_{k+1}, for x inside the table.
    fn segment(&self, x: f64) -> usize {
        let k = self.s.partition_point(|&v| v <= x);
        k.saturating_sub(1).min(self.s.len() - 2)
    }
}

impl Profile for TableProfile {
    fn height(&self, x: f64) -> f64 {
        let n = self.s.len();
        if x <= self.s[0] {
            return self.h[0];
        }
        if x >= self.s[n - 1] {
            return self.h[n - 1];
        }
        let k = self.segment(x);
        let w = (x - self.s[k]) / (self.s[k + 1] - self.s[k]);
        self.h[k] + w * (self.h[k + 1] - self.h[k])
    }
    fn slope(&self, x: f64) -> f64 {
        let n = self.s.len();
        if x < self.s[0] || x >= self.s[n - 1] {
            return 0.0;
        }
        let k = self.segment(x);
        (self.h[k + 1] - self.h[k]) / (self.s[k + 1] - self.s[k])
    }
    fn breakpoints(&self) -> Vec<f64> {
        self.s.clone()
    }
}
