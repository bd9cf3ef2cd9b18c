//! Optimisation and Pareto fronts over a scenario's parameters (docs/scenarios.md,
//! "Optimisation"; `ridelab optimize`).
//!
//! - [`plan`]: the optimisation file ([`OptimizeSpec`]) and its plan: design variables
//!   with bounds (linear or log scale), objectives and constraints as metric
//!   [`expr`]essions, the evaluation budget;
//! - the methods, ask-and-tell over the unit cube, ranked by Deb's feasibility rules
//!   ([`fitness`]): [`cmaes`] (default, IPOP restarts), [`nelder_mead`], [`nsga2`]
//!   (two or three objectives);
//! - [`driver`]: evaluates each generation as runs of a batch (in parallel, journaled,
//!   resumable by replay) and collects the best design and the Pareto front.

pub mod cmaes;
pub mod driver;
pub mod expr;
pub mod fitness;
pub mod nelder_mead;
pub mod nsga2;
pub mod plan;

pub use driver::{optimize, OptimizeOptions, OptimizeResult};
pub use fitness::Fitness;
pub use plan::{OptimizePlan, OptimizeSpec};

/// An optimiser in ask-and-tell form over the unit cube [0, 1]ⁿ: `ask` gives the next
/// points to evaluate (a generation, evaluated together), `tell` their fitness in the
/// same order. Deterministic given its seed, which makes resuming a replay.
pub trait Method: Send {
    /// The next points; empty when the method has finished.
    fn ask(&mut self) -> Vec<Vec<f64>>;
    /// The fitness of the points of the last `ask`, in order.
    fn tell(&mut self, fitness: &[Fitness]);
    /// Why it finished, once it has.
    fn finished(&self) -> Option<&str>;
    /// Its state in a few words (progress lines).
    fn describe(&self) -> String;
}
