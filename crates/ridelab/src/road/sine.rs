//! Sine and swept-sine (chirp) profiles.

use super::Profile;
use std::f64::consts::PI;

/// h(s) = amplitude · sin(2π (s − start)/wavelength + phase) on [start, start + length]
/// (length = ∞ for no end), 0 outside. At constant speed V the temporal frequency is
/// V / wavelength. If the sine starts or ends at a non-zero height or slope, the ends are
/// breakpoints.
#[derive(Debug, Clone, PartialEq)]
pub struct Sine {
    pub start: f64,
    pub length: f64,
    pub amplitude: f64,
    pub wavelength: f64,
    pub phase: f64,
}

impl Sine {
    fn inside(&self, s: f64) -> bool {
        s >= self.start && s - self.start <= self.length
    }
}

impl Profile for Sine {
    fn height(&self, s: f64) -> f64 {
        if self.inside(s) {
            self.amplitude * (2.0 * PI * (s - self.start) / self.wavelength + self.phase).sin()
        } else {
            0.0
        }
    }
    fn slope(&self, s: f64) -> f64 {
        if self.inside(s) {
            self.amplitude * 2.0 * PI / self.wavelength
                * (2.0 * PI * (s - self.start) / self.wavelength + self.phase).cos()
        } else {
            0.0
        }
    }
    fn breakpoints(&self) -> Vec<f64> {
        let mut b = vec![self.start];
        if self.length.is_finite() {
            b.push(self.start + self.length);
        }
        b
    }
}

/// Linear swept sine in space: spatial frequency rising linearly from `n_start` to
/// `n_end` (cycles/m) over `length` (m):
/// h(s) = amplitude · sin(2π (n_start ξ + (n_end − n_start) ξ²/(2·length))), ξ = s − start,
/// on [start, start + length], 0 outside. At constant speed V it is a linear chirp in time
/// from V·n_start to V·n_end Hz.
#[derive(Debug, Clone, PartialEq)]
pub struct Chirp {
    pub start: f64,
    pub length: f64,
    pub amplitude: f64,
    pub n_start: f64,
    pub n_end: f64,
}

impl Chirp {
    fn phase(&self, xi: f64) -> f64 {
        2.0 * PI * (self.n_start * xi + (self.n_end - self.n_start) * xi * xi / (2.0 * self.length))
    }
}

impl Profile for Chirp {
    fn height(&self, s: f64) -> f64 {
        let xi = s - self.start;
        if (0.0..=self.length).contains(&xi) {
            self.amplitude * self.phase(xi).sin()
        } else {
            0.0
        }
    }
    fn slope(&self, s: f64) -> f64 {
        let xi = s - self.start;
        if (0.0..=self.length).contains(&xi) {
            let n = self.n_start + (self.n_end - self.n_start) * xi / self.length;
            self.amplitude * 2.0 * PI * n * self.phase(xi).cos()
        } else {
            0.0
        }
    }
    fn breakpoints(&self) -> Vec<f64> {
        vec![self.start, self.start + self.length]
    }
}
