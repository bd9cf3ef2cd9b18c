//! Linear analysis: linearisation, modes, frequency response.

pub mod characterize;
pub mod linear;

pub use characterize::{characterize, Loop, SineTest};
pub use linear::{linearize, modes, LinearModel, Mode};
