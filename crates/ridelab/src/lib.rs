//! ridelab: vehicle suspension simulation and controller design.
//!
//! See `docs/models.md` for every equation and sign convention.

pub mod analysis;
pub mod control;
pub mod cosim;
pub mod design;
pub mod element;
pub mod error;
pub mod fuzzy;
pub mod input;
pub mod linalg;
pub mod lmi;
pub mod metrics;
pub mod road;
pub mod scenario;
pub mod sim;
pub mod study;
pub mod table;
pub mod ts;
pub mod vehicle;

pub use error::{BindingError, Error, Result};
pub mod number;

// Links Debian's OpenBLAS/LAPACK for Clarabel's PSD cones (feature `lmi` only).
#[cfg(feature = "lmi")]
extern crate openblas_src;
pub use table::TimeTable;
