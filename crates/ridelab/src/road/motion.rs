//! Forward motion of the vehicle: speed against time, and the distance it gives.

use crate::error::{Error, Result};

/// Forward speed V(t) (m/s), piecewise linear through (t_k, v_k) and held constant
/// outside the table; the front axle is at s(t) = start + ∫₀ᵗ V dτ (m). Speed must stay
/// > 0 so that s(t) is invertible (needed to turn road breakpoints into times).
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    start: f64,
    t: Vec<f64>,
    v: Vec<f64>,
    /// s at each knot (cumulative trapezoids), for O(log n) evaluation.
    s_knot: Vec<f64>,
}

impl Motion {
    /// Constant speed `v` (m/s) from distance `start` (m).
    pub fn constant(start: f64, v: f64) -> Result<Self> {
        Self::table(start, vec![0.0], vec![v], "speed")
    }

    /// Speed table (s, m/s); `path` names it in errors.
    pub fn table(start: f64, t: Vec<f64>, v: Vec<f64>, path: &str) -> Result<Self> {
        if t.is_empty() || t.len() != v.len() {
            return Err(Error::invalid(
                path,
                "needs equally long, non-empty `t` and `value` lists",
            ));
        }
        for k in 0..t.len() {
            if !(t[k].is_finite() && v[k].is_finite() && v[k] > 0.0) {
                return Err(Error::invalid(
                    path,
                    format!(
                        "entry {}: times must be finite and speeds finite and > 0 m/s, got t = {}, v = {}",
                        k + 1,
                        t[k],
                        v[k]
                    ),
                ));
            }
            if k > 0 && t[k] <= t[k - 1] {
                return Err(Error::invalid(path, "times must increase strictly"));
            }
        }
        let mut s_knot = vec![0.0; t.len()];
        for k in 1..t.len() {
            s_knot[k] = s_knot[k - 1] + 0.5 * (v[k] + v[k - 1]) * (t[k] - t[k - 1]);
        }
        Ok(Self {
            start,
            t,
            v,
            s_knot,
        })
    }

    /// Speed V(t) in m/s.
    pub fn speed(&self, time: f64) -> f64 {
        let n = self.t.len();
        if time <= self.t[0] {
            return self.v[0];
        }
        if time >= self.t[n - 1] {
            return self.v[n - 1];
        }
        let k = self.t.partition_point(|&x| x <= time) - 1;
        let w = (time - self.t[k]) / (self.t[k + 1] - self.t[k]);
        self.v[k] + w * (self.v[k + 1] - self.v[k])
    }

    /// Distance of the front axle s(t) = start + ∫₀ᵗ V dτ in m (exact for the
    /// piecewise-linear speed: piecewise quadratic in t).
    pub fn distance(&self, time: f64) -> f64 {
        self.start + self.integral_since_first_knot(time) - self.integral_since_first_knot(0.0)
    }

    /// ∫ V dτ from the first knot to `time` (negative before it).
    fn integral_since_first_knot(&self, time: f64) -> f64 {
        let n = self.t.len();
        if time <= self.t[0] {
            self.v[0] * (time - self.t[0])
        } else if time >= self.t[n - 1] {
            self.s_knot[n - 1] + self.v[n - 1] * (time - self.t[n - 1])
        } else {
            let k = self.t.partition_point(|&x| x <= time) - 1;
            let dt = time - self.t[k];
            let a = (self.v[k + 1] - self.v[k]) / (self.t[k + 1] - self.t[k]);
            self.s_knot[k] + self.v[k] * dt + 0.5 * a * dt * dt
        }
    }

    /// The time at which the front axle reaches distance `s` (inverse of `distance`),
    /// found by bisection refined to machine precision (s(t) is strictly increasing).
    pub fn time_at(&self, s: f64) -> f64 {
        let v_min = self.v.iter().cloned().fold(f64::INFINITY, f64::min);
        let v_max = self.v.iter().cloned().fold(0.0, f64::max);
        let d = s - self.start;
        // Bracket: s(t) − start lies between v_min·t and v_max·t for t of either sign.
        let (mut lo, mut hi) = if d >= 0.0 {
            (d / v_max, d / v_min)
        } else {
            (d / v_min, d / v_max)
        };
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if self.distance(mid) < s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// Knot times of the speed table (the acceleration jumps there).
    pub fn breakpoint_times(&self) -> &[f64] {
        if self.t.len() > 1 {
            &self.t
        } else {
            &[]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_speed_distance_and_inverse() {
        let m = Motion::constant(2.0, 30.0).expect("valid");
        assert_eq!(m.distance(0.0), 2.0);
        assert!((m.distance(1.5) - 47.0).abs() < 1e-12);
        assert!((m.time_at(47.0) - 1.5).abs() < 1e-12);
        assert!((m.time_at(-31.0) + 1.1).abs() < 1e-12);
    }

    #[test]
    fn ramp_speed_integrates_exactly() {
        // v from 10 to 20 m/s over 0..2 s: s(2) = 30 m; after that 20 m/s.
        let m = Motion::table(0.0, vec![0.0, 2.0], vec![10.0, 20.0], "speed").expect("valid");
        assert!((m.distance(1.0) - 12.5).abs() < 1e-12);
        assert!((m.distance(2.0) - 30.0).abs() < 1e-12);
        assert!((m.distance(3.0) - 50.0).abs() < 1e-12);
        assert!((m.speed(1.0) - 15.0).abs() < 1e-12);
        assert!((m.time_at(12.5) - 1.0).abs() < 1e-10);
    }

    #[test]
    fn rejects_non_positive_speed() {
        assert!(Motion::constant(0.0, 0.0).is_err());
        assert!(Motion::table(0.0, vec![0.0, 1.0], vec![1.0, -1.0], "speed").is_err());
        assert!(Motion::table(0.0, vec![1.0, 1.0], vec![1.0, 1.0], "speed").is_err());
    }
}
