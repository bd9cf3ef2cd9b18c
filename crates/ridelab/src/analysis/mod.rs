//! Linear analysis: linearisation, modes, frequency response.

pub mod linear;

pub use linear::{linearize, modes, LinearModel, Mode};
