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
    // Rates spanning more than 1e15 leave K numerically singular even when the LU
    // factorisation completes (a 1e300 N/m spring beside 18 000 N/m tyres gave negative
    // static loads instead of an error), so they are refused before solving.
    if let Some(e) = rate_span(v) {
        return Err(e);
    }
    let q = DMatrix::from(k).lu().solve(&f).ok_or_else(|| singular(v))?;
    Ok(v.corners
        .iter()
        .enumerate()
        .map(|(i, c)| -c.tire.stiffness * q[lay.wheel(i)])
        .collect())
}

/// Why K is singular, by key where one can be named: spring and tyre rates spanning more
/// than 1e15 (e.g. a 1.8e-295 N/m tyre beside an 18 000 N/m spring: the sum rounds to the
/// spring alone), so that K cannot be solved in double precision. The key named is the
/// end of the span farther from 1e5 N/m, a typical car rate. A zero spring or tyre rate
/// is named too. Otherwise the structural cause (a corner without a spring or tyre).
fn singular(v: &Vehicle) -> Error {
    let rates = rates(v);
    // A zero rate is a missing spring or tyre: K has no restoring term there.
    if let Some((key, _)) = rates.iter().find(|r| r.1 == 0.0) {
        return Error::invalid(
            key.clone(),
            "0 N/m leaves the body or a wheel without static support: the stiffness matrix is singular (static equilibrium is undefined); allowed: > 0",
        );
    }
    if let Some(e) = rate_span(v) {
        return e;
    }
    Error::Linalg(
        "static equilibrium is undefined: the stiffness matrix is singular (does every corner have a spring and a tyre?)"
            .into(),
    )
}

/// Every spring, tyre and anti-roll bar rate (N/m) with its key.
fn rates(v: &Vehicle) -> Vec<(String, f64)> {
    let mut rates: Vec<(String, f64)> = Vec::new();
    for c in &v.corners {
        if let Some(s) = c.spring {
            rates.push((
                format!("vehicle.corners.{}.spring.stiffness", c.id),
                s.stiffness,
            ));
        }
        rates.push((
            format!("vehicle.corners.{}.tire.stiffness", c.id),
            c.tire.stiffness,
        ));
    }
    // An anti-roll bar's equivalent vertical rate (N/m) adds to the same matrix, so it
    // takes part in the span (a zero bar is simply no bar).
    rates.extend(
        v.anti_roll_bars
            .iter()
            .map(|b| (b.key.clone(), b.stiffness)),
    );
    rates
}

/// Positive rates spanning more than 1e15, named at the end of the span farther from
/// 1e5 N/m (a typical car rate).
fn rate_span(v: &Vehicle) -> Option<Error> {
    let rates = rates(v);
    let positive = || rates.iter().filter(|r| r.1 > 0.0);
    let lo = positive().min_by(|a, b| a.1.total_cmp(&b.1))?;
    let hi = positive().max_by(|a, b| a.1.total_cmp(&b.1))?;
    if hi.1 / lo.1 <= 1e15 {
        return None;
    }
    let far = |k: f64| (k / 1e5).ln().abs();
    let named = if far(lo.1) >= far(hi.1) { lo } else { hi };
    Some(Error::invalid(
        named.0.clone(),
        format!(
            "{} N/m makes the stiffness matrix singular in double precision (static equilibrium is undefined): the rates span {} N/m ({}) to {} N/m ({}); allowed: rates within 1e15 of each other",
            crate::number::format(named.1),
            crate::number::format(lo.1),
            lo.0,
            crate::number::format(hi.1),
            hi.0
        ),
    ))
}
