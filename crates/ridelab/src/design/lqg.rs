//! LQG design: the LQR gain on a steady-state Kalman estimate from noisy measured
//! channels.

use super::lqr::LqrDesign;
use crate::analysis::linearize;
use crate::error::{Error, Result};
use crate::linalg::{c2d, care, CareSolution};
use crate::vehicle::VehicleModel;
use nalgebra::{DMatrix, DVector};

/// An LQG design: the LQR design, the Kalman filter (its Riccati solution is the
/// filter's verification: residual and estimator eigenvalues) and the estimator
/// discretised at the sample time.
#[derive(Debug, Clone)]
pub struct LqgDesign {
    pub lqr: LqrDesign,
    /// Measured channels and the standard deviation of their noise at the sample time.
    pub measured: Vec<String>,
    pub noise_std: Vec<f64>,
    /// The filter CARE (Aᵀ, Cᵀ, G W Gᵀ, V): P is the estimate's error covariance.
    pub filter: CareSolution,
    /// Kalman gain L = P Cᵀ V⁻¹.
    pub l: DMatrix<f64>,
    /// Discretised estimator x̂⁺ = F x̂ + G [u; y], and the feedthrough D of y = C x + D u.
    pub f: DMatrix<f64>,
    pub g: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub sample_time: f64,
    /// Seed of the measurement-noise stream of controllers built from this design
    /// (ChaCha8; every run starts the stream afresh).
    pub noise_seed: u64,
}

/// The road height enters as white noise of intensity `road_noise` (m²·s) through the
/// road columns of the linear model; each measured channel y = C x + D u carries white
/// noise of standard deviation σ at the sample time, i.e. intensity σ² T_s. The filter
/// Riccati equation is the dual CARE (Aᵀ, Cᵀ, G W Gᵀ, V), L = P Cᵀ V⁻¹ (Anderson &
/// Moore, Optimal Filtering, 1979, ch. 3), and the estimator is discretised by
/// zero-order hold. `measured` is (channel, σ) in the order the controller reads them;
/// `path` names the design table in errors (e.g. `design.lqg`).
pub fn design_lqg(
    model: &VehicleModel,
    lqr: LqrDesign,
    measured: &[(String, f64)],
    road_noise: f64,
    sample_time: f64,
    noise_seed: u64,
    path: &str,
) -> Result<LqgDesign> {
    crate::error::require_positive("sample_time", sample_time)?;
    crate::error::require_positive(&format!("{path}.road_noise"), road_noise)?;
    if measured.is_empty() {
        return Err(Error::invalid(
            format!("{path}.measured"),
            "needs at least one measured channel",
        ));
    }
    let lin = linearize(model)?;
    let nx = lin.a.nrows();
    let cmd: Vec<usize> = lqr
        .inputs
        .iter()
        .map(|n| lin.inputs.iter().position(|i| i == n))
        .collect::<Option<_>>()
        .ok_or_else(|| Error::invalid(path, "the LQR design's inputs are not the model's"))?;
    let road: Vec<usize> = lin
        .inputs
        .iter()
        .enumerate()
        .filter(|(_, n)| n.ends_with(".road"))
        .map(|(k, _)| k)
        .collect();
    let mut rows = Vec::new();
    for (name, sd) in measured {
        let at = format!("{path}.measured.{name}");
        crate::error::require_positive(&at, *sd)?;
        // The filter works with the intensity σ² T_s: it must be a normal number (σ =
        // 1e300 overflowed it to inf and the estimate to NaN).
        let intensity = sd * sd * sample_time;
        if !intensity.is_normal() {
            return Err(Error::invalid(
                &at,
                format!(
                    "σ = {} (in the channel's unit) gives a noise intensity σ²·T_s = {}; allowed: σ with σ²·T_s a finite nonzero number (about 1e-150 to 1e150)",
                    crate::number::format(*sd),
                    crate::number::format(intensity)
                ),
            ));
        }
        let r = lin.outputs.iter().position(|o| o == name).ok_or_else(|| {
            Error::invalid(
                &at,
                "unknown measured channel (see channels.json of a run for the names)",
            )
        })?;
        rows.push(r);
    }
    let ny = rows.len();
    let nu = cmd.len();
    let c = DMatrix::from_fn(ny, nx, |i, j| lin.c[(rows[i], j)]);
    let dm = DMatrix::from_fn(ny, nu, |i, j| lin.d[(rows[i], cmd[j])]);
    let gmat = DMatrix::from_fn(nx, road.len(), |i, j| lin.b[(i, road[j])]);
    let qf = &gmat * gmat.transpose() * road_noise;
    let v = DMatrix::from_diagonal(&DVector::from_iterator(
        ny,
        measured.iter().map(|(_, s)| s * s * sample_time),
    ));
    let filter = care(
        &lin.a.transpose(),
        &c.transpose(),
        &qf,
        &v,
        &DMatrix::zeros(nx, ny),
    )
    .map_err(|e| match e {
        Error::Linalg(m) => {
            // Noise intensities spanning too many decades (a road noise of 1e300 m²·s
            // beside σ²·T_s of 1e-9): name the extreme one, as the LQR does its weights.
            let mut all: Vec<(String, f64)> = vec![(format!("{path}.road_noise"), road_noise)];
            all.extend(
                measured
                    .iter()
                    .map(|(n, s)| (format!("{path}.measured.{n}"), s * s * sample_time)),
            );
            match crate::design::lqr::widest(&all, "noise intensities") {
                Some((key, span)) => Error::invalid(key, format!("Kalman filter: {m}; {span}")),
                None => Error::invalid(path, format!("Kalman filter: {m}")),
            }
        }
        other => other,
    })?;
    let vinv = v
        .clone()
        .try_inverse()
        .ok_or_else(|| Error::invalid(format!("{path}.measured"), "singular noise covariance"))?;
    let l = &filter.p * c.transpose() * vinv;
    let ae = &lin.a - &l * &c;
    let mut be = DMatrix::zeros(nx, nu + ny);
    be.view_mut((0, 0), (nx, nu))
        .copy_from(&(&lqr.b - &l * &dm));
    be.view_mut((0, nu), (nx, ny)).copy_from(&l);
    let (f, g) = c2d(&ae, &be, sample_time);
    Ok(LqgDesign {
        lqr,
        measured: measured.iter().map(|(n, _)| n.clone()).collect(),
        noise_std: measured.iter().map(|(_, s)| *s).collect(),
        filter,
        l,
        f,
        g,
        d: dm,
        sample_time,
        noise_seed,
    })
}
