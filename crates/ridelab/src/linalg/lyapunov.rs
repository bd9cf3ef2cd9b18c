//! Continuous Lyapunov equation by the Kronecker (vectorised) form.

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// Solves Aᵀ X + X A + C = 0 for X (n × n), as (I ⊗ Aᵀ + Aᵀ ⊗ I) vec(X) = −vec(C) by LU.
/// O(n⁶) work: meant for vehicle models (n ≤ ~20), where it costs well under a
/// millisecond and needs no Schur reordering. X is symmetrised on return (exact for
/// symmetric C). Errors when A has eigenvalues λ_i + λ_j = 0 (singular system).
pub fn lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    if a.ncols() != n || c.nrows() != n || c.ncols() != n {
        return Err(Error::Linalg(
            "lyapunov: A and C must be square and of the same size".into(),
        ));
    }
    let at = a.transpose();
    let m = n * n;
    let mut k = DMatrix::<f64>::zeros(m, m);
    // vec is column-major: vec(X)[i + n j] = X[i, j].
    // (Aᵀ X)[i, j] = Σ_p Aᵀ[i, p] X[p, j]; (X A)[i, j] = Σ_p X[i, p] A[p, j].
    for j in 0..n {
        for i in 0..n {
            let row = i + n * j;
            for p in 0..n {
                k[(row, p + n * j)] += at[(i, p)];
                k[(row, i + n * p)] += a[(p, j)];
            }
        }
    }
    let rhs = DVector::from_iterator(m, (0..m).map(|r| -c[(r % n, r / n)]));
    let x = k.lu().solve(&rhs).ok_or_else(|| {
        Error::Linalg("lyapunov: singular (A has eigenvalues with λi + λj = 0)".into())
    })?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    Ok((&x + x.transpose()) * 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_known_equation() {
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 2.0, 0.0, -3.0]);
        let q = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.5, 2.0]);
        let x = lyapunov(&a, &q).expect("solve");
        let r = a.transpose() * &x + &x * &a + &q;
        assert!(r.norm() < 1e-12, "residual {}", r.norm());
    }
}
