//! Linearisation about static equilibrium, modes and frequency response.

use crate::error::{Error, Result};
use crate::sim::Plant;
use crate::vehicle::VehicleModel;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// ẋ = A x + B u, y = C x + D u about static equilibrium (x = 0, flat road, no loads).
/// Inputs: `<c>.road` for every corner, `<c>.road_rate` for every corner with tyre
/// damping c_t > 0 (the model depends on ż_r only through c_t), then `<c>.command`.
#[derive(Debug, Clone)]
pub struct LinearModel {
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    /// For each corner: (column of its road input, column of its rate input if any).
    pub road_columns: Vec<(String, usize, Option<usize>)>,
}

/// One mode: a complex-conjugate pair (or a real eigenvalue).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// |λ| / 2π in Hz.
    pub frequency_hz: f64,
    /// −Re λ / |λ|.
    pub damping_ratio: f64,
    /// λ with Im λ ≥ 0.
    pub eigenvalue: Complex64,
}

/// Perturbation for central differences (SI units: m, m/s, N). The models are linear
/// about equilibrium, so the quotient is exact up to rounding; the step is small enough
/// that a tyre with lift-off stays in contact and large enough to keep rounding at the
/// 1e-12 level.
const FD_STEP: f64 = 1e-4;

/// Linearises the model by central differences of its own right-hand side and outputs
/// (so the matrices are exactly what the simulator integrates). A bilinear damper is
/// linearised to its mean coefficient (the central difference about Δ̇ = 0).
pub fn linearize(m: &VehicleModel) -> Result<LinearModel> {
    let nx = m.state_names().len();
    let nc = m.vehicle.corners.len();
    let ncmd = m.n_commands();
    let mut inputs = Vec::new();
    let mut road_columns = Vec::new();
    for c in &m.vehicle.corners {
        inputs.push(format!("{}.road", c.id));
    }
    for (i, c) in m.vehicle.corners.iter().enumerate() {
        let rate = (c.tire.damping > 0.0).then(|| {
            inputs.push(format!("{}.road_rate", c.id));
            inputs.len() - 1
        });
        road_columns.push((c.id.clone(), i, rate));
    }
    let mut cmd_names = vec![String::new(); ncmd];
    for (i, c) in m.vehicle.corners.iter().enumerate() {
        if let Some(k) = m.command_index()[i] {
            cmd_names[k] = format!("{}.command", c.id);
        }
    }
    let cmd0 = inputs.len();
    inputs.extend(cmd_names);
    let nu = inputs.len();
    let ny = m.channels().len();
    // Evaluates (ẋ, y) at state x and input vector v.
    let eval = |x: &[f64], v: &[f64], dx: &mut [f64], y: &mut [f64]| {
        let mut road = vec![(0.0, 0.0); nc];
        for (i, (_, zc, rc)) in road_columns.iter().enumerate() {
            road[i] = (v[*zc], rc.map_or(0.0, |j| v[j]));
        }
        let u = &v[cmd0..];
        m.rhs_explicit(x, u, &road, [0.0; 3], dx);
        m.outputs_explicit(x, u, &road, [0.0; 3], y);
    };
    let x0 = m.initial_state();
    let v0 = vec![0.0; nu];
    let mut a = DMatrix::zeros(nx, nx);
    let mut b = DMatrix::zeros(nx, nu);
    let mut c = DMatrix::zeros(ny, nx);
    let mut d = DMatrix::zeros(ny, nu);
    let (mut fp, mut fm) = (vec![0.0; nx], vec![0.0; nx]);
    let (mut yp, mut ym) = (vec![0.0; ny], vec![0.0; ny]);
    for j in 0..nx {
        let mut xp = x0.clone();
        let mut xm = x0.clone();
        xp[j] += FD_STEP;
        xm[j] -= FD_STEP;
        eval(&xp, &v0, &mut fp, &mut yp);
        eval(&xm, &v0, &mut fm, &mut ym);
        for i in 0..nx {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * FD_STEP);
        }
        for i in 0..ny {
            c[(i, j)] = (yp[i] - ym[i]) / (2.0 * FD_STEP);
        }
    }
    for j in 0..nu {
        let mut vp = v0.clone();
        let mut vm = v0.clone();
        vp[j] += FD_STEP;
        vm[j] -= FD_STEP;
        eval(&x0, &vp, &mut fp, &mut yp);
        eval(&x0, &vm, &mut fm, &mut ym);
        for i in 0..nx {
            b[(i, j)] = (fp[i] - fm[i]) / (2.0 * FD_STEP);
        }
        for i in 0..ny {
            d[(i, j)] = (yp[i] - ym[i]) / (2.0 * FD_STEP);
        }
    }
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return Err(Error::Linalg(
            "linearisation produced non-finite matrices".into(),
        ));
    }
    Ok(LinearModel {
        states: m.state_names().to_vec(),
        inputs,
        outputs: m.channels().iter().map(|c| c.name.clone()).collect(),
        a,
        b,
        c,
        d,
        road_columns,
    })
}

/// Modes of A: one per complex-conjugate pair and per real eigenvalue, sorted by
/// frequency (then damping).
pub fn modes(a: &DMatrix<f64>) -> Result<Vec<Mode>> {
    let ev = a
        .clone()
        .try_schur(1e-14, 10_000)
        .ok_or_else(|| Error::Linalg("eigenvalues: the Schur iteration did not converge".into()))?
        .complex_eigenvalues();
    let mut out: Vec<Mode> = ev
        .iter()
        .filter(|l| l.im >= 0.0)
        .map(|l| {
            let mag = l.norm();
            Mode {
                frequency_hz: mag / (2.0 * std::f64::consts::PI),
                damping_ratio: if mag > 0.0 { -l.re / mag } else { 0.0 },
                eigenvalue: Complex64::new(l.re, l.im),
            }
        })
        .collect();
    out.sort_by(|p, q| {
        p.frequency_hz
            .total_cmp(&q.frequency_hz)
            .then(p.damping_ratio.total_cmp(&q.damping_ratio))
    });
    Ok(out)
}

impl LinearModel {
    /// Frequency response of output `o` (index into `outputs`) to the road height under
    /// corner `corner` (its rate taken as jω times it) at f Hz: C (jωI − A)⁻¹ (B_z + jω B_ż)
    /// + D_z + jω D_ż, in output units per metre.
    pub fn road_response(&self, corner: usize, f_hz: f64) -> Result<Vec<Complex64>> {
        let (_, zc, rc) = &self.road_columns[corner];
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let jw = Complex64::new(0.0, w);
        let n = self.a.nrows();
        let mut m = DMatrix::<Complex64>::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = Complex64::new(-self.a[(i, j)], 0.0);
            }
            m[(i, i)] += jw;
        }
        let mut rhs = nalgebra::DVector::<Complex64>::zeros(n);
        for i in 0..n {
            rhs[i] = Complex64::new(self.b[(i, *zc)], 0.0)
                + rc.map_or(Complex64::new(0.0, 0.0), |r| jw * self.b[(i, r)]);
        }
        let x = m
            .lu()
            .solve(&rhs)
            .ok_or_else(|| Error::Linalg(format!("jωI − A is singular at {f_hz} Hz")))?;
        Ok((0..self.c.nrows())
            .map(|o| {
                let mut s = Complex64::new(self.d[(o, *zc)], 0.0)
                    + rc.map_or(Complex64::new(0.0, 0.0), |r| jw * self.d[(o, r)]);
                for j in 0..n {
                    s += self.c[(o, j)] * x[j];
                }
                s
            })
            .collect())
    }
}
