//! Ideal force actuator.

/// Ideal force actuator between body and wheel: F_body = clamp(u, −F_max, F_max) (N),
/// the wheel receives −F_body. Mechanical power delivered P = F_body·Δ̇ (W).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// Saturation |F| ≤ max_force in N (∞ for none).
    pub max_force: f64,
}

impl Actuator {
    pub fn force(&self, command: f64) -> f64 {
        command.clamp(-self.max_force, self.max_force)
    }
}
