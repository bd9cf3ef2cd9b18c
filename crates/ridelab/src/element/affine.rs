//! Parameters that depend affinely on a command (current or voltage).

/// p(u) = a + b·u, the usual fit of MR damper parameters over a command range
/// (Spencer et al. 1997 for voltage; Sireteanu et al. as used by source studies 000 and
/// 001 for current). Units: those of the parameter, and per command unit for `b`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Affine {
    pub a: f64,
    pub b: f64,
}

impl Affine {
    pub fn constant(a: f64) -> Self {
        Self { a, b: 0.0 }
    }
    pub fn at(&self, u: f64) -> f64 {
        self.a + self.b * u
    }
    /// Both coefficients times `s`.
    pub fn scaled(self, s: f64) -> Self {
        Self {
            a: self.a * s,
            b: self.b * s,
        }
    }
}
