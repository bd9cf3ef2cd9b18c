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
        self.coil.validate(path)?;
        self.c
            .require_over(&format!("{path}.c"), &self.coil, false)?;
        self.k
            .require_over(&format!("{path}.k"), &self.coil, false)?;
        self.alpha
            .require_over(&format!("{path}.alpha"), &self.coil, false)?;
        super::params::bouc_wen_shape(path, self.gamma, self.beta, self.delta, "delta")?;
        super::params::exponent(path, self.n).map(|_| ())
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
    fn sector_form(&self) -> Option<&dyn super::SectorForm> {
        Some(self)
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

/// The sector form of source study 000 (Félix-Herrán et al., §1.5): two premises,
/// ρ = c_b Δ̇ + k_b Δ + α_b z (the force per ampere, N/A) and
/// ε = −|z|ⁿ⁻¹ (γ |Δ̇| + β Δ̇ sgn z) (s⁻¹), so that, exactly,
/// F = c(i₀) Δ̇ + k(i₀) Δ + α(i₀) z + ρ (i − i₀)  and  ż = δ Δ̇ + ε z
/// (for n = 2, ε = −γ |Δ̇||z| − β Δ̇ z, the paper's term; any n ≥ 1 works the same way).
/// With γ ≥ |β|, ε ≤ 0 whatever the motion.
impl super::SectorForm for BoucWenMr {
    fn premise_names(&self) -> Vec<String> {
        vec!["force_per_amp".into(), "epsilon".into()]
    }
    fn premise_values_into(&self, inp: &ElementInput, s: &[f64], theta: &mut [f64]) {
        let (v, z) = (inp.travel_vel, s[Z]);
        let rho = self.c.b * v + self.k.b * inp.travel + self.alpha.b * z;
        let sgn = if z > 0.0 {
            1.0
        } else if z < 0.0 {
            -1.0
        } else {
            0.0
        };
        let eps = -powabs(z, self.n - 1.0) * (self.gamma * v.abs() + self.beta * v * sgn);
        theta[0] = rho;
        theta[1] = eps;
    }
    fn premise_range(&self, j: usize) -> (f64, f64) {
        if j == 1 && self.gamma >= self.beta.abs() {
            (f64::NEG_INFINITY, 0.0)
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        }
    }
    fn frozen(&self, theta: &[f64], command0: f64) -> std::sync::Arc<dyn DamperElement> {
        std::sync::Arc::new(FrozenBoucWen {
            c: self.c.at(command0),
            k: self.k.at(command0),
            alpha: self.alpha.at(command0),
            rho: theta[0],
            epsilon: theta[1],
            delta: self.delta,
            command0,
            coil: self.coil,
        })
    }
}

/// [`BoucWenMr`] with its premises frozen (its [`super::SectorForm`]): the force on the
/// body −[c Δ̇ + k Δ + α z + ρ (i − i₀)], ż = δ Δ̇ + ε z, i̇ = η (i_cmd − i) without the
/// driver's clamp (the T-S model is linear in the command), c, k, α at i₀.
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenBoucWen {
    pub c: f64,
    pub k: f64,
    pub alpha: f64,
    pub rho: f64,
    pub epsilon: f64,
    pub delta: f64,
    /// i₀ (A): the current the premise ρ multiplies the offset from.
    pub command0: f64,
    pub coil: Coil,
}

impl DamperElement for FrozenBoucWen {
    fn model_name(&self) -> &'static str {
        "mr-bouc-wen (sector form, frozen)"
    }
    fn validate(&self, path: &str) -> crate::Result<()> {
        self.coil.validate(path)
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
        vec![0.0, self.command0]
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
        -(self.c * inp.travel_vel
            + self.k * inp.travel
            + self.alpha * s[Z]
            + self.rho * (s[I] - self.command0))
    }
    fn state_rates(&self, inp: &ElementInput, s: &[f64], r: &mut [f64]) {
        r[Z] = self.delta * inp.travel_vel + self.epsilon * s[Z];
        r[I] = self.coil.eta * (inp.command - s[I]);
    }
}

/// `type = "mr-bouc-wen"`: the coil (`command_unit`, `command_min`, `command_max`, `eta`),
/// `force_scale`, c(i), k(i), α(i) and γ, β, δ, n of source study 000, SI.
#[derive(Debug, Clone, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoucWenParams {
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
    pub c: super::AffineParams,
    pub k: super::AffineParams,
    pub alpha: super::AffineParams,
    pub gamma: f64,
    pub beta: f64,
    pub delta: f64,
    pub n: f64,
}

impl super::DamperParams for BoucWenParams {
    fn build(&self, path: &str) -> crate::Result<std::sync::Arc<dyn DamperElement>> {
        use super::params::{coil, exponent, force_scale};
        use crate::error::require_finite;
        let c = coil(
            path,
            &self.command_unit,
            self.command_min,
            self.command_max,
            self.eta,
        )?;
        let s = force_scale(path, self.force_scale)?;
        super::params::bouc_wen_shape(path, self.gamma, self.beta, self.delta, "delta")?;
        Ok(std::sync::Arc::new(BoucWenMr {
            c: self.c.over(&format!("{path}.c"), &c, false)?.scaled(s),
            k: self.k.over(&format!("{path}.k"), &c, false)?.scaled(s),
            alpha: self
                .alpha
                .over(&format!("{path}.alpha"), &c, false)?
                .scaled(s),
            gamma: require_finite(&format!("{path}.gamma"), self.gamma)?,
            beta: require_finite(&format!("{path}.beta"), self.beta)?,
            delta: require_finite(&format!("{path}.delta"), self.delta)?,
            n: exponent(path, self.n)?,
            coil: c,
        }))
    }
}
