//! Passive viscous dampers: linear and asymmetric bilinear.

use super::{DamperElement, ElementInput};
use crate::error::require_non_negative;

/// F_body = −c·Δ̇ (N), c in N·s/m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearDamper {
    pub coefficient: f64,
}

impl LinearDamper {
    /// A linear damper of coefficient c ≥ 0 (N·s/m).
    pub fn new(coefficient: f64) -> crate::Result<Self> {
        let d = Self { coefficient };
        d.validate("damper")?;
        Ok(d)
    }
}

impl DamperElement for LinearDamper {
    fn model_name(&self) -> &'static str {
        "linear"
    }
    fn sector_form(&self) -> Option<&dyn super::SectorForm> {
        Some(self)
    }
    fn validate(&self, path: &str) -> crate::Result<()> {
        require_non_negative(&format!("{path}.coefficient"), self.coefficient)?;
        Ok(())
    }
    fn force(&self, input: &ElementInput, _states: &[f64]) -> f64 {
        -self.coefficient * input.travel_vel
    }
}

/// Asymmetric bilinear damper: F_body = −c_bump·Δ̇ in compression (Δ̇ < 0, bump) and
/// −c_rebound·Δ̇ in extension (Δ̇ > 0, rebound), N·s/m. Production dampers are typically
/// 2–4× stiffer in rebound. The force is continuous but its slope jumps at Δ̇ = 0; the
/// Runner locates that switch as an event. Linear analysis uses the mean coefficient
/// (c_bump + c_rebound)/2 (central difference about Δ̇ = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BilinearDamper {
    pub bump: f64,
    pub rebound: f64,
}

impl BilinearDamper {
    /// A bilinear damper of coefficients c_bump, c_rebound ≥ 0 (N·s/m).
    pub fn new(bump: f64, rebound: f64) -> crate::Result<Self> {
        let d = Self { bump, rebound };
        d.validate("damper")?;
        Ok(d)
    }
}

impl DamperElement for BilinearDamper {
    fn model_name(&self) -> &'static str {
        "bilinear"
    }
    fn validate(&self, path: &str) -> crate::Result<()> {
        require_non_negative(&format!("{path}.bump"), self.bump)?;
        require_non_negative(&format!("{path}.rebound"), self.rebound)?;
        Ok(())
    }
    fn force(&self, input: &ElementInput, _states: &[f64]) -> f64 {
        let v = input.travel_vel;
        if v < 0.0 {
            -self.bump * v
        } else {
            -self.rebound * v
        }
    }
    fn switches_at_zero_velocity(&self) -> bool {
        true
    }
}

/// `type = "linear"`: `coefficient` c ≥ 0 (N·s/m).
#[derive(Debug, Clone, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct LinearParams {
    pub coefficient: f64,
}

impl super::DamperParams for LinearParams {
    fn build(&self, path: &str) -> crate::Result<std::sync::Arc<dyn DamperElement>> {
        Ok(std::sync::Arc::new(LinearDamper {
            coefficient: require_non_negative(&format!("{path}.coefficient"), self.coefficient)?,
        }))
    }
}

/// `type = "bilinear"`: `bump` and `rebound` coefficients ≥ 0 (N·s/m).
#[derive(Debug, Clone, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct BilinearParams {
    pub bump: f64,
    pub rebound: f64,
}

impl super::DamperParams for BilinearParams {
    fn build(&self, path: &str) -> crate::Result<std::sync::Arc<dyn DamperElement>> {
        Ok(std::sync::Arc::new(BilinearDamper {
            bump: require_non_negative(&format!("{path}.bump"), self.bump)?,
            rebound: require_non_negative(&format!("{path}.rebound"), self.rebound)?,
        }))
    }
}

/// Linear already: no premises, frozen is itself.
impl super::SectorForm for LinearDamper {
    fn premise_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn premise_values_into(&self, _input: &ElementInput, _states: &[f64], _theta: &mut [f64]) {}
    fn frozen(&self, _theta: &[f64], _command0: f64) -> std::sync::Arc<dyn DamperElement> {
        std::sync::Arc::new(*self)
    }
}
