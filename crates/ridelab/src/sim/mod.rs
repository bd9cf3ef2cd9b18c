//! Simulation engine: the Plant trait, integrators (RK4, DOPRI5, ROS34PW2), the Runner,
//! and where its samples go: a Recording in memory or streaming sinks (metrics, files).

pub mod dense;
pub mod dopri5;
pub mod plant;
pub mod recording;
pub mod rk4;
pub mod rosenbrock;
pub mod runner;
pub mod selection;
pub mod sink;
pub mod stats;
pub mod stepper;
pub mod timeseries;

pub use dopri5::Dopri5Settings;
pub use plant::{Channel, Plant};
pub use recording::Recording;
pub use runner::{Method, RunSettings, Runner};
pub use selection::OutputSelection;
pub use sink::{Fanout, SampleSink};
pub use stats::SolverStats;
