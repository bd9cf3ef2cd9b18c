//! The MPC's quadratic programme, solved by projected Newton.
//!
//! The condensed MPC problem (control/mpc.rs) over the stacked inputs U ∈ ℝⁿ is
//!
//! min ½ UᵀHU + gᵀU + ρ Σ_r s_r²  s.t.  |a_rᵀU + c_r| ≤ t + s_r, s_r ≥ 0,  l ≤ U ≤ u,
//!
//! with H positive definite, a_r the soft (travel) rows, t their limit and ρ the slack
//! weight. For a fixed U the best slack is s_r = max(0, |a_rᵀU + c_r| − t), so the
//! slacks are eliminated exactly and the problem becomes the box-constrained minimisation
//! of the convex, continuously differentiable, piecewise-quadratic
//!
//! f(U) = ½ UᵀHU + gᵀU + ρ Σ_r max(0, |a_rᵀU + c_r| − t)².
//!
//! It is solved by the projected Newton method of D. P. Bertsekas, "Projected Newton
//! methods for optimization problems with simple constraints", SIAM J. Control Optim.
//! 20(2), 1982: at U, with gradient ∇f and the rows currently beyond their limit V,
//!
//! - the ε-active set A holds the inputs at a bound whose gradient pushes outward
//!   (U_i ≤ l_i + ε and ∂_i f > 0, or U_i ≥ u_i − ε and ∂_i f < 0), ε = min(ε₀, residual);
//! - on the free set F the step is Newton's, M_FF d_F = −∇_F f with
//!   M = H + 2ρ Σ_{r∈V} a_r a_rᵀ (Cholesky); on A a scaled gradient step d_i = −∂_i f/M_ii;
//! - the step is taken along the projection arc U(α) = P(U + α d), α = 1, ½, ¼ …, until
//!   Armijo's condition f(U) − f(U(α)) ≥ σ(−α ∇_Fᵀd_F + ∇_Aᵀ(U − U(α))_A) holds.
//!
//! It stops when the scaled projected-gradient residual max_i |U_i − P(U_i − ∂_i f/M_ii)|
//! (in the units of U, N for the MPC) is at most the tolerance. Once the box's and the
//! rows' active sets are those of the optimum, f is quadratic there and one full Newton
//! step lands on the optimum, so the method ends in a few iterations; warm-started from
//! the previous sample's shifted solution it usually needs one to three. The tests check
//! it against Clarabel's interior-point solution of the slack form.

// Index loops over the dense matrices read like the equations above.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

/// Armijo's sufficient-decrease fraction σ.
const ARMIJO: f64 = 1e-4;
/// Halvings of the step before the line search gives up.
const MAX_HALVINGS: u32 = 50;

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpOutcome {
    /// Newton iterations taken.
    pub iterations: u32,
    /// Whether the residual reached the tolerance.
    pub converged: bool,
    /// The scaled projected-gradient residual at the returned point (units of U).
    pub residual: f64,
    /// The largest slack max_r max(0, |a_rᵀU + c_r| − t) at the returned point.
    pub max_slack: f64,
}

/// The fixed data of the QP (H, the soft rows a_r, t, ρ, the box) and its work space;
/// g and c change from solve to solve.
#[derive(Debug, Clone)]
pub struct PenaltyQp {
    h: DMatrix<f64>,
    /// The soft rows a_rᵀ, one per row (m × n).
    rows: DMatrix<f64>,
    limit: f64,
    rho: f64,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Residual tolerance (units of U) and iteration limit.
    pub tolerance: f64,
    pub max_iterations: u32,
    // Work space, sized once.
    grad: Vec<f64>,
    y: Vec<f64>,
    y_trial: Vec<f64>,
    step: Vec<f64>,
    trial: Vec<f64>,
    diag: Vec<f64>,
    free: Vec<usize>,
    active: Vec<bool>,
    chol: Vec<f64>,
    rhs: Vec<f64>,
    /// The Cholesky factor of H (row-major lower triangle), `None` if H is not
    /// positive definite (then every iteration factorises, and fails, afresh).
    h_factor: Option<Vec<f64>>,
}

impl PenaltyQp {
    /// The QP with Hessian `h` (n × n, symmetric positive definite), soft rows `rows`
    /// (m × n) limited to |·| ≤ `limit` with slack weight `rho`, and the box
    /// `lower` ≤ U ≤ `upper`.
    pub fn new(
        h: DMatrix<f64>,
        rows: DMatrix<f64>,
        limit: f64,
        rho: f64,
        lower: Vec<f64>,
        upper: Vec<f64>,
        tolerance: f64,
    ) -> Self {
        let n = h.nrows();
        let m = rows.nrows();
        let mut factor: Vec<f64> = (0..n * n).map(|k| h[(k / n, k % n)]).collect();
        let h_factor = cholesky_in_place(&mut factor, n).then_some(factor);
        PenaltyQp {
            h_factor,
            h,
            rows,
            limit,
            rho,
            lower,
            upper,
            tolerance,
            max_iterations: 100,
            grad: vec![0.0; n],
            y: vec![0.0; m],
            y_trial: vec![0.0; m],
            step: vec![0.0; n],
            trial: vec![0.0; n],
            diag: vec![0.0; n],
            free: Vec::with_capacity(n),
            active: vec![false; n],
            chol: vec![0.0; n * n],
            rhs: vec![0.0; n],
        }
    }

    /// Number of variables n.
    pub fn dim(&self) -> usize {
        self.h.nrows()
    }

    /// The quadratic part ½ UᵀHU + gᵀU of f (no soft rows), for checks of the set-up.
    pub fn quadratic(&self, g: &[f64], u: &[f64]) -> f64 {
        let n = self.dim();
        (0..n)
            .map(|j| u[j] * (0.5 * (0..n).map(|i| self.h[(i, j)] * u[i]).sum::<f64>() + g[j]))
            .sum()
    }

    /// f(U) for linear term `g` and row offsets `c`; fills `y` with a_rᵀU + c_r.
    fn objective(&mut self, u: &[f64], g: &[f64], c: &[f64], which: Which) -> f64 {
        let n = self.dim();
        let mut quad = 0.0;
        for j in 0..n {
            let hu: f64 = (0..n).map(|i| self.h[(i, j)] * u[i]).sum();
            quad += u[j] * (0.5 * hu + g[j]);
        }
        let y = match which {
            Which::Current => &mut self.y,
            Which::Trial => &mut self.y_trial,
        };
        let mut pen = 0.0;
        for (r, yr) in y.iter_mut().enumerate() {
            *yr = c[r] + (0..n).map(|j| self.rows[(r, j)] * u[j]).sum::<f64>();
            let e = (yr.abs() - self.limit).max(0.0);
            pen += e * e;
        }
        quad + self.rho * pen
    }

    /// Minimises f from the start `u` (clamped into the box), overwriting it with the
    /// solution; `g` (length n) and `c` (length m) are this solve's linear term and row
    /// offsets.
    pub fn solve(&mut self, g: &[f64], c: &[f64], u: &mut [f64]) -> QpOutcome {
        let n = self.dim();
        let m = self.rows.nrows();
        // A non-finite linear term or offset (a NaN state) has no solution: say so rather
        // than let NaN slip through the max-folds below as "converged".
        if g.iter().chain(c).any(|v| !v.is_finite()) {
            return QpOutcome {
                iterations: 0,
                converged: false,
                residual: f64::NAN,
                max_slack: f64::NAN,
            };
        }
        for i in 0..n {
            u[i] = u[i].clamp(self.lower[i], self.upper[i]);
        }
        let mut f = self.objective(u, g, c, Which::Current);
        let mut outcome = QpOutcome {
            iterations: 0,
            converged: false,
            residual: f64::INFINITY,
            max_slack: 0.0,
        };
        loop {
            // Gradient H U + g + 2ρ Σ e_r a_r, e_r the signed excess; diagonal of M.
            for i in 0..n {
                self.grad[i] = g[i] + (0..n).map(|j| self.h[(i, j)] * u[j]).sum::<f64>();
                self.diag[i] = self.h[(i, i)];
            }
            for r in 0..m {
                let yr = self.y[r];
                let e = (yr.abs() - self.limit).max(0.0);
                if e > 0.0 {
                    let e = e.copysign(yr);
                    for i in 0..n {
                        let a = self.rows[(r, i)];
                        self.grad[i] += 2.0 * self.rho * e * a;
                        self.diag[i] += 2.0 * self.rho * a * a;
                    }
                }
            }
            let mut residual: f64 = 0.0;
            for i in 0..n {
                let p = (u[i] - self.grad[i] / self.diag[i]).clamp(self.lower[i], self.upper[i]);
                let d = (u[i] - p).abs();
                // NaN propagates (f64::max would drop it).
                if d.is_nan() || d > residual {
                    residual = d;
                }
            }
            outcome.residual = residual;
            if residual <= self.tolerance {
                // (A NaN residual fails this test and is not converged.)
                outcome.converged = true;
                break;
            }
            if outcome.iterations >= self.max_iterations {
                break;
            }
            outcome.iterations += 1;
            // ε-active set and free set.
            let eps = residual.min(self.tolerance * 1e3);
            self.free.clear();
            for i in 0..n {
                let at_lower = u[i] <= self.lower[i] + eps && self.grad[i] > 0.0;
                let at_upper = u[i] >= self.upper[i] - eps && self.grad[i] < 0.0;
                self.active[i] = at_lower || at_upper;
                if !self.active[i] {
                    self.free.push(i);
                }
            }
            // M_FF = H_FF + 2ρ Σ_{r∈V} a_rF a_rFᵀ, factorised in place; with every input
            // free and no row beyond its limit (the common case) M = H, whose factor is
            // kept from the set-up.
            let nf = self.free.len();
            let violated = self.y.iter().any(|y| y.abs() > self.limit);
            for (p, &i) in self.free.iter().enumerate() {
                self.rhs[p] = -self.grad[i];
            }
            if nf == n && !violated && self.h_factor.is_some() {
                if let Some(l) = &self.h_factor {
                    cholesky_solve(l, n, &mut self.rhs[..n]);
                }
            } else {
                for (p, &i) in self.free.iter().enumerate() {
                    for (q, &j) in self.free.iter().enumerate().take(p + 1) {
                        self.chol[p * nf + q] = self.h[(i, j)];
                    }
                }
                for r in 0..m {
                    if self.y[r].abs() > self.limit {
                        for (p, &i) in self.free.iter().enumerate() {
                            let ai = 2.0 * self.rho * self.rows[(r, i)];
                            if ai == 0.0 {
                                continue;
                            }
                            for (q, &j) in self.free.iter().enumerate().take(p + 1) {
                                self.chol[p * nf + q] += ai * self.rows[(r, j)];
                            }
                        }
                    }
                }
                if !cholesky_in_place(&mut self.chol[..nf * nf], nf) {
                    break;
                }
                cholesky_solve(&self.chol[..nf * nf], nf, &mut self.rhs[..nf]);
            }
            for i in 0..n {
                self.step[i] = if self.active[i] {
                    -self.grad[i] / self.diag[i]
                } else {
                    0.0
                };
            }
            for (p, &i) in self.free.iter().enumerate() {
                self.step[i] = self.rhs[p];
            }
            let newton_decrease: f64 = self
                .free
                .iter()
                .map(|&i| -self.grad[i] * self.step[i])
                .sum();
            // Armijo along the projection arc.
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..MAX_HALVINGS {
                for i in 0..n {
                    self.trial[i] =
                        (u[i] + alpha * self.step[i]).clamp(self.lower[i], self.upper[i]);
                }
                let trial = std::mem::take(&mut self.trial);
                let ft = self.objective(&trial, g, c, Which::Trial);
                self.trial = trial;
                let projected: f64 = (0..n)
                    .filter(|&i| self.active[i])
                    .map(|i| self.grad[i] * (u[i] - self.trial[i]))
                    .sum();
                if f - ft >= ARMIJO * (alpha * newton_decrease + projected) {
                    accepted = true;
                    f = ft;
                    u.copy_from_slice(&self.trial);
                    std::mem::swap(&mut self.y, &mut self.y_trial);
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                // No decrease found along the arc (the model and f disagree at rounding
                // level or worse): stop with the best point so far, not converged, so
                // the caller counts it.
                break;
            }
        }
        outcome.max_slack = self
            .y
            .iter()
            .map(|y| (y.abs() - self.limit).max(0.0))
            .fold(0.0, f64::max);
        outcome
    }
}

/// Which row buffer [`PenaltyQp::objective`] fills.
#[derive(Clone, Copy)]
enum Which {
    Current,
    Trial,
}

/// Cholesky factorisation L Lᵀ of the symmetric matrix whose lower triangle is in
/// `a` (row-major, k × k), overwriting that triangle with L; false if not positive
/// definite.
fn cholesky_in_place(a: &mut [f64], k: usize) -> bool {
    for j in 0..k {
        let mut d = a[j * k + j];
        for p in 0..j {
            d -= a[j * k + p] * a[j * k + p];
        }
        // Not positive (or NaN): not positive definite.
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[j * k + j] = d;
        for i in j + 1..k {
            let mut s = a[i * k + j];
            for p in 0..j {
                s -= a[i * k + p] * a[j * k + p];
            }
            a[i * k + j] = s / d;
        }
    }
    true
}

/// Solves L Lᵀ x = b in place with the factor of [`cholesky_in_place`].
fn cholesky_solve(l: &[f64], k: usize, b: &mut [f64]) {
    for i in 0..k {
        let mut s = b[i];
        for p in 0..i {
            s -= l[i * k + p] * b[p];
        }
        b[i] = s / l[i * k + i];
    }
    for i in (0..k).rev() {
        let mut s = b[i];
        for p in i + 1..k {
            s -= l[p * k + i] * b[p];
        }
        b[i] = s / l[i * k + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    };
    use rand_chacha::ChaCha8Rng;
    use rand_core::{Rng, SeedableRng};

    fn uniform(rng: &mut ChaCha8Rng) -> f64 {
        (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    fn csc(m: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
        let (rows, cols) = m.shape();
        let mut colptr = vec![0];
        let (mut ri, mut v) = (Vec::new(), Vec::new());
        for j in 0..cols {
            for i in 0..rows {
                if (upper && i > j) || m[(i, j)] == 0.0 {
                    continue;
                }
                ri.push(i);
                v.push(m[(i, j)]);
            }
            colptr.push(ri.len());
        }
        CscMatrix::new(rows, cols, colptr, ri, v)
    }

    /// The slack form solved by Clarabel: z = [U, s], ½zᵀPz + qᵀz, P = diag(H, 2ρ I).
    fn clarabel_solution(
        h: &DMatrix<f64>,
        g: &[f64],
        rows: &DMatrix<f64>,
        c: &[f64],
        t: f64,
        rho: f64,
        bound: f64,
    ) -> Vec<f64> {
        let (n, m) = (h.nrows(), rows.nrows());
        let nz = n + m;
        let mut p = DMatrix::zeros(nz, nz);
        p.view_mut((0, 0), (n, n)).copy_from(h);
        for r in 0..m {
            p[(n + r, n + r)] = 2.0 * rho;
        }
        let mut q = g.to_vec();
        q.extend(std::iter::repeat_n(0.0, m));
        let mc = 2 * n + 3 * m;
        let mut a = DMatrix::zeros(mc, nz);
        let mut b = vec![0.0; mc];
        let mut k = 0;
        for i in 0..n {
            a[(k, i)] = 1.0;
            b[k] = bound;
            a[(k + 1, i)] = -1.0;
            b[k + 1] = bound;
            k += 2;
        }
        for r in 0..m {
            for sign in [1.0, -1.0] {
                for j in 0..n {
                    a[(k, j)] = sign * rows[(r, j)];
                }
                a[(k, n + r)] = -1.0;
                b[k] = t - sign * c[r];
                k += 1;
            }
            a[(k, n + r)] = -1.0;
            k += 1;
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-12)
            .tol_gap_rel(1e-12)
            .tol_feas(1e-12)
            .build()
            .expect("settings");
        let mut s = DefaultSolver::new(
            &csc(&p, true),
            &q,
            &csc(&a, false),
            &b,
            &[NonnegativeConeT(mc)],
            settings,
        )
        .expect("setup");
        s.solve();
        assert!(matches!(
            s.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ));
        s.solution.x[..n].to_vec()
    }

    /// Random problems with active bounds and violated rows: the projected Newton
    /// solution equals Clarabel's of the slack form, from a cold and from a warm start.
    #[test]
    fn matches_clarabel_on_random_problems() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut checked_active = (0, 0);
        for case in 0..40 {
            let n = 4 + case % 9;
            let m = 2 + case % 7;
            let f = DMatrix::from_fn(n, n, |_, _| uniform(&mut rng));
            let h = &f * f.transpose() + DMatrix::identity(n, n) * 0.1;
            let rows = DMatrix::from_fn(m, n, |_, _| uniform(&mut rng));
            let g: Vec<f64> = (0..n).map(|_| 3.0 * uniform(&mut rng)).collect();
            let c: Vec<f64> = (0..m).map(|_| 2.0 * uniform(&mut rng)).collect();
            let (t, rho, bound) = (0.5, 10.0, 1.0);
            let want = clarabel_solution(&h, &g, &rows, &c, t, rho, bound);
            let mut qp = PenaltyQp::new(
                h.clone(),
                rows.clone(),
                t,
                rho,
                vec![-bound; n],
                vec![bound; n],
                1e-10,
            );
            for start in [vec![0.0; n], vec![0.9; n]] {
                let mut u = start;
                let out = qp.solve(&g, &c, &mut u);
                assert!(out.converged, "case {case}: {out:?}");
                for (a, b) in u.iter().zip(&want) {
                    assert!((a - b).abs() < 1e-6, "case {case}: {u:?} vs {want:?}");
                }
            }
            checked_active.0 += usize::from(want.iter().any(|u| u.abs() > bound - 1e-6));
            let y = &rows * nalgebra::DVector::from_column_slice(&want);
            checked_active.1 +=
                usize::from(y.iter().zip(&c).any(|(y, c)| (y + c).abs() > t + 1e-6));
        }
        // The cases exercise both the box and the soft rows.
        assert!(
            checked_active.0 >= 10 && checked_active.1 >= 10,
            "{checked_active:?}"
        );
    }

    /// A NaN in the linear term or the offsets (a NaN state) is not a converged solve.
    #[test]
    fn nan_input_is_not_converged() {
        let h = DMatrix::from_row_slice(2, 2, &[4.0, 1.0, 1.0, 3.0]);
        let rows = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let mut qp = PenaltyQp::new(h, rows, 1.0, 1.0, vec![-10.0; 2], vec![10.0; 2], 1e-12);
        let mut u = vec![0.0; 2];
        for (g, c) in [([f64::NAN, 1.0], [0.0]), ([1.0, 2.0], [f64::NAN])] {
            let out = qp.solve(&g, &c, &mut u);
            assert!(!out.converged && out.residual.is_nan(), "{out:?}");
        }
    }

    /// An unconstrained problem is solved by one Newton step.
    #[test]
    fn unconstrained_is_one_newton_step() {
        let h = DMatrix::from_row_slice(2, 2, &[4.0, 1.0, 1.0, 3.0]);
        let mut qp = PenaltyQp::new(
            h,
            DMatrix::zeros(0, 2),
            1.0,
            1.0,
            vec![-10.0; 2],
            vec![10.0; 2],
            1e-12,
        );
        let mut u = vec![0.0; 2];
        let out = qp.solve(&[1.0, 2.0], &[], &mut u);
        assert!(out.converged && out.iterations == 1, "{out:?}");
        // H u = −g: u = −H⁻¹ g = −[1, 7]/11.
        assert!((u[0] + 1.0 / 11.0).abs() < 1e-14 && (u[1] + 7.0 / 11.0).abs() < 1e-14);
    }
}
