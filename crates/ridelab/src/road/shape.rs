//! Shared edge shape for smooth road features.

/// Half-cosine ramp c(u) = (1 − cos πu)/2 for u in [0, 1], 0 below, 1 above.
/// Continuous with a continuous first derivative; the second derivative jumps at both ends.
pub fn ramp(u: f64) -> f64 {
    if u <= 0.0 {
        0.0
    } else if u >= 1.0 {
        1.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * u).cos())
    }
}

/// dc/du = (π/2) sin(πu) on (0, 1), zero outside.
pub fn ramp_slope(u: f64) -> f64 {
    if u <= 0.0 || u >= 1.0 {
        0.0
    } else {
        0.5 * std::f64::consts::PI * (std::f64::consts::PI * u).sin()
    }
}
