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
    /// The command actually applied: v clamped to [min, max].
    pub fn clamp(&self, v: f64) -> f64 {
        v.clamp(self.min, self.max)
    }
    /// u̇ for the held command v.
    pub fn rate(&self, u: f64, v: f64) -> f64 {
        self.eta * (self.clamp(v) - u)
    }
}
