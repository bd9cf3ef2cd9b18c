//! Linear algebra for control design: Lyapunov and Riccati equations, ZOH discretisation.

pub mod c2d;
pub mod care;
pub mod lu_in_place;
pub mod lyapunov;
pub mod lyapunov_schur;

pub use c2d::c2d;
pub use care::{care, CareSolution};
pub use lu_in_place::LuInPlace;
pub use lyapunov::lyapunov;
pub use lyapunov_schur::lyapunov_schur;

/// A matrix as its rows (row-major), the layout of every matrix in the JSON outputs
/// (docs/outputs.md). Adding 0.0 turns −0.0 into 0.0 so that outputs do not depend on the
/// sign of zero.
pub fn matrix_rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)] + 0.0).collect())
        .collect()
}
