//! Continuous Lyapunov equation by the Bartels–Stewart method (real Schur form).
//!
//! R. H. Bartels and G. W. Stewart, "Solution of the matrix equation AX + XB = C",
//! Comm. ACM 15(9), 1972, 820–826. O(n³) work and O(n²) memory, against O(n⁶) and O(n⁴)
//! for the Kronecker form of [`super::lyapunov`]: for the 30-odd states of a full car
//! with road filters, delays and the ISO 2631 weighting, microseconds instead of a second.

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// Solves A P + P Aᵀ + Q = 0 for P (n × n), the stationary covariance equation of
/// ẋ = A x + w with E[w(t) w(τ)ᵀ] = Q δ(t − τ).
///
/// With the real Schur form A = U T Uᵀ (T quasi-upper-triangular: 1 × 1 and 2 × 2
/// diagonal blocks), Y = Uᵀ P U solves T Y + Y Tᵀ = −F, F = Uᵀ Q U. Block (i, j) of that
/// equation reads
///
/// T_ii Y_ij + Y_ij T_jjᵀ = −F_ij − Σ_{k>i} T_ik Y_kj − Σ_{l>j} Y_il T_jlᵀ,
///
/// so the blocks follow from the last backwards (j descending, then i descending), each a
/// Kronecker system of at most 4 unknowns. P is symmetrised on return (exact for
/// symmetric Q). Returns P and the backward error
/// ‖A P + P Aᵀ + Q‖_F / (2‖A‖_F‖P‖_F + ‖Q‖_F), about n·ε when the solve is stable.
///
/// Errors: non-square or mismatched sizes, a Schur iteration that does not converge, or
/// eigenvalues with λ_i + λ_j = 0 (A not stable: no stationary covariance).
pub fn lyapunov_schur(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<(DMatrix<f64>, f64)> {
    let n = a.nrows();
    if a.ncols() != n || q.nrows() != n || q.ncols() != n {
        return Err(Error::Linalg(
            "lyapunov: A and Q must be square and of the same size".into(),
        ));
    }
    if n == 0 {
        return Ok((DMatrix::zeros(0, 0), 0.0));
    }
    let schur = a
        .clone()
        .try_schur(1e-15, 100_000)
        .ok_or_else(|| Error::Linalg("lyapunov: the Schur iteration did not converge".into()))?;
    let (u, t) = schur.unpack();
    let f = u.transpose() * q * &u;
    // Diagonal blocks of T: (start, size); a nonzero subdiagonal entry opens a 2 × 2 block.
    let mut blocks = Vec::new();
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            blocks.push((i, 2));
            i += 2;
        } else {
            blocks.push((i, 1));
            i += 1;
        }
    }
    let mut y = DMatrix::<f64>::zeros(n, n);
    for &(j0, nj) in blocks.iter().rev() {
        for &(i0, ni) in blocks.iter().rev() {
            // R = −F_ij − Σ_{k>i} T_ik Y_kj − Σ_{l>j} Y_il T_jlᵀ.
            let mut r = -f.view((i0, j0), (ni, nj)).clone_owned();
            let after_i = i0 + ni;
            if after_i < n {
                r -= t.view((i0, after_i), (ni, n - after_i))
                    * y.view((after_i, j0), (n - after_i, nj));
            }
            let after_j = j0 + nj;
            if after_j < n {
                r -= y.view((i0, after_j), (ni, n - after_j))
                    * t.view((j0, after_j), (nj, n - after_j)).transpose();
            }
            // T_ii Y + Y T_jjᵀ = R in Kronecker form, vec column-major:
            // (I_nj ⊗ T_ii + T_jj ⊗ I_ni) vec(Y) = vec(R).
            let tii = t.view((i0, i0), (ni, ni));
            let tjj = t.view((j0, j0), (nj, nj));
            let m = ni * nj;
            let mut k = DMatrix::<f64>::zeros(m, m);
            for c in 0..nj {
                for rr in 0..ni {
                    let row = rr + ni * c;
                    for p in 0..ni {
                        k[(row, p + ni * c)] += tii[(rr, p)];
                    }
                    for p in 0..nj {
                        k[(row, rr + ni * p)] += tjj[(c, p)];
                    }
                }
            }
            let rhs = DVector::from_iterator(m, (0..m).map(|idx| r[(idx % ni, idx / ni)]));
            let sol = k.lu().solve(&rhs).ok_or_else(|| {
                Error::Linalg(
                    "lyapunov: singular (A has eigenvalues with λi + λj = 0: not stable)".into(),
                )
            })?;
            for idx in 0..m {
                y[(i0 + idx % ni, j0 + idx / ni)] = sol[idx];
            }
        }
    }
    let p = &u * y * u.transpose();
    let p = (&p + p.transpose()) * 0.5;
    if p.iter().any(|v| !v.is_finite()) {
        return Err(Error::Linalg(
            "lyapunov: the solution is not finite (A not stable?)".into(),
        ));
    }
    // Backward error: the residual against the size of the terms that make it up
    // (2‖A‖‖P‖ + ‖Q‖, Frobenius norms), which round-off alone makes about n·ε.
    let residual = a * &p + &p * a.transpose() + q;
    let scale = (2.0 * a.norm() * p.norm() + q.norm()).max(f64::MIN_POSITIVE);
    Ok((p, residual.norm() / scale))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the Kronecker solver on a stable matrix with complex and real eigenvalues.
    #[test]
    fn agrees_with_the_kronecker_form() {
        let n = 7;
        // A stable, non-normal matrix: upper part plus an oscillatory 2×2 block.
        let mut a = DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                a[(i, j)] = ((i * 7 + j * 3) % 5) as f64 * 0.1 - 0.2;
            }
            a[(i, i)] -= 2.0 + i as f64 * 0.3;
        }
        a[(0, 1)] += 5.0;
        a[(1, 0)] -= 5.0;
        let b = DMatrix::<f64>::from_fn(n, 2, |i, j| (i + 2 * j) as f64 * 0.25 - 0.5);
        let q = &b * b.transpose() + DMatrix::<f64>::identity(n, n) * 0.1;
        let (p, residual) = lyapunov_schur(&a, &q).expect("stable");
        assert!(residual < 1e-13, "{residual}");
        // lyapunov() solves Aᵀ X + X A + C = 0: pass Aᵀ.
        let x = super::super::lyapunov(&a.transpose(), &q).expect("stable");
        assert!((&p - &x).norm() < 1e-12 * x.norm(), "{}", (&p - &x).norm());
    }

    /// ẋ = −a x + w with intensity q: P = q / (2a).
    #[test]
    fn scalar_closed_form_and_unstable_refused() {
        let a = DMatrix::from_element(1, 1, -3.0);
        let q = DMatrix::from_element(1, 1, 2.0);
        let (p, _) = lyapunov_schur(&a, &q).expect("stable");
        assert!((p[(0, 0)] - 1.0 / 3.0).abs() < 1e-15);
        let zero = DMatrix::from_element(1, 1, 0.0);
        assert!(lyapunov_schur(&zero, &q).is_err());
    }

    /// A damped oscillator ẍ + 2ζω ẋ + ω² x = w (intensity q): σ_x² = q/(4ζω³),
    /// σ_v² = q/(4ζω), uncorrelated.
    #[test]
    fn oscillator_closed_form() {
        let (w, z, q) = (2.0 * std::f64::consts::PI * 1.3, 0.2, 0.7);
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
        let mut qm = DMatrix::zeros(2, 2);
        qm[(1, 1)] = q;
        let (p, residual) = lyapunov_schur(&a, &qm).expect("stable");
        assert!(residual < 1e-14);
        assert!((p[(0, 0)] / (q / (4.0 * z * w.powi(3))) - 1.0).abs() < 1e-12);
        assert!((p[(1, 1)] / (q / (4.0 * z * w)) - 1.0).abs() < 1e-12);
        assert!(p[(0, 1)].abs() < 1e-14);
    }
}
