//! Simulation engine: the Plant trait, integrators (RK4, DOPRI5), the Runner, Recording.

pub mod dense;
pub mod dopri5;
pub mod plant;
pub mod recording;
pub mod rk4;
pub mod rosenbrock;
pub mod runner;
pub mod stats;
pub mod stepper;

pub use dopri5::Dopri5Settings;
pub use plant::{Channel, Plant};
pub use recording::Recording;
pub use runner::{Method, RunSettings, Runner};
pub use stats::SolverStats;
