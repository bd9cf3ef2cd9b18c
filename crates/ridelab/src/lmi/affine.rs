//! Affine matrix expressions in decision variables: the bookkeeping that turns LMIs
//! written like the maths (A X + B M + (·)ᵀ) into the sparse data of an SDP.

use nalgebra::DMatrix;

/// Σ_k coeff_k · v_k + constant, over decision variables v (sorted by index, no repeats).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinExpr {
    pub terms: Vec<(usize, f64)>,
    pub constant: f64,
}

impl LinExpr {
    pub fn var(k: usize) -> Self {
        LinExpr {
            terms: vec![(k, 1.0)],
            constant: 0.0,
        }
    }
    pub fn constant(c: f64) -> Self {
        LinExpr {
            terms: Vec::new(),
            constant: c,
        }
    }
    /// self + s · other, merging terms (both sorted).
    pub fn add_scaled(&self, other: &LinExpr, s: f64) -> LinExpr {
        if s == 0.0 {
            return self.clone();
        }
        let (a, b) = (&self.terms, &other.terms);
        let mut terms = Vec::with_capacity(a.len() + b.len());
        let (mut i, mut j) = (0, 0);
        while i < a.len() || j < b.len() {
            if j == b.len() || (i < a.len() && a[i].0 < b[j].0) {
                terms.push(a[i]);
                i += 1;
            } else if i == a.len() || b[j].0 < a[i].0 {
                terms.push((b[j].0, s * b[j].1));
                j += 1;
            } else {
                let v = a[i].1 + s * b[j].1;
                if v != 0.0 {
                    terms.push((a[i].0, v));
                }
                i += 1;
                j += 1;
            }
        }
        LinExpr {
            terms,
            constant: self.constant + s * other.constant,
        }
    }
    /// Value at the decision vector `v`.
    pub fn eval(&self, v: &[f64]) -> f64 {
        self.constant + self.terms.iter().map(|&(k, c)| c * v[k]).sum::<f64>()
    }
}

/// A matrix of [`LinExpr`], row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct MatExpr {
    pub rows: usize,
    pub cols: usize,
    pub entries: Vec<LinExpr>,
}

impl MatExpr {
    pub fn zeros(rows: usize, cols: usize) -> Self {
        MatExpr {
            rows,
            cols,
            entries: vec![LinExpr::default(); rows * cols],
        }
    }
    pub fn from_const(m: &DMatrix<f64>) -> Self {
        let mut e = Self::zeros(m.nrows(), m.ncols());
        for r in 0..m.nrows() {
            for c in 0..m.ncols() {
                e.entries[r * m.ncols() + c] = LinExpr::constant(m[(r, c)]);
            }
        }
        e
    }
    pub fn at(&self, r: usize, c: usize) -> &LinExpr {
        &self.entries[r * self.cols + c]
    }
    fn at_mut(&mut self, r: usize, c: usize) -> &mut LinExpr {
        &mut self.entries[r * self.cols + c]
    }
    pub fn transpose(&self) -> Self {
        let mut t = Self::zeros(self.cols, self.rows);
        for r in 0..self.rows {
            for c in 0..self.cols {
                *t.at_mut(c, r) = self.at(r, c).clone();
            }
        }
        t
    }
    /// self + s · other (same shape).
    pub fn add_scaled(&self, other: &MatExpr, s: f64) -> Self {
        debug_assert_eq!((self.rows, self.cols), (other.rows, other.cols));
        MatExpr {
            rows: self.rows,
            cols: self.cols,
            entries: self
                .entries
                .iter()
                .zip(&other.entries)
                .map(|(a, b)| a.add_scaled(b, s))
                .collect(),
        }
    }
    pub fn add(&self, other: &MatExpr) -> Self {
        self.add_scaled(other, 1.0)
    }
    /// He(self) = self + selfᵀ (square).
    pub fn he(&self) -> Self {
        self.add(&self.transpose())
    }
    /// Constant matrix times expression: (K · self).
    pub fn left_mul(k: &DMatrix<f64>, m: &MatExpr) -> Self {
        debug_assert_eq!(k.ncols(), m.rows);
        let mut out = Self::zeros(k.nrows(), m.cols);
        for r in 0..k.nrows() {
            for c in 0..m.cols {
                let mut acc = LinExpr::default();
                for j in 0..k.ncols() {
                    let s = k[(r, j)];
                    if s != 0.0 {
                        acc = acc.add_scaled(m.at(j, c), s);
                    }
                }
                *out.at_mut(r, c) = acc;
            }
        }
        out
    }
    /// Expression times constant matrix: (self · K).
    pub fn right_mul(m: &MatExpr, k: &DMatrix<f64>) -> Self {
        Self::left_mul(&k.transpose(), &m.transpose()).transpose()
    }
    /// A block matrix; `None` blocks are zero. Block rows must agree in height, block
    /// columns in width (`heights`, `widths`).
    pub fn blocks(heights: &[usize], widths: &[usize], parts: &[Vec<Option<&MatExpr>>]) -> Self {
        let (rows, cols) = (heights.iter().sum(), widths.iter().sum());
        let mut out = Self::zeros(rows, cols);
        let mut r0 = 0;
        for (bi, &h) in heights.iter().enumerate() {
            let mut c0 = 0;
            for (bj, &w) in widths.iter().enumerate() {
                if let Some(m) = parts[bi][bj] {
                    debug_assert_eq!((m.rows, m.cols), (h, w));
                    for r in 0..h {
                        for c in 0..w {
                            *out.at_mut(r0 + r, c0 + c) = m.at(r, c).clone();
                        }
                    }
                }
                c0 += w;
            }
            r0 += h;
        }
        out
    }
    /// Value at the decision vector `v`.
    pub fn eval(&self, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_fn(self.rows, self.cols, |r, c| self.at(r, c).eval(v))
    }
}

/// A symmetric n×n matrix variable occupying n(n+1)/2 decision variables from `offset`
/// (upper triangle by columns).
pub fn sym_var(n: usize, offset: usize) -> MatExpr {
    let mut m = MatExpr::zeros(n, n);
    let mut k = offset;
    for c in 0..n {
        for r in 0..=c {
            m.entries[r * n + c] = LinExpr::var(k);
            m.entries[c * n + r] = LinExpr::var(k);
            k += 1;
        }
    }
    m
}

/// A full rows×cols matrix variable occupying rows·cols decision variables from `offset`
/// (row-major).
pub fn full_var(rows: usize, cols: usize, offset: usize) -> MatExpr {
    MatExpr {
        rows,
        cols,
        entries: (0..rows * cols).map(|k| LinExpr::var(offset + k)).collect(),
    }
}

/// s · I (n×n) as an expression in the variable `k`, or a constant when `k` is `None`.
pub fn scaled_identity(n: usize, k: Option<usize>, s: f64) -> MatExpr {
    let mut m = MatExpr::zeros(n, n);
    for i in 0..n {
        m.entries[i * n + i] = match k {
            Some(k) => LinExpr {
                terms: vec![(k, s)],
                constant: 0.0,
            },
            None => LinExpr::constant(s),
        };
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_and_transpose_evaluate_like_matrices() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, -3.0, 0.5]);
        let x = sym_var(2, 0); // vars 0 (x00), 1 (x01), 2 (x11)
        let v = [2.0, -1.0, 4.0];
        let xv = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 4.0]);
        let he = MatExpr::left_mul(&a, &x).he();
        let want = &a * &xv + (&a * &xv).transpose();
        assert!((he.eval(&v) - want).abs().max() < 1e-14);
        let xa = MatExpr::right_mul(&x, &a);
        assert!((xa.eval(&v) - &xv * &a).abs().max() < 1e-14);
        let m = full_var(1, 2, 3);
        let blk = MatExpr::blocks(
            &[2, 1],
            &[2, 1],
            &[vec![Some(&he), None], vec![Some(&m), None]],
        );
        let b = blk.eval(&[2.0, -1.0, 4.0, 7.0, 8.0]);
        assert_eq!((b[(2, 0)], b[(2, 1)], b[(0, 2)]), (7.0, 8.0, 0.0));
    }
}
