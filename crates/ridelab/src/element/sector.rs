//! The sector form of a damper: what the Takagi–Sugeno construction needs of a nonlinear
//! element (Tanaka & Wang 2001, §2.2, sector nonlinearity). The element's force and
//! internal state rates are written as linear forms in (Δ, Δ̇, internal states, command)
//! whose coefficients depend on a few premise variables θ(Δ, Δ̇, states); frozen at any
//! θ, the element is linear, so a vehicle built with frozen elements is a linear system
//! A(θ), B(θ), E(θ) that the T-S model takes at its vertices. Exact wherever θ is inside
//! its sector.

use super::{DamperElement, ElementInput};
use std::sync::Arc;

pub trait SectorForm: Send + Sync {
    /// Premise names, as suffixes (e.g. `force_per_amp`, `epsilon`); a vehicle prefixes
    /// the corner id.
    fn premise_names(&self) -> Vec<String>;
    /// θ at a travel Δ, rate Δ̇ and internal states (the command does not enter).
    fn premise_values(&self, input: &ElementInput, states: &[f64]) -> Vec<f64> {
        let mut theta = vec![0.0; self.premise_names().len()];
        self.premise_values_into(input, states, &mut theta);
        theta
    }
    /// θ into `theta` (one per premise name), allocating nothing: the form a T-S plant
    /// calls at every right-hand-side evaluation.
    fn premise_values_into(&self, input: &ElementInput, states: &[f64], theta: &mut [f64]);
    /// Where premise j can be at all, whatever the motion; default unbounded.
    fn premise_range(&self, _j: usize) -> (f64, f64) {
        (f64::NEG_INFINITY, f64::INFINITY)
    }
    /// The element with θ frozen: its force and state rates are affine in (Δ, Δ̇, states,
    /// command), equal to the element's own wherever θ(Δ, Δ̇, states) = `theta` and the
    /// command is inside its range, and zero at rest with the coil at `command0` (the
    /// operating point the T-S model is written about).
    fn frozen(&self, theta: &[f64], command0: f64) -> Arc<dyn DamperElement>;
}
