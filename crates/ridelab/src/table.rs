//! Piecewise-linear time tables (loads, speed, open-loop commands).

use crate::error::{Error, Result};

/// y(t) through (t_k, y_k), t strictly increasing, linear in between and held at the
/// first / last value outside. Its knots are breakpoints of any model that uses it.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeTable {
    t: Vec<f64>,
    y: Vec<f64>,
}

impl TimeTable {
    /// Builds a table; `path` names it in errors (e.g. `loads.pitch_moment`).
    pub fn new(t: Vec<f64>, y: Vec<f64>, path: &str) -> Result<Self> {
        if t.is_empty() || t.len() != y.len() {
            return Err(Error::invalid(
                path,
                format!(
                    "needs non-empty `t` and `value` lists of equal length, got {} and {}",
                    t.len(),
                    y.len()
                ),
            ));
        }
        for k in 0..t.len() {
            if !t[k].is_finite() || !y[k].is_finite() {
                return Err(Error::invalid(
                    path,
                    format!("entry {}: non-finite value", k + 1),
                ));
            }
            if k > 0 && t[k] <= t[k - 1] {
                return Err(Error::invalid(
                    path,
                    format!("entry {}: times must increase strictly", k + 1),
                ));
            }
        }
        Ok(Self { t, y })
    }

    /// Value at time `time`.
    pub fn value(&self, time: f64) -> f64 {
        let n = self.t.len();
        if time <= self.t[0] {
            return self.y[0];
        }
        if time >= self.t[n - 1] {
            return self.y[n - 1];
        }
        let k = self.t.partition_point(|&x| x <= time) - 1;
        let w = (time - self.t[k]) / (self.t[k + 1] - self.t[k]);
        self.y[k] + w * (self.y[k + 1] - self.y[k])
    }

    /// Knot times.
    pub fn knots(&self) -> &[f64] {
        &self.t
    }
}
