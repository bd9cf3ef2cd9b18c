//! Linearly implicit Rosenbrock-W method ROS34PW2 for stiff problems (MR damper
//! hysteresis), with a finite-difference Jacobian that may be reused across steps.

// Stage loops are written with indices to mirror the method's tableau term by term, and
// the coefficients keep every digit the paper publishes.
#![allow(clippy::needless_range_loop, clippy::excessive_precision)]

use super::dense::{Dense, StepEnds};
use super::dopri5::Dopri5Settings;
use super::stepper::{Attempt, Stepper};
use super::{Plant, SolverStats};
use crate::linalg::LuInPlace;
use nalgebra::{DMatrix, DVector};

// ROS34PW2 of Rang & Angermann, "New Rosenbrock W-methods of order 3 for partial
// differential algebraic equations of index 1", BIT 45 (2005) 761–787: 4 stages, order 3
// with an embedded order-2 solution, L-stable and stiffly accurate, and a W-method (it
// keeps its order with an inexact Jacobian). Form (Hairer & Wanner, Solving ODEs II,
// §IV.7): (I − hγJ) k_i = h f(t + c_i h, y + Σ_{j<i} a_ij k_j) + γ_i h² ∂f/∂t
// + hJ Σ_{j<i} g_ij k_j, with γ_i = γ + Σ_{j<i} g_ij; y₁ = y + Σ b_i k_i.
const GAMMA: f64 = 4.358_665_215_084_59e-1;
const A: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [8.717_330_430_169_180_1e-1, 0.0, 0.0],
    [8.445_706_001_536_942_3e-1, -1.129_906_423_648_418_5e-1, 0.0],
    [0.0, 0.0, 1.0],
];
const G: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [-8.717_330_430_169_180_1e-1, 0.0, 0.0],
    [-9.033_805_701_304_408_2e-1, 5.418_067_238_809_532_6e-2, 0.0],
    [
        2.421_238_070_609_534_6e-1,
        -1.223_250_583_904_514_7,
        5.452_602_553_351_021_4e-1,
    ],
];
const B: [f64; 4] = [
    2.421_238_070_609_534_6e-1,
    -1.223_250_583_904_514_7,
    1.545_260_255_335_102,
    4.358_665_215_084_59e-1,
];
const B_HAT: [f64; 4] = [
    3.781_090_314_581_936_9e-1,
    -9.604_229_221_242_317_8e-2,
    0.5,
    2.179_332_607_542_295e-1,
];

/// Accepted steps between Jacobian refreshes (the W-method tolerates a stale one; a
/// rejected step refreshes it at once).
const JACOBIAN_AGE: u32 = 20;

/// ROS34PW2 with adaptive steps (error of the embedded order-2 solution, exponent 1/3,
/// safety 0.9, step ratio in [0.2, 5], no growth right after a rejection), a forward-
/// difference Jacobian (n + 1 RHS evaluations) refreshed every few steps, at each segment
/// start and after a rejection, and cubic Hermite dense output. Uses the same tolerances
/// and step cap as DOPRI5. Pays on stiff models (MR damper hysteresis: steps limited by
/// accuracy, not by the z-equation's ~10⁴ s⁻¹ eigenvalues); on non-stiff ones DOPRI5 is
/// cheaper per step.
pub struct Ros34pw2 {
    set: Dopri5Settings,
    n: usize,
    ends: StepEnds,
    h_next: f64,
    rejected: bool,
    age: u32,
    jac: DMatrix<f64>,
    ft: Vec<f64>,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    ftmp: Vec<f64>,
    /// W = I − hγJ and its factors, and the stage work vectors: no allocation per step.
    w: LuInPlace,
    gk: DVector<f64>,
    jgk: DVector<f64>,
    rhs: Vec<f64>,
    work: Vec<f64>,
}

impl Ros34pw2 {
    pub fn new(set: Dopri5Settings, n: usize) -> Self {
        let z = vec![0.0; n];
        Self {
            set,
            n,
            ends: StepEnds::new(n),
            h_next: 0.0,
            rejected: false,
            age: u32::MAX,
            jac: DMatrix::zeros(n, n),
            ft: z.clone(),
            k: std::array::from_fn(|_| z.clone()),
            tmp: z.clone(),
            w: LuInPlace::new(n),
            gk: DVector::zeros(n),
            jgk: DVector::zeros(n),
            rhs: z.clone(),
            work: z.clone(),
            ftmp: z,
        }
    }

    /// J = ∂f/∂x and ∂f/∂t by forward differences at (t, x), f(t, x) = f0.
    fn refresh_jacobian(
        &mut self,
        plant: &dyn Plant,
        t: f64,
        x: &[f64],
        u: &[f64],
        stats: &mut SolverStats,
    ) {
        let n = self.n;
        self.tmp.copy_from_slice(x);
        for j in 0..n {
            let d = 1e-8 * x[j].abs().max(1e-5);
            self.tmp[j] = x[j] + d;
            plant.rhs(t, &self.tmp, u, &mut self.ftmp);
            for i in 0..n {
                self.jac[(i, j)] = (self.ftmp[i] - self.ends.f0[i]) / d;
            }
            self.tmp[j] = x[j];
        }
        let dt = 1e-8 * t.abs().max(1e-3);
        plant.rhs(t + dt, x, u, &mut self.ftmp);
        for i in 0..n {
            self.ft[i] = (self.ftmp[i] - self.ends.f0[i]) / dt;
        }
        stats.rhs_evals += n as u64 + 1;
        self.age = 0;
    }
}

impl Stepper for Ros34pw2 {
    fn start(&mut self, plant: &dyn Plant, t: f64, x: &[f64], u: &[f64], stats: &mut SolverStats) {
        self.ends.t0 = t;
        self.ends.x0.copy_from_slice(x);
        plant.rhs(t, x, u, &mut self.ends.f0);
        stats.rhs_evals += 1;
        // A new segment (new command, breakpoint) changes f slightly; the W-method keeps
        // its order with the old Jacobian, which ages out or is refreshed on a rejection.
    }

    fn propose(
        &mut self,
        _plant: &dyn Plant,
        t: f64,
        x: &[f64],
        _u: &[f64],
        t_end: f64,
        _stats: &mut SolverStats,
    ) -> f64 {
        if self.h_next <= 0.0 {
            // Initial step from the scale of the solution's rate (Hairer's first guess).
            let mut d0 = 0.0;
            let mut d1 = 0.0;
            for i in 0..self.n {
                let sk = self.set.atol + self.set.rtol * x[i].abs();
                d0 += (x[i] / sk).powi(2);
                d1 += (self.ends.f0[i] / sk).powi(2);
            }
            let h = if d0 < 1e-10 || d1 < 1e-10 {
                1e-5
            } else {
                0.01 * (d0 / d1).sqrt()
            };
            self.h_next = h.min(self.set.max_step);
        }
        super::stepper::clip_to_segment(self.h_next.min(self.set.max_step), t_end - t)
    }

    fn attempt(
        &mut self,
        plant: &dyn Plant,
        t: f64,
        x: &[f64],
        u: &[f64],
        h: f64,
        stats: &mut SolverStats,
    ) -> Attempt {
        let n = self.n;
        if self.age >= JACOBIAN_AGE {
            self.refresh_jacobian(plant, t, x, u, stats);
        }
        // W = I − hγJ, factorised once for the four stages.
        let scale = -h * GAMMA;
        for j in 0..n {
            for i in 0..n {
                self.w.lu[(i, j)] = scale * self.jac[(i, j)];
            }
            self.w.lu[(j, j)] += 1.0;
        }
        let mut ok = self.w.factorise();
        for s in 0..4 {
            if !ok {
                break;
            }
            // Stage argument y + Σ a_sj k_j and its time.
            let mut c = 0.0;
            self.tmp.copy_from_slice(x);
            for j in 0..s {
                c += A[s][j];
                for i in 0..n {
                    self.tmp[i] += A[s][j] * self.k[j][i];
                }
            }
            if s == 0 {
                self.ftmp.copy_from_slice(&self.ends.f0);
            } else {
                plant.rhs(t + c * h, &self.tmp, u, &mut self.ftmp);
                stats.rhs_evals += 1;
            }
            // Right-hand side: h f + γ_s h² f_t + hJ Σ g_sj k_j.
            let mut gsum = GAMMA;
            self.gk.fill(0.0);
            for j in 0..s {
                gsum += G[s][j];
                for i in 0..n {
                    self.gk[i] += G[s][j] * self.k[j][i];
                }
            }
            self.jgk.gemv(1.0, &self.jac, &self.gk, 0.0);
            for i in 0..n {
                self.rhs[i] = h * self.ftmp[i] + gsum * h * h * self.ft[i] + h * self.jgk[i];
            }
            ok = self.w.solve_in_place(&mut self.rhs, &mut self.work);
            if ok {
                self.k[s].copy_from_slice(&self.rhs);
            }
        }
        let mut err = 0.0;
        if ok {
            for i in 0..n {
                let mut y = x[i];
                let mut e = 0.0;
                for s in 0..4 {
                    y += B[s] * self.k[s][i];
                    e += (B[s] - B_HAT[s]) * self.k[s][i];
                }
                self.ends.x1[i] = y;
                let sk = self.set.atol + self.set.rtol * x[i].abs().max(y.abs());
                err += (e / sk).powi(2);
            }
            err = (err / n.max(1) as f64).sqrt();
        }
        if ok && err.is_finite() && err <= 1.0 {
            let mut fac = (err.powf(1.0 / 3.0) / 0.9).clamp(0.2, 5.0);
            if self.rejected {
                fac = fac.max(1.0);
                self.rejected = false;
            }
            self.h_next = h / fac;
            self.ends.t0 = t;
            self.ends.t1 = t + h;
            self.ends.x0.copy_from_slice(x);
            plant.rhs(self.ends.t1, &self.ends.x1, u, &mut self.ends.f1);
            stats.rhs_evals += 1;
            self.age = self.age.saturating_add(1);
            Attempt { accepted: true }
        } else {
            let shrink = if ok && err.is_finite() {
                (err.powf(1.0 / 3.0) / 0.9).clamp(2.0, 10.0)
            } else {
                10.0
            };
            self.h_next = h / shrink;
            self.rejected = true;
            self.age = u32::MAX;
            Attempt { accepted: false }
        }
    }

    fn x1(&self) -> &[f64] {
        &self.ends.x1
    }

    fn dense(&self) -> &dyn Dense {
        &self.ends
    }

    fn commit(&mut self) {
        self.ends.advance();
    }

    fn adaptive(&self) -> bool {
        true
    }
}
