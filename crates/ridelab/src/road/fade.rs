//! Fade-in of a profile, so that a run starts at static equilibrium on a flat road.

use super::{shape, Profile};

/// h(s) = w(s)·h_inner(s) with the half-cosine window w rising from 0 at `from` to 1 at
/// `from + length` (0 before): the wheels start on a flat road, so x = 0 is the true
/// equilibrium at t = 0 and the run has no start-up transient from a sudden road offset.
/// slope = w'·h_inner + w·h_inner'. The window ends are breakpoints.
#[derive(Debug)]
pub struct FadeIn {
    pub inner: Box<dyn Profile>,
    pub from: f64,
    pub length: f64,
}

impl Profile for FadeIn {
    fn height(&self, s: f64) -> f64 {
        if s <= self.from {
            return 0.0;
        }
        let w = if self.length > 0.0 {
            shape::ramp((s - self.from) / self.length)
        } else {
            1.0
        };
        w * self.inner.height(s)
    }
    fn slope(&self, s: f64) -> f64 {
        if s <= self.from {
            return 0.0;
        }
        if self.length <= 0.0 {
            return self.inner.slope(s);
        }
        let u = (s - self.from) / self.length;
        shape::ramp_slope(u) / self.length * self.inner.height(s)
            + shape::ramp(u) * self.inner.slope(s)
    }
    fn height_slope(&self, s: f64) -> (f64, f64) {
        if s <= self.from {
            return (0.0, 0.0);
        }
        let (h, d) = self.inner.height_slope(s);
        if self.length <= 0.0 {
            return (h, d);
        }
        let u = (s - self.from) / self.length;
        let w = shape::ramp(u);
        (w * h, shape::ramp_slope(u) / self.length * h + w * d)
    }
    fn breakpoints(&self) -> Vec<f64> {
        let mut b = self.inner.breakpoints();
        b.push(self.from);
        if self.length > 0.0 {
            b.push(self.from + self.length);
        }
        b.sort_by(f64::total_cmp);
        b.dedup();
        b
    }
}
