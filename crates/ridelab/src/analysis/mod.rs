//! Linear analysis: linearisation, modes, frequency response, stationary covariance.

pub mod characterize;
pub mod covariance;
pub mod linear;

pub use characterize::{characterize, Loop, SineTest};
pub use linear::{linearize, modes, LinearModel, Mode};
