//! Solver statistics reported with every run.

use serde::Serialize;

/// Counts of integrator work. Snapshot these in tests rather than timings.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct SolverStats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (error too large, or retaken to land on an event).
    pub rejected_steps: u64,
    /// Right-hand-side evaluations, including those made to compute outputs and controller
    /// measurements (event-function evaluations are not counted).
    pub rhs_evals: u64,
    /// Located events (tyre lift-off / touch-down, damper switching).
    pub events: u64,
}
