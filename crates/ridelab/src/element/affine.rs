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
    /// Finite coefficients, and a + b·u ≥ 0 (> 0 with `strict`) at both ends of the
    /// coil's command range (so over all of it): a damping coefficient or a stiffness.
    pub fn require_over(&self, path: &str, coil: &super::Coil, strict: bool) -> crate::Result<()> {
        crate::error::require_finite(&format!("{path}.a"), self.a)?;
        crate::error::require_finite(&format!("{path}.b"), self.b)?;
        for (u, end) in [(coil.min, "command_min"), (coil.max, "command_max")] {
            let v = self.at(u);
            if v.is_nan() || v < 0.0 || (strict && v <= 0.0) {
                let f = crate::number::format;
                return Err(crate::Error::invalid(
                    path,
                    format!(
                        "a + b·u = {} at u = {} {} (the damper's {end}): must be {} over the command range",
                        f(v),
                        f(u),
                        coil.unit.symbol(),
                        if strict { "> 0" } else { ">= 0" }
                    ),
                ));
            }
        }
        Ok(())
    }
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
