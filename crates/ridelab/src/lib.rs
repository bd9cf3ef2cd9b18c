//! ridelab: vehicle suspension simulation and controller design.
//!
//! See `docs/models.md` for every equation and sign convention.

pub mod error;
pub mod metrics;
pub mod road;

pub use error::{Error, Result};
