//! Continuous algebraic Riccati equation: matrix-sign solution refined by Newton–Kleinman.

use super::lyapunov;
use crate::error::{Error, Result};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Solution of Aᵀ P + P A − (P B + N) R⁻¹ (Bᵀ P + Nᵀ) + Q = 0, with the optimal gain
/// K = R⁻¹ (Bᵀ P + Nᵀ) of u = −K x, and its verification (python-control style): the
/// relative residual and the closed-loop eigenvalues of A − B K.
#[derive(Debug, Clone)]
pub struct CareSolution {
    pub p: DMatrix<f64>,
    pub k: DMatrix<f64>,
    /// ‖residual‖_F / max(1, ‖Q‖_F, ‖Aᵀ P‖_F).
    pub residual: f64,
    pub closed_loop_eigenvalues: Vec<Complex64>,
    /// Newton–Kleinman iterations used to refine the sign-function solution.
    pub refinements: usize,
}

fn check_dims(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: &DMatrix<f64>,
) -> Result<()> {
    let (nx, nu) = (a.nrows(), b.ncols());
    let ok = a.ncols() == nx
        && b.nrows() == nx
        && q.shape() == (nx, nx)
        && r.shape() == (nu, nu)
        && n.shape() == (nx, nu);
    if ok {
        Ok(())
    } else {
        Err(Error::Linalg(format!(
            "care: sizes do not match (A {:?}, B {:?}, Q {:?}, R {:?}, N {:?})",
            a.shape(),
            b.shape(),
            q.shape(),
            r.shape(),
            n.shape()
        )))
    }
}

fn residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r_inv: &DMatrix<f64>,
    n: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> (DMatrix<f64>, f64) {
    let pbn = p * b + n;
    let res = a.transpose() * p + p * a - &pbn * r_inv * pbn.transpose() + q;
    let scale = 1.0f64.max(q.norm()).max((a.transpose() * p).norm());
    let rel = res.norm() / scale;
    (res, rel)
}

/// Solves the CARE for the stabilising P. Steps: (1) the matrix sign function of the
/// Hamiltonian H = [[Ā, −B R⁻¹ Bᵀ], [−Q̄, −Āᵀ]] (Ā = A − B R⁻¹ Nᵀ, Q̄ = Q − N R⁻¹ Nᵀ) by
/// Newton's iteration with determinant scaling (Byers 1987); P from the stable invariant
/// subspace, [W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁] in the least-squares sense (Roberts 1980);
/// (2) Newton–Kleinman steps (Kleinman 1968), each a Lyapunov solve, until the residual
/// stops falling. Errors: R not symmetric positive definite; H with eigenvalues on the
/// imaginary axis (the pair is not stabilisable / detectable), sign iteration not
/// converging; a closed loop that is not stable.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: &DMatrix<f64>,
) -> Result<CareSolution> {
    check_dims(a, b, q, r, n)?;
    let nx = a.nrows();
    if (r - r.transpose()).norm() > 1e-12 * r.norm().max(1.0) {
        return Err(Error::Linalg("care: R must be symmetric".into()));
    }
    let chol = r.clone().cholesky().ok_or_else(|| {
        Error::Linalg(
            "care: R must be positive definite (singular or indefinite input weight)".into(),
        )
    })?;
    let r_inv = chol.inverse();
    let abar = a - b * &r_inv * n.transpose();
    let qbar = q - n * &r_inv * n.transpose();
    let g = b * &r_inv * b.transpose();
    let mut h = DMatrix::<f64>::zeros(2 * nx, 2 * nx);
    h.view_mut((0, 0), (nx, nx)).copy_from(&abar);
    h.view_mut((0, nx), (nx, nx)).copy_from(&(-&g));
    h.view_mut((nx, 0), (nx, nx)).copy_from(&(-&qbar));
    h.view_mut((nx, nx), (nx, nx))
        .copy_from(&(-abar.transpose()));
    // Sign iteration Z ← (c Z + (c Z)⁻¹)/2, c = |det Z|^(−1/m).
    let m = (2 * nx) as f64;
    let mut z = h;
    let mut converged = false;
    for _ in 0..200 {
        let lu = z.clone().lu();
        let det = lu.determinant();
        let zi = lu.try_inverse().ok_or_else(|| Error::Linalg("care: the Hamiltonian has eigenvalues on the imaginary axis (not stabilisable or not detectable)".into()))?;
        let c = if det.is_finite() && det != 0.0 {
            det.abs().powf(-1.0 / m)
        } else {
            1.0
        };
        let znew = (&z * c + zi / c) * 0.5;
        let diff = (&znew - &z).norm() / znew.norm();
        z = znew;
        if !diff.is_finite() {
            break;
        }
        if diff < 1e-13 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(Error::Linalg("care: the sign iteration did not converge (eigenvalues near the imaginary axis: not stabilisable or not detectable?)".into()));
    }
    let w11 = z.view((0, 0), (nx, nx)).into_owned();
    let w12 = z.view((0, nx), (nx, nx)).into_owned();
    let w21 = z.view((nx, 0), (nx, nx)).into_owned();
    let w22 = z.view((nx, nx), (nx, nx)).into_owned();
    let eye = DMatrix::<f64>::identity(nx, nx);
    let mut lhs = DMatrix::<f64>::zeros(2 * nx, nx);
    lhs.view_mut((0, 0), (nx, nx)).copy_from(&w12);
    lhs.view_mut((nx, 0), (nx, nx)).copy_from(&(&w22 + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * nx, nx);
    rhs.view_mut((0, 0), (nx, nx)).copy_from(&(-(&w11 + &eye)));
    rhs.view_mut((nx, 0), (nx, nx)).copy_from(&(-&w21));
    let svd = lhs.svd(true, true);
    let mut p = svd
        .solve(&rhs, 1e-14)
        .map_err(|e| Error::Linalg(format!("care: least-squares solve failed: {e}")))?;
    p = (&p + p.transpose()) * 0.5;
    // Newton–Kleinman refinement.
    let (_, mut rel) = residual(a, b, q, &r_inv, n, &p);
    let mut refinements = 0;
    for _ in 0..8 {
        let k = &r_inv * (b.transpose() * &p + n.transpose());
        let ak = a - b * &k;
        let c = q + k.transpose() * r * &k - n * &k - k.transpose() * n.transpose();
        let Ok(pn) = lyapunov(&ak, &c) else { break };
        let (_, rn) = residual(a, b, q, &r_inv, n, &pn);
        if rn.is_nan() || rn >= rel {
            break;
        }
        p = pn;
        rel = rn;
        refinements += 1;
        if rel < 1e-15 {
            break;
        }
    }
    let k = &r_inv * (b.transpose() * &p + n.transpose());
    let acl = a - b * &k;
    let eig: Vec<Complex64> = acl
        .clone()
        .try_schur(1e-14, 10_000)
        .ok_or_else(|| Error::Linalg("care: closed-loop eigenvalues did not converge".into()))?
        .complex_eigenvalues()
        .iter()
        .map(|l| Complex64::new(l.re, l.im))
        .collect();
    if let Some(l) = eig.iter().find(|l| l.re >= 0.0) {
        return Err(Error::Linalg(format!("care: the closed loop is not stable (eigenvalue {l}); the pair (A, B) is not stabilisable or (A, Q) not detectable")));
    }
    Ok(CareSolution {
        p,
        k,
        residual: rel,
        closed_loop_eigenvalues: eig,
        refinements,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_riccati_has_its_closed_form() {
        // a p·2 − p² b²/r + q = 0 → p = (a + √(a² + b² q / r)) r / b².
        let (a, b, q, r) = (0.5, 2.0, 3.0, 0.7);
        let s = care(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            &DMatrix::from_element(1, 1, q),
            &DMatrix::from_element(1, 1, r),
            &DMatrix::zeros(1, 1),
        )
        .expect("solve");
        let p = (a + (a * a + b * b * q / r).sqrt()) * r / (b * b);
        assert!((s.p[(0, 0)] - p).abs() < 1e-12 * p);
        assert!((s.k[(0, 0)] - b * p / r).abs() < 1e-12);
    }

    #[test]
    fn unstabilisable_pair_is_an_error() {
        // An unstable mode that the input cannot reach.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let e = care(
            &a,
            &b,
            &DMatrix::identity(2, 2),
            &DMatrix::identity(1, 1),
            &DMatrix::zeros(2, 1),
        );
        assert!(e.is_err());
    }

    #[test]
    fn singular_r_is_an_error() {
        let a = DMatrix::from_element(1, 1, -1.0);
        let e = care(
            &a,
            &DMatrix::from_element(1, 1, 1.0),
            &DMatrix::from_element(1, 1, 1.0),
            &DMatrix::zeros(1, 1),
            &DMatrix::zeros(1, 1),
        );
        assert!(matches!(e, Err(Error::Linalg(m)) if m.contains("positive definite")));
    }
}
