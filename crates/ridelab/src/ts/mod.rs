//! Takagi–Sugeno models of the simulator's own plant (issue 14: one plant). The T-S
//! method itself (`fuzzy::takagi_sugeno`: premises, vertex systems, memberships) is
//! shared with models written in TOML; what lives here is derived from a
//! `VehicleModel` and the sector forms of its dampers:
//!
//! - [`from_vehicle`]: [`VehicleTs`], the T-S model of a vehicle, in the vehicle's own
//!   state names and order, about an operating point;
//! - [`plant`]: [`TsPlant`], that T-S model as a `Plant`, driven through the ordinary
//!   `Runner` by the same road and controllers as the nonlinear vehicle;
//! - [`validate`]: the two side by side on test roads, and sectors from the envelope;
//! - [`closed_loop`]: a controller on either, with a PDC design's figures of merit;
//! - [`study`]: the study file of `ridelab ts build | validate` with
//!   `[model] type = "vehicle"`.

pub mod closed_loop;
pub mod from_vehicle;
pub mod plant;
pub mod study;
pub mod validate;

pub use from_vehicle::VehicleTs;
pub use plant::TsPlant;
