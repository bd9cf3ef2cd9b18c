//! Single (1 − cos) bump.

use super::Profile;
use std::f64::consts::PI;

/// h(s) = (height/2)·(1 − cos(2π (s − start)/length)) on [start, start + length], 0 elsewhere.
/// The common "bump" of suspension papers (e.g. source study 000's 0.04 m bump); C¹, with
/// jumps of the curvature at both ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Bump {
    pub start: f64,
    pub length: f64,
    pub height: f64,
}

impl Profile for Bump {
    fn height(&self, s: f64) -> f64 {
        let u = (s - self.start) / self.length;
        if (0.0..=1.0).contains(&u) {
            0.5 * self.height * (1.0 - (2.0 * PI * u).cos())
        } else {
            0.0
        }
    }
    fn slope(&self, s: f64) -> f64 {
        let u = (s - self.start) / self.length;
        if u > 0.0 && u < 1.0 {
            PI * self.height / self.length * (2.0 * PI * u).sin()
        } else {
            0.0
        }
    }
    fn breakpoints(&self) -> Vec<f64> {
        vec![self.start, self.start + self.length]
    }
}
