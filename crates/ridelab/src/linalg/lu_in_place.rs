//! LU factorisation with partial pivoting in caller-owned storage, for the step loops
//! (the Rosenbrock method factorises W = I − hγJ every step): P A = L U by Gaussian
//! elimination with row interchanges (Golub & Van Loan, "Matrix Computations", 4th ed.,
//! Algorithm 3.4.1), overwriting A with L (unit diagonal, below) and U (on and above),
//! and the row permutation in `perm`. No allocation after [`LuInPlace::new`].

// Index loops read like the elimination's equations.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

/// An n × n factorisation held in place.
#[derive(Debug, Clone)]
pub struct LuInPlace {
    /// L and U of the last factorised matrix (column-major, as nalgebra stores it).
    pub lu: DMatrix<f64>,
    /// Row k of U came from row `perm[k]` of A.
    perm: Vec<usize>,
    ok: bool,
}

impl LuInPlace {
    /// Storage for n × n factorisations.
    pub fn new(n: usize) -> Self {
        LuInPlace {
            lu: DMatrix::zeros(n, n),
            perm: (0..n).collect(),
            ok: false,
        }
    }

    /// Factorises the matrix already written into `self.lu`. Returns false (and solves
    /// then refuse) when a pivot is exactly zero or not finite: the matrix is singular to
    /// working precision.
    pub fn factorise(&mut self) -> bool {
        let n = self.lu.nrows();
        for (k, p) in self.perm.iter_mut().enumerate() {
            *p = k;
        }
        self.ok = true;
        for k in 0..n {
            // Pivot: the largest |a_ik| at or below the diagonal.
            let mut p = k;
            let mut best = self.lu[(k, k)].abs();
            for i in k + 1..n {
                let v = self.lu[(i, k)].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if best == 0.0 || !best.is_finite() {
                self.ok = false;
                return false;
            }
            if p != k {
                self.lu.swap_rows(k, p);
                self.perm.swap(k, p);
            }
            let pivot = self.lu[(k, k)];
            for i in k + 1..n {
                self.lu[(i, k)] /= pivot;
            }
            for j in k + 1..n {
                let ukj = self.lu[(k, j)];
                if ukj != 0.0 {
                    for i in k + 1..n {
                        let lik = self.lu[(i, k)];
                        self.lu[(i, j)] -= lik * ukj;
                    }
                }
            }
        }
        true
    }

    /// Solves A x = b for the last factorised A, `b` in, x out, using `work` (length n) as
    /// scratch; false if the factorisation failed.
    pub fn solve_in_place(&self, b: &mut [f64], work: &mut [f64]) -> bool {
        if !self.ok {
            return false;
        }
        let n = self.lu.nrows();
        // P b, then L y = P b (unit lower), then U x = y.
        for k in 0..n {
            work[k] = b[self.perm[k]];
        }
        for i in 0..n {
            let mut s = work[i];
            for j in 0..i {
                s -= self.lu[(i, j)] * work[j];
            }
            work[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = work[i];
            for j in i + 1..n {
                s -= self.lu[(i, j)] * work[j];
            }
            work[i] = s / self.lu[(i, i)];
        }
        b.copy_from_slice(&work[..n]);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against nalgebra's LU on random matrices (with a zero leading entry, so pivoting
    /// is needed), and a singular matrix refused.
    #[test]
    fn solves_like_nalgebra_and_refuses_singular_matrices() {
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for n in [1usize, 2, 5, 14] {
            let mut a = DMatrix::from_fn(n, n, |_, _| next());
            if n > 1 {
                a[(0, 0)] = 0.0;
            }
            let b: Vec<f64> = (0..n).map(|_| next()).collect();
            let want = a
                .clone()
                .lu()
                .solve(&nalgebra::DVector::from_column_slice(&b));
            let mut lu = LuInPlace::new(n);
            lu.lu.copy_from(&a);
            assert!(lu.factorise());
            let mut x = b.clone();
            let mut work = vec![0.0; n];
            assert!(lu.solve_in_place(&mut x, &mut work));
            let want = want.expect("regular");
            for (g, w) in x.iter().zip(want.iter()) {
                assert!(
                    (g - w).abs() < 1e-10 * (1.0 + w.abs()),
                    "n = {n}: {g} vs {w}"
                );
            }
        }
        let mut lu = LuInPlace::new(2);
        lu.lu
            .copy_from(&DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]));
        assert!(!lu.factorise());
        assert!(!lu.solve_in_place(&mut [1.0, 1.0], &mut [0.0; 2]));
    }
}
