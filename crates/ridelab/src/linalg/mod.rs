//! Linear algebra for control design: Lyapunov and Riccati equations.

pub mod care;
pub mod lyapunov;

pub use care::{care, CareSolution};
pub use lyapunov::lyapunov;
