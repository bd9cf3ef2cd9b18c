//! Step profile, abrupt or with a smooth half-cosine rise.

use super::{shape, Profile};

/// A step of `height` (m) at distance `at` (m).
///
/// With `rise_length` = 0 the step is abrupt: h jumps from 0 to `height` at `at` and the
/// slope is 0 on both sides; the Dirac in the road rate reaches a tyre damper as an
/// impulse applied at the jump (`Plant::apply_jump`, docs/models.md). With `rise_length`
/// L > 0 the height follows
/// h(s) = height · (1 − cos(π (s − at)/L))/2 on [at, at + L].
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    pub at: f64,
    pub height: f64,
    pub rise_length: f64,
}

impl Profile for Step {
    fn height(&self, s: f64) -> f64 {
        if self.rise_length > 0.0 {
            self.height * shape::ramp((s - self.at) / self.rise_length)
        } else if s >= self.at {
            self.height
        } else {
            0.0
        }
    }
    fn slope(&self, s: f64) -> f64 {
        if self.rise_length > 0.0 {
            self.height * shape::ramp_slope((s - self.at) / self.rise_length) / self.rise_length
        } else {
            0.0
        }
    }
    fn breakpoints(&self) -> Vec<f64> {
        if self.rise_length > 0.0 {
            vec![self.at, self.at + self.rise_length]
        } else {
            vec![self.at]
        }
    }
}
