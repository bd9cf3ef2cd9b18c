//! First-order command dynamics of an MR damper: the coil (or the current driver and
//! the fluid's response).

use super::CommandUnit;

/// u̇ = η (clamp(v, min, max) − u): the command v (A or V) reaches the damper through a
/// first-order lag of rate η (s⁻¹; Spencer et al. 1997 identified η = 190 s⁻¹, a 5 ms time
/// constant), and is clamped to the driver's range first. The state u is what the
/// damper's parameters depend on, recorded as `<c>.current`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coil {
    /// Rate η in s⁻¹ (> 0).
    pub eta: f64,
    /// Command range [min, max] in the command unit.
    pub min: f64,
    pub max: f64,
    pub unit: CommandUnit,
}

impl Coil {
    /// η > 0 and a finite range min < max; `path` names the damper table.
    pub fn validate(&self, path: &str) -> crate::Result<()> {
        crate::error::require_finite(&format!("{path}.command_min"), self.min)?;
        crate::error::require_finite(&format!("{path}.command_max"), self.max)?;
        if self.min >= self.max {
            return Err(crate::Error::invalid(
                format!("{path}.command_max"),
                format!(
                    "must be greater than command_min = {}, got {}",
                    self.min, self.max
                ),
            ));
        }
        crate::error::require_positive(&format!("{path}.eta"), self.eta)?;
        Ok(())
    }
    /// The command actually applied: v clamped to [min, max].
    pub fn clamp(&self, v: f64) -> f64 {
        v.clamp(self.min, self.max)
    }
    /// u̇ for the held command v.
    pub fn rate(&self, u: f64, v: f64) -> f64 {
        self.eta * (self.clamp(v) - u)
    }
}
