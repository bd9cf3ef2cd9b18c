//! Modified Bouc-Wen MR damper of Spencer, Dyke, Sain & Carlson (1997), the model of
//! source study 001.

use super::{Affine, Coil, CommandUnit, DamperElement, ElementInput};

/// Spencer et al., "Phenomenological model for magnetorheological dampers", J. Eng.
/// Mech. 123(3):230–238, 1997, with x the damper extension (m) = suspension travel Δ:
///
/// f = c₁ ẏ + k₁ (x − x₀)
/// ż = −γ |ẋ − ẏ| z |z|ⁿ⁻¹ − β (ẋ − ẏ) |z|ⁿ + A (ẋ − ẏ)
/// ẏ = [α z + c₀ ẋ + k₀ (x − y)] / (c₀ + c₁)
/// α = α_a + α_b u, c₁ = c₁a + c₁b u, c₀ = c₀a + c₀b u,  u̇ = −η (u − v)
///
/// States: z (m, the evolutionary variable), y (m, the internal displacement) and the
/// filtered command u (V or A). f is the force the damper resists with (N, as in the
/// source), so the force on the body is −f. In a vehicle the accumulator preload −k₁x₀
/// is a static force carried like the spring preload (displacements are measured from
/// static equilibrium), so the body sees −(c₁ ẏ + k₁ x); `source_force` keeps x₀.
/// With γ, β, A as identified (γ = β ≈ 3.6·10⁶ m⁻²) the z-equation is stiff
/// (∂ż/∂z ≈ 10⁴ s⁻¹ at 0.2 m/s); the error estimate covers every state.
#[derive(Debug, Clone, PartialEq)]
pub struct SpencerMr {
    pub c0: Affine,
    pub c1: Affine,
    pub alpha: Affine,
    pub k0: f64,
    pub k1: f64,
    pub x0: f64,
    pub gamma: f64,
    pub beta: f64,
    pub a: f64,
    pub n: f64,
    pub coil: Coil,
}

/// Indices of the states.
const Z: usize = 0;
const Y: usize = 1;
const U: usize = 2;

impl SpencerMr {
    /// ẏ for the state and input (shared by the force and the state rates).
    fn y_rate(&self, x: f64, v: f64, s: &[f64]) -> f64 {
        let u = s[U];
        let (c0, c1) = (self.c0.at(u), self.c1.at(u));
        (self.alpha.at(u) * s[Z] + c0 * v + self.k0 * (x - s[Y])) / (c0 + c1)
    }
}

/// |z|^p for the Bouc-Wen exponents, exact and cheap for the common n = 2.
pub(crate) fn powabs(z: f64, p: f64) -> f64 {
    if p == 1.0 {
        z.abs()
    } else if p == 2.0 {
        z * z
    } else {
        z.abs().powf(p)
    }
}

impl DamperElement for SpencerMr {
    fn model_name(&self) -> &'static str {
        "mr-spencer"
    }
    fn validate(&self, path: &str) -> crate::Result<()> {
        use crate::error::{require_finite, require_non_negative};
        self.coil.validate(path)?;
        self.c0
            .require_over(&format!("{path}.c0"), &self.coil, false)?;
        self.c1
            .require_over(&format!("{path}.c1"), &self.coil, true)?;
        self.alpha
            .require_over(&format!("{path}.alpha"), &self.coil, false)?;
        require_non_negative(&format!("{path}.k0"), self.k0)?;
        require_non_negative(&format!("{path}.k1"), self.k1)?;
        require_finite(&format!("{path}.x0"), self.x0)?;
        super::params::bouc_wen_shape(path, self.gamma, self.beta, self.a, "a")?;
        super::params::exponent(path, self.n).map(|_| ())
    }
    fn n_states(&self) -> usize {
        3
    }
    fn state_names(&self) -> Vec<String> {
        vec!["z".into(), "y".into(), "u".into()]
    }
    fn state_units(&self) -> Vec<&'static str> {
        vec!["m", "m", self.coil.unit.symbol()]
    }
    fn initial_states(&self) -> Vec<f64> {
        vec![0.0, 0.0, self.coil.min]
    }
    fn command_unit(&self) -> Option<CommandUnit> {
        Some(self.coil.unit)
    }
    fn command_range(&self) -> Option<(f64, f64)> {
        Some((self.coil.min, self.coil.max))
    }
    fn coil_state(&self) -> Option<usize> {
        Some(U)
    }
    fn force(&self, i: &ElementInput, s: &[f64]) -> f64 {
        let ydot = self.y_rate(i.travel, i.travel_vel, s);
        -(self.c1.at(s[U]) * ydot + self.k1 * i.travel)
    }
    fn source_force(&self, i: &ElementInput, s: &[f64]) -> f64 {
        let ydot = self.y_rate(i.travel, i.travel_vel, s);
        self.c1.at(s[U]) * ydot + self.k1 * (i.travel - self.x0)
    }
    fn state_rates(&self, i: &ElementInput, s: &[f64], r: &mut [f64]) {
        let ydot = self.y_rate(i.travel, i.travel_vel, s);
        let w = i.travel_vel - ydot;
        let z = s[Z];
        r[Z] = -self.gamma * w.abs() * z * powabs(z, self.n - 1.0)
            - self.beta * w * powabs(z, self.n)
            + self.a * w;
        r[Y] = ydot;
        r[U] = self.coil.rate(s[U], i.command);
    }
}

/// `type = "mr-spencer"`: the coil (`command_unit`, `command_min`, `command_max`, `eta`),
/// `force_scale`, and the model's parameters as in Spencer et al. (1997), SI.
#[derive(Debug, Clone, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct SpencerParams {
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
    pub c0: super::AffineParams,
    pub c1: super::AffineParams,
    pub alpha: super::AffineParams,
    pub k0: f64,
    pub k1: f64,
    pub x0: f64,
    pub gamma: f64,
    pub beta: f64,
    pub a: f64,
    pub n: f64,
}

impl super::DamperParams for SpencerParams {
    fn build(&self, path: &str) -> crate::Result<std::sync::Arc<dyn DamperElement>> {
        use super::params::{coil, exponent, force_scale};
        use crate::error::{require_finite, require_non_negative};
        let nn = |k: &str, v: f64| require_non_negative(&format!("{path}.{k}"), v);
        let c = coil(
            path,
            &self.command_unit,
            self.command_min,
            self.command_max,
            self.eta,
        )?;
        let s = force_scale(path, self.force_scale)?;
        super::params::bouc_wen_shape(path, self.gamma, self.beta, self.a, "a")?;
        Ok(std::sync::Arc::new(SpencerMr {
            c0: self.c0.over(&format!("{path}.c0"), &c, false)?.scaled(s),
            c1: self.c1.over(&format!("{path}.c1"), &c, true)?.scaled(s),
            alpha: self
                .alpha
                .over(&format!("{path}.alpha"), &c, false)?
                .scaled(s),
            k0: s * nn("k0", self.k0)?,
            k1: s * nn("k1", self.k1)?,
            x0: require_finite(&format!("{path}.x0"), self.x0)?,
            gamma: require_finite(&format!("{path}.gamma"), self.gamma)?,
            beta: require_finite(&format!("{path}.beta"), self.beta)?,
            a: require_finite(&format!("{path}.a"), self.a)?,
            n: exponent(path, self.n)?,
            coil: c,
        }))
    }
}
