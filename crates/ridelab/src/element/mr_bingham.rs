//! Bingham (Coulomb plus viscous) MR damper model, smoothed.

use super::{Affine, Coil, CommandUnit, DamperElement, ElementInput};

/// Stanway et al.'s Bingham model F = f_c(i) sgn(ẋ) + c₀(i) ẋ + f₀, with the sign function
/// smoothed as tanh(ẋ / v_s) (v_s > 0, m/s) so that the force is continuous and the
/// wheel cannot chatter at zero velocity: below |ẋ| ≈ v_s the yield force ramps in.
/// Tuning: v_s = 0.01 m/s keeps the loop shape of a Bingham plastic at piston speeds of
/// 0.1 m/s and more; smaller values sharpen the corner at the cost of smaller steps.
/// x = travel Δ (m); states: the coil current i. The force on the body is −(F − f₀): the
/// accumulator offset f₀ is static (carried like the spring preload).
#[derive(Debug, Clone, PartialEq)]
pub struct BinghamMr {
    pub fc: Affine,
    pub c0: Affine,
    pub f0: f64,
    pub v_smooth: f64,
    pub coil: Coil,
}

impl DamperElement for BinghamMr {
    fn model_name(&self) -> &'static str {
        "mr-bingham"
    }
    fn validate(&self, path: &str) -> crate::Result<()> {
        self.coil.validate(path)?;
        self.fc
            .require_over(&format!("{path}.fc"), &self.coil, false)?;
        self.c0
            .require_over(&format!("{path}.c0"), &self.coil, false)?;
        crate::error::require_finite(&format!("{path}.f0"), self.f0)?;
        crate::error::require_positive(&format!("{path}.v_smooth"), self.v_smooth)?;
        Ok(())
    }
    fn n_states(&self) -> usize {
        1
    }
    fn state_names(&self) -> Vec<String> {
        vec!["i".into()]
    }
    fn state_units(&self) -> Vec<&'static str> {
        vec![self.coil.unit.symbol()]
    }
    fn initial_states(&self) -> Vec<f64> {
        vec![self.coil.min]
    }
    fn command_unit(&self) -> Option<CommandUnit> {
        Some(self.coil.unit)
    }
    fn command_range(&self) -> Option<(f64, f64)> {
        Some((self.coil.min, self.coil.max))
    }
    fn coil_state(&self) -> Option<usize> {
        Some(0)
    }
    fn force(&self, inp: &ElementInput, s: &[f64]) -> f64 {
        -(self.source_force(inp, s) - self.f0)
    }
    fn source_force(&self, inp: &ElementInput, s: &[f64]) -> f64 {
        let i = s[0];
        let v = inp.travel_vel;
        self.fc.at(i) * (v / self.v_smooth).tanh() + self.c0.at(i) * v + self.f0
    }
    fn state_rates(&self, inp: &ElementInput, s: &[f64], r: &mut [f64]) {
        r[0] = self.coil.rate(s[0], inp.command);
    }
}

/// `type = "mr-bingham"`: the coil (`command_unit`, `command_min`, `command_max`, `eta`),
/// `force_scale`, f_c(i), c₀(i), the offset `f0` (default 0) and `v_smooth` > 0, SI.
#[derive(Debug, Clone, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct BinghamParams {
    #[serde(default)]
    pub preset: Option<String>,
    #[serde(default)]
    pub source: Option<String>,
    /// "A" (current) or "V" (voltage).
    pub command_unit: String,
    pub command_min: f64,
    pub command_max: f64,
    /// First-order command lag rate η (s⁻¹).
    pub eta: f64,
    /// Multiplies every force coefficient (sizes the damper; default 1).
    #[serde(default)]
    pub force_scale: Option<f64>,
    pub fc: super::AffineParams,
    pub c0: super::AffineParams,
    #[serde(default)]
    pub f0: f64,
    pub v_smooth: f64,
}

impl super::DamperParams for BinghamParams {
    fn build(&self, path: &str) -> crate::Result<std::sync::Arc<dyn DamperElement>> {
        use super::params::{coil, force_scale};
        use crate::error::{require_finite, require_positive};
        let c = coil(
            path,
            &self.command_unit,
            self.command_min,
            self.command_max,
            self.eta,
        )?;
        let s = force_scale(path, self.force_scale)?;
        Ok(std::sync::Arc::new(BinghamMr {
            fc: self.fc.over(&format!("{path}.fc"), &c, false)?.scaled(s),
            c0: self.c0.over(&format!("{path}.c0"), &c, false)?.scaled(s),
            f0: s * require_finite(&format!("{path}.f0"), self.f0)?,
            v_smooth: require_positive(&format!("{path}.v_smooth"), self.v_smooth)?,
            coil: c,
        }))
    }
}
