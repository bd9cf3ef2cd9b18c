//! Linear analysis: linearisation, modes, frequency response.

pub mod characterize;
pub mod linear;
pub mod lqr;

pub use characterize::{characterize, Loop, SineTest};
pub use linear::{linearize, modes, LinearModel, Mode};
pub use lqr::{design_lqr, LqrDesign, LqrWeights};
