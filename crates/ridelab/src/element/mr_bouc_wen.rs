//! Bouc-Wen MR damper with current-dependent parameters, the form of source study 000.

use super::mr_spencer::powabs;
use super::{Affine, Coil, CommandUnit, DamperElement, ElementInput};

/// Félix-Herrán et al. (after Sireteanu et al.), source study 000 eqs. (5)–(7), with
/// x = damper extension = travel Δ (m):
///
/// F = c(i) ẋ + k(i) x + α(i) z
/// ż = −γ |ẋ| z |z|ⁿ⁻¹ − β ẋ |z|ⁿ + δ ẋ
/// c, k, α affine in the coil current i;  i̇ = η (i_cmd − i)
///
/// (δ replaces Wen's "A", which names the state matrix in study 000.) States: z (m) and i
/// (A). F is the force the damper resists with; the force on the body is −F. With n = 2
/// the units of γ and β are m⁻², as study 000 states.
#[derive(Debug, Clone, PartialEq)]
pub struct BoucWenMr {
    pub c: Affine,
    pub k: Affine,
    pub alpha: Affine,
    pub gamma: f64,
    pub beta: f64,
    pub delta: f64,
    pub n: f64,
    pub coil: Coil,
}

const Z: usize = 0;
const I: usize = 1;

impl DamperElement for BoucWenMr {
    fn model_name(&self) -> &'static str {
        "mr-bouc-wen"
    }
    fn validate(&self, path: &str) -> crate::Result<()> {
        use crate::error::require_finite;
        self.coil.validate(path)?;
        self.c
            .require_over(&format!("{path}.c"), &self.coil, false)?;
        self.k
            .require_over(&format!("{path}.k"), &self.coil, false)?;
        self.alpha
            .require_over(&format!("{path}.alpha"), &self.coil, false)?;
        require_finite(&format!("{path}.gamma"), self.gamma)?;
        require_finite(&format!("{path}.beta"), self.beta)?;
        require_finite(&format!("{path}.delta"), self.delta)?;
        super::mr_spencer::require_exponent(path, self.n)
    }
    fn n_states(&self) -> usize {
        2
    }
    fn state_names(&self) -> Vec<String> {
        vec!["z".into(), "i".into()]
    }
    fn state_units(&self) -> Vec<&'static str> {
        vec!["m", self.coil.unit.symbol()]
    }
    fn initial_states(&self) -> Vec<f64> {
        vec![0.0, self.coil.min]
    }
    fn command_unit(&self) -> Option<CommandUnit> {
        Some(self.coil.unit)
    }
    fn command_range(&self) -> Option<(f64, f64)> {
        Some((self.coil.min, self.coil.max))
    }
    fn coil_state(&self) -> Option<usize> {
        Some(I)
    }
    fn force(&self, inp: &ElementInput, s: &[f64]) -> f64 {
        -self.source_force(inp, s)
    }
    fn source_force(&self, inp: &ElementInput, s: &[f64]) -> f64 {
        let i = s[I];
        self.c.at(i) * inp.travel_vel + self.k.at(i) * inp.travel + self.alpha.at(i) * s[Z]
    }
    fn state_rates(&self, inp: &ElementInput, s: &[f64], r: &mut [f64]) {
        let v = inp.travel_vel;
        let z = s[Z];
        r[Z] = -self.gamma * v.abs() * z * powabs(z, self.n - 1.0)
            - self.beta * v * powabs(z, self.n)
            + self.delta * v;
        r[I] = self.coil.rate(s[I], inp.command);
    }
}
