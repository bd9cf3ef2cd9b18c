//! Linear suspension spring.

/// F_body = −k·Δ (N): the dynamic part of a linear spring of rate k (N/m); its static
/// preload balances gravity and is not part of the dynamic force (docs/models.md §2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearSpring {
    /// Rate k in N/m (≥ 0).
    pub stiffness: f64,
}

impl LinearSpring {
    /// A spring of rate k ≥ 0 (N/m).
    pub fn new(stiffness: f64) -> crate::Result<Self> {
        let s = Self { stiffness };
        s.validate("spring")?;
        Ok(s)
    }
    /// k finite and ≥ 0; `path` names the spring in errors.
    pub fn validate(&self, path: &str) -> crate::Result<()> {
        crate::error::require_non_negative(&format!("{path}.stiffness"), self.stiffness)?;
        Ok(())
    }
    pub fn force(&self, travel: f64) -> f64 {
        -self.stiffness * travel
    }
}
