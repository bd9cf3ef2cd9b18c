//! Vehicle models: one template (a rigid body on N corners with small-angle kinematics)
//! for the quarter car, half car in pitch or roll, full car and full car with a seat.

pub mod layout;
pub mod mcpherson;
pub mod model;
pub mod spec;
pub mod statics;
pub mod validate;

pub use mcpherson::McPherson;
pub use model::VehicleModel;
pub use spec::{AntiRollBar, Body, Corner, Loads, Seat, Tire, Topology, Vehicle, STANDARD_GRAVITY};
