//! Superposition of profiles (e.g. a rough road plus a bump).

use super::Profile;

/// h(s) = Σ h_k(s); breakpoints are the union of the parts'.
#[derive(Debug)]
pub struct SumProfile {
    pub parts: Vec<Box<dyn Profile>>,
}

impl Profile for SumProfile {
    fn height(&self, s: f64) -> f64 {
        self.parts.iter().map(|p| p.height(s)).sum()
    }
    fn slope(&self, s: f64) -> f64 {
        self.parts.iter().map(|p| p.slope(s)).sum()
    }
    fn height_slope(&self, s: f64) -> (f64, f64) {
        // The same sums, term by term in part order, as `height` and `slope`.
        let (mut h, mut d) = (-0.0, -0.0);
        for p in &self.parts {
            let (hp, dp) = p.height_slope(s);
            h += hp;
            d += dp;
        }
        (h, d)
    }
    fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self.parts.iter().flat_map(|p| p.breakpoints()).collect();
        b.sort_by(f64::total_cmp);
        b.dedup();
        b
    }
}

/// The flat road: h = 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Flat;

impl Profile for Flat {
    fn height(&self, _s: f64) -> f64 {
        0.0
    }
    fn slope(&self, _s: f64) -> f64 {
        0.0
    }
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }
}
