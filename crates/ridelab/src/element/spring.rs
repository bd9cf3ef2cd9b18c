//! Linear suspension spring.

/// F_body = −k·Δ (N): the dynamic part of a linear spring of rate k (N/m); its static
/// preload balances gravity and is not part of the dynamic force (docs/models.md §2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearSpring {
    /// Rate k in N/m (≥ 0).
    pub stiffness: f64,
}

impl LinearSpring {
    pub fn force(&self, travel: f64) -> f64 {
        -self.stiffness * travel
    }
}
