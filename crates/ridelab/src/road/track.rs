//! A road with a left and a right track, driven at a speed profile.

use super::{Motion, Profile};
use std::sync::Arc;

/// Which track a wheel runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

/// Two-track road plus the vehicle's forward motion. A wheel that runs `lag` metres
/// behind the front axle reads its track at s(t) − lag, so the rear wheels see the front
/// input delayed by wheelbase / speed with no special case.
#[derive(Debug, Clone)]
pub struct Road {
    pub left: Arc<dyn Profile>,
    pub right: Arc<dyn Profile>,
    pub motion: Motion,
}

impl Road {
    fn track(&self, side: Side) -> &dyn Profile {
        match side {
            Side::Left => self.left.as_ref(),
            Side::Right => self.right.as_ref(),
        }
    }

    /// The first time (s) at which a wheel `lag` behind the front axle reads its track at
    /// or past distance `s`, exactly as `input` evaluates it: the time from
    /// `Motion::time_at`, moved by ulps until s(t) − lag ≥ s holds there and not one ulp
    /// earlier, so that a step ending one ulp before it sees the road before an abrupt
    /// edge and a step starting at it sees the road after.
    pub fn crossing_time(&self, s: f64, lag: f64) -> f64 {
        let pos = |t: f64| self.motion.distance(t) - lag;
        let t0 = self.motion.time_at(s + lag);
        // Bracket [lo, hi] with pos(lo) < s <= pos(hi), widening by doubling steps (pos(t)
        // can stay flat over many ulps of t), then bisect to adjacent floats.
        let mut step = t0.abs().max(1e-9) * 1e-15;
        let mut hi = t0;
        for _ in 0..200 {
            if pos(hi) >= s {
                break;
            }
            hi += step;
            step *= 2.0;
        }
        let mut step = t0.abs().max(1e-9) * 1e-15;
        let mut lo = hi;
        for _ in 0..200 {
            if pos(lo) < s {
                break;
            }
            lo -= step;
            step *= 2.0;
        }
        for _ in 0..200 {
            let mid = lo + 0.5 * (hi - lo);
            if mid <= lo || mid >= hi {
                break;
            }
            if pos(mid) >= s {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }

    /// The times in (t0, t1) at which wheel k (of `wheels`) crosses a jump of its track,
    /// as (time, wheel index, Δh in m), sorted by time.
    pub fn jump_times(&self, wheels: &[(f64, Side)], t0: f64, t1: f64) -> Vec<(f64, usize, f64)> {
        let mut out = Vec::new();
        for (k, (lag, side)) in wheels.iter().enumerate() {
            for (s, dh) in self.track(*side).jumps() {
                let t = self.crossing_time(s, *lag);
                if t > t0 && t < t1 {
                    out.push((t, k, dh));
                }
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }

    /// Road height (m) and rate ż_r = V(t)·dh/ds (m/s) under a wheel.
    pub fn input(&self, t: f64, lag: f64, side: Side) -> (f64, f64) {
        let s = self.motion.distance(t) - lag;
        let p = self.track(side);
        (p.height(s), self.motion.speed(t) * p.slope(s))
    }

    /// Times in (t0, t1) at which any of the given wheels crosses a breakpoint of its
    /// track, plus the speed table's knots; sorted, deduplicated.
    pub fn breakpoint_times(&self, wheels: &[(f64, Side)], t0: f64, t1: f64) -> Vec<f64> {
        let mut out: Vec<f64> = self
            .motion
            .breakpoint_times()
            .iter()
            .copied()
            .filter(|&t| t > t0 && t < t1)
            .collect();
        let mut sides: Vec<(f64, Side)> = wheels.to_vec();
        sides.dedup();
        for (lag, side) in sides {
            let jumps: Vec<f64> = self.track(side).jumps().into_iter().map(|j| j.0).collect();
            for s in self.track(side).breakpoints() {
                // At an abrupt edge the exact crossing time (see `crossing_time`).
                let t = if jumps.contains(&s) {
                    self.crossing_time(s, lag)
                } else {
                    self.motion.time_at(s + lag)
                };
                if t > t0 && t < t1 {
                    out.push(t);
                }
            }
        }
        out.sort_by(f64::total_cmp);
        out.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * (1.0 + b.abs()));
        out
    }
}
