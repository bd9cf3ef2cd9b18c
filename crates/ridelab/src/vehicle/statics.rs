//! Static equilibrium under gravity: the tyre loads that lift-off and relative tyre-load
//! metrics are measured against.

use super::layout::Layout;
use super::Vehicle;
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// Static tyre loads (N, compression positive) per corner, from K q = f_g where K is the
/// stiffness matrix of springs, anti-roll bars, tyres and seat spring and f_g the weights
/// (body weight at the CG, seat and wheel weights). Statically indeterminate layouts
/// (four corners) are resolved by the springs, as in the real car.
pub fn static_tire_loads(v: &Vehicle, lay: &Layout) -> Result<Vec<f64>> {
    let k = lay.stiffness_matrix(v);
    let mut f = DVector::zeros(lay.nq);
    f[0] = -v.body.mass * v.gravity;
    if let (Some(s), Some(j)) = (&v.seat, lay.seat) {
        f[j] = -s.mass * v.gravity;
    }
    for (i, c) in v.corners.iter().enumerate() {
        f[lay.wheel(i)] = -c.unsprung_mass * v.gravity;
    }
    let q = DMatrix::from(k).lu().solve(&f).ok_or_else(|| {
        Error::Linalg(
            "static equilibrium is undefined: the stiffness matrix is singular (does every corner have a spring and a tyre?)"
                .into(),
        )
    })?;
    Ok(v.corners
        .iter()
        .enumerate()
        .map(|(i, c)| -c.tire.stiffness * q[lay.wheel(i)])
        .collect())
}
