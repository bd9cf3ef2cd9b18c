//! Ideal force actuator.

/// Force actuator between body and wheel: F_body = clamp(u, −F_max, F_max) (N) when
/// ideal, or the first-order lag τ Ḟ = clamp(u, −F_max, F_max) − F of bandwidth
/// 1/(2πτ) Hz (a hydraulic or electromagnetic actuator's force loop), its force F a
/// state; the wheel receives −F_body. Mechanical power delivered P = F_body·Δ̇ (W).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// Saturation |F| ≤ max_force in N (∞ for none).
    pub max_force: f64,
    /// Lag time constant τ in s (`None`: ideal).
    pub time_constant: Option<f64>,
}

impl Actuator {
    /// F_max > 0 (∞ allowed) and τ > 0 when lagged; `path` names the actuator.
    pub fn validate(&self, path: &str) -> crate::Result<()> {
        if self.max_force.is_nan() || self.max_force <= 0.0 {
            return Err(crate::Error::invalid(
                format!("{path}.max_force"),
                format!("must be a number > 0 (or infinite), got {}", self.max_force),
            ));
        }
        if let Some(tau) = self.time_constant {
            crate::error::require_positive(&format!("{path}.time_constant"), tau)?;
        }
        Ok(())
    }
    /// The commanded force after saturation.
    pub fn force(&self, command: f64) -> f64 {
        command.clamp(-self.max_force, self.max_force)
    }
    /// Number of states (1 with a lag).
    pub fn n_states(&self) -> usize {
        usize::from(self.time_constant.is_some())
    }
    /// Ḟ of the lagged actuator.
    pub fn force_rate(&self, force: f64, command: f64) -> f64 {
        self.time_constant
            .map_or(0.0, |tau| (self.force(command) - force) / tau)
    }
}
