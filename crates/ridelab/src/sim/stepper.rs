//! One-step methods behind a common interface, so that the segment driver (output
//! sampling, event location, divergence checks) is written once for all of them.

use super::dense::Dense;
use super::{Plant, SolverStats};

/// Outcome of one attempted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attempt {
    /// Whether the step met the error tolerance (always true for fixed-step methods).
    pub accepted: bool,
}

/// A one-step integration method.
pub trait Stepper {
    /// Starts a smooth segment at (t, x): evaluates f(t, x) and resets any history
    /// (FSAL stages, step-size controller memory are kept).
    fn start(&mut self, plant: &dyn Plant, t: f64, x: &[f64], u: &[f64], stats: &mut SolverStats);
    /// Step size for the next attempt from t, never past `t_end`.
    fn propose(
        &mut self,
        plant: &dyn Plant,
        t: f64,
        x: &[f64],
        u: &[f64],
        t_end: f64,
        stats: &mut SolverStats,
    ) -> f64;
    /// Attempts a step of size h from (t, x). On acceptance the end state is `x1()`.
    fn attempt(
        &mut self,
        plant: &dyn Plant,
        t: f64,
        x: &[f64],
        u: &[f64],
        h: f64,
        stats: &mut SolverStats,
    ) -> Attempt;
    /// End state of the last attempt.
    fn x1(&self) -> &[f64];
    /// Interpolant over the last attempt (valid after `attempt`).
    fn dense(&self) -> &dyn Dense;
    /// Makes the last attempt's end the start of the next step.
    fn commit(&mut self);
    /// Whether the step size is adaptive (a forced short step may be rejected).
    fn adaptive(&self) -> bool;
}

/// The step an adaptive method takes towards the segment end: `h`, or the whole `rest` if
/// it is within 1 % of `h` (so that no sliver of a step is left before the end).
pub fn clip_to_segment(h: f64, rest: f64) -> f64 {
    if rest <= 1.01 * h {
        rest
    } else {
        h
    }
}
