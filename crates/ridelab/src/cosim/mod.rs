//! Co-simulation: a scenario's vehicle (the plant, without its controller) or its
//! controller as a unit that a master steps from one communication point to the next,
//! exchanging inputs and outputs by name: the model behind ridelab's FMI 2.0 FMUs
//! (`ridelab fmu build`, the `ridelab-fmu` shared library; docs/fmi.md).
//!
//! - [`variables`]: what a unit exposes (numbered once, the same way when the FMU is
//!   written and when it is instantiated).
//! - [`unit`]: the life cycle, values and `doStep` of one instance.
//! - [`road_inputs`]: the vehicle driven by road inputs from outside.
//! - [`model_description`]: writes `modelDescription.xml`.
//! - [`embed`]: the scenario made self-contained for the FMU's resources.
//! - [`connection`]: a plant and a controller unit connected by name.

pub mod connection;
mod controller_run;
pub mod embed;
pub mod model_description;
mod plant_run;
pub mod road_inputs;
pub mod unit;
pub mod variables;

pub use connection::Connection;
pub use model_description::{model_description, Description};
pub use road_inputs::RoadInputs;
pub use unit::{Phase, Unit};
pub use variables::{Causality, Interface, Role, UnitKind, ValueType, Variable};
