//! Bump followed by a hole, with half-cosine edges of stated length (or abrupt edges).

use super::{shape, Profile};

/// Bump-and-hole (source study 002, Figure 13, here with smooth edges).
///
/// From `start`: rise over `edge` to `height`, plateau of `bump_length`, fall over `edge`,
/// flat `gap`, descend over `edge` to −`depth`, plateau of `hole_length`, ascend over `edge`
/// to 0. Each edge follows the half-cosine ramp c(u) = (1 − cos πu)/2, so the profile is C¹
/// with curvature jumps at the eight segment ends (its breakpoints).
///
/// With `edge` = 0 the edges are abrupt (the study's version, whose road rate "momentarily
/// reaches infinite speed"): the profile jumps (slope 0 on both sides); the Runner ends a
/// step one ulp before each jump and the vehicle applies the tyre damper's impulse there
/// (`Plant::apply_jump`, docs/models.md).
#[derive(Debug, Clone, PartialEq)]
pub struct BumpHole {
    pub start: f64,
    pub edge: f64,
    pub height: f64,
    pub bump_length: f64,
    pub gap: f64,
    pub depth: f64,
    pub hole_length: f64,
}

impl BumpHole {
    /// Segment boundaries: [start of rise, end of rise, end of plateau, end of fall,
    /// end of gap, end of descent, end of hole plateau, end of ascent].
    fn knots(&self) -> [f64; 8] {
        let e = self.edge;
        let k0 = self.start;
        let k1 = k0 + e;
        let k2 = k1 + self.bump_length;
        let k3 = k2 + e;
        let k4 = k3 + self.gap;
        let k5 = k4 + e;
        let k6 = k5 + self.hole_length;
        let k7 = k6 + e;
        [k0, k1, k2, k3, k4, k5, k6, k7]
    }
}

impl Profile for BumpHole {
    fn height(&self, s: f64) -> f64 {
        let k = self.knots();
        let e = self.edge;
        // An abrupt edge (e = 0): the plateau holds on [k, k') (right-continuous).
        let ramp = |x: f64, k0: f64| {
            if e > 0.0 {
                shape::ramp((x - k0) / e)
            } else if x >= k0 {
                1.0
            } else {
                0.0
            }
        };
        if s < k[0] || s >= k[7] {
            0.0
        } else if s < k[2] {
            self.height * ramp(s, k[0])
        } else if s < k[4] {
            self.height * (1.0 - ramp(s, k[2]))
        } else if s < k[6] {
            -self.depth * ramp(s, k[4])
        } else {
            -self.depth * (1.0 - ramp(s, k[6]))
        }
    }
    fn slope(&self, s: f64) -> f64 {
        let e = self.edge;
        if e <= 0.0 {
            return 0.0;
        }
        let k = self.knots();
        let d = |k0: f64| shape::ramp_slope((s - k0) / e) / e;
        if s > k[0] && s < k[1] {
            self.height * d(k[0])
        } else if s > k[2] && s < k[3] {
            -self.height * d(k[2])
        } else if s > k[4] && s < k[5] {
            -self.depth * d(k[4])
        } else if s > k[6] && s < k[7] {
            self.depth * d(k[6])
        } else {
            0.0
        }
    }
    fn breakpoints(&self) -> Vec<f64> {
        let mut b = self.knots().to_vec();
        b.dedup();
        b
    }
}
