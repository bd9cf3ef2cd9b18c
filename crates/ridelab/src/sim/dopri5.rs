//! Adaptive Dormand–Prince 5(4) with dense output.

// Stage loops are written with indices to mirror the Butcher tableau term by term.
#![allow(clippy::needless_range_loop)]

use super::dense::Dense;
use super::stepper::{Attempt, Stepper};
use super::{Plant, SolverStats};

// Butcher tableau of Dormand & Prince (1980), as in Hairer, Nørsett & Wanner,
// "Solving ODEs I", §II.5, Table 5.2; dense-output weights from Hairer's DOPRI5 code
// (contd5), a continuous extension of order 4.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Tolerances and limits of [`Dopri5`]. Defaults: rtol 1e-6, atol 1e-9 (m, rad, m/s …:
/// every state shares one absolute tolerance, so keep states in SI), max_step 0.1 s.
/// Tighten rtol/atol for reference solutions. Every road feature with an edge is a
/// breakpoint the Runner lands on, so max_step is only a safety cap on long smooth
/// stretches; lower it if a model has fast dynamics that the road does not excite at
/// first (the error estimate cannot see what has not started yet).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Settings {
    pub rtol: f64,
    pub atol: f64,
    pub max_step: f64,
}

impl Default for Dopri5Settings {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            max_step: 0.1,
        }
    }
}

/// The PI step controller's stabilisation β and its error exponent 1/5 − 0.75 β
/// (Hairer's dopri5.f).
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - 0.75 * BETA;

/// Dormand–Prince 5(4), FSAL, with the error estimate taken over every state (including
/// internal element states such as hysteresis variables), Hairer's step-size controller
/// with PI stabilisation (β = 0.04, safety 0.9, step ratio in [0.2, 10], no growth right after a rejection) and Hairer's initial
/// step heuristic at every segment start.
pub struct Dopri5 {
    set: Dopri5Settings,
    n: usize,
    h_next: f64,
    fac_old: f64,
    /// The previous attempt was rejected: the next accepted step may not grow (Hairer).
    rejected: bool,
    fresh: bool,
    t0: f64,
    h: f64,
    x0: Vec<f64>,
    x1: Vec<f64>,
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    rcont: [Vec<f64>; 5],
}

impl Dopri5 {
    pub fn new(set: Dopri5Settings, n_states: usize) -> Self {
        let z = vec![0.0; n_states];
        Self {
            set,
            n: n_states,
            h_next: 0.0,
            fac_old: 1e-4,
            rejected: false,
            fresh: true,
            t0: 0.0,
            h: 0.0,
            x0: z.clone(),
            x1: z.clone(),
            k: std::array::from_fn(|_| z.clone()),
            tmp: z.clone(),
            rcont: std::array::from_fn(|_| z.clone()),
        }
    }

    fn scale(&self, a: f64, b: f64) -> f64 {
        self.set.atol + self.set.rtol * a.abs().max(b.abs())
    }

    /// Hairer's initial step-size heuristic (Solving ODEs I, §II.4).
    fn initial_step(
        &mut self,
        plant: &dyn Plant,
        t: f64,
        x: &[f64],
        u: &[f64],
        stats: &mut SolverStats,
    ) -> f64 {
        let n = self.n as f64;
        let mut d0 = 0.0;
        let mut d1 = 0.0;
        for i in 0..self.n {
            let sk = self.scale(x[i], x[i]);
            d0 += (x[i] / sk).powi(2);
            d1 += (self.k[0][i] / sk).powi(2);
        }
        let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
        let mut h0 = if d0 < 1e-10 || d1 < 1e-10 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(self.set.max_step);
        for i in 0..self.n {
            self.tmp[i] = x[i] + h0 * self.k[0][i];
        }
        plant.rhs(t + h0, &self.tmp, u, &mut self.k[1]);
        stats.rhs_evals += 1;
        let mut d2 = 0.0;
        for i in 0..self.n {
            let sk = self.scale(x[i], x[i]);
            d2 += ((self.k[1][i] - self.k[0][i]) / sk).powi(2);
        }
        let d2 = (d2 / n).sqrt() / h0;
        let dm = d1.max(d2);
        let h1 = if dm <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / dm).powf(0.2)
        };
        (100.0 * h0).min(h1).min(self.set.max_step)
    }
}

impl Stepper for Dopri5 {
    fn start(&mut self, plant: &dyn Plant, t: f64, x: &[f64], u: &[f64], stats: &mut SolverStats) {
        self.t0 = t;
        self.x0.copy_from_slice(x);
        plant.rhs(t, x, u, &mut self.k[0]);
        stats.rhs_evals += 1;
        self.fresh = true;
    }

    fn propose(
        &mut self,
        plant: &dyn Plant,
        t: f64,
        x: &[f64],
        u: &[f64],
        t_end: f64,
        stats: &mut SolverStats,
    ) -> f64 {
        // The state is continuous across segment ends (only derivatives jump there), so
        // the step-size controller's last proposal remains a good guess; the heuristic
        // is needed only before the very first step.
        if self.fresh && self.h_next <= 0.0 {
            self.h_next = self.initial_step(plant, t, x, u, stats);
        }
        self.fresh = false;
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
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let tmp = &mut self.tmp;
        for i in 0..n {
            tmp[i] = x[i] + h * A21 * k1[i];
        }
        plant.rhs(t + C2 * h, tmp, u, k2);
        for i in 0..n {
            tmp[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        plant.rhs(t + C3 * h, tmp, u, k3);
        for i in 0..n {
            tmp[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        plant.rhs(t + C4 * h, tmp, u, k4);
        for i in 0..n {
            tmp[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        plant.rhs(t + C5 * h, tmp, u, k5);
        for i in 0..n {
            tmp[i] =
                x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        plant.rhs(t + h, tmp, u, k6);
        for i in 0..n {
            self.x1[i] =
                x[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        plant.rhs(t + h, &self.x1, u, k7);
        stats.rhs_evals += 6;
        let mut err = 0.0;
        for i in 0..n {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sk = self.set.atol + self.set.rtol * x[i].abs().max(self.x1[i].abs());
            err += (e / sk).powi(2);
        }
        let err = (err / n.max(1) as f64).sqrt();
        // Hairer's PI controller (Hairer & Wanner, Solving ODEs II, §IV.2, and
        // dopri5.f): fac11 = err^(1/5 − 0.75 β) with β = 0.04, i.e. err^0.17. The plain
        // 1/5 of an I controller used here before grew the step too eagerly on rough
        // forcing: on the ISO 8608 class D roads 609 of 4 241 full-car steps and 781 of
        // 3 857 quarter-car steps were rejected, against 427 and 567 with 0.17 (and 1.4 %
        // and 2.4 % fewer right-hand sides).
        let fac11 = err.powf(EXPO1);
        if err <= 1.0 {
            let mut fac = (fac11 / self.fac_old.powf(BETA) / 0.9).clamp(0.1, 5.0);
            if self.rejected {
                fac = fac.max(1.0);
                self.rejected = false;
            }
            self.h_next = h / fac;
            self.fac_old = err.max(1e-4);
            self.t0 = t;
            self.h = h;
            self.x0.copy_from_slice(x);
            for i in 0..n {
                let y0 = x[i];
                let y1 = self.x1[i];
                let dy = y1 - y0;
                let bspl = h * k1[i] - dy;
                self.rcont[0][i] = y0;
                self.rcont[1][i] = dy;
                self.rcont[2][i] = bspl;
                self.rcont[3][i] = dy - h * k7[i] - bspl;
                self.rcont[4][i] = h
                    * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
            }
            Attempt { accepted: true }
        } else {
            let shrink = if err.is_finite() {
                (fac11 / 0.9).min(10.0)
            } else {
                10.0
            };
            self.h_next = h / shrink.max(1.0);
            self.rejected = true;
            Attempt { accepted: false }
        }
    }

    fn x1(&self) -> &[f64] {
        &self.x1
    }

    fn dense(&self) -> &dyn Dense {
        self
    }

    fn commit(&mut self) {
        let [k1, .., k7] = &mut self.k;
        std::mem::swap(k1, k7);
        self.x0.copy_from_slice(&self.x1);
        self.t0 += self.h;
    }

    fn adaptive(&self) -> bool {
        true
    }
}

impl Dense for Dopri5 {
    fn t0(&self) -> f64 {
        self.t0
    }
    fn t1(&self) -> f64 {
        self.t0 + self.h
    }
    fn eval(&self, t: f64, out: &mut [f64]) {
        let th = if self.h == 0.0 {
            1.0
        } else {
            (t - self.t0) / self.h
        };
        let th1 = 1.0 - th;
        let r = &self.rcont;
        for i in 0..out.len() {
            out[i] = r[0][i] + th * (r[1][i] + th1 * (r[2][i] + th * (r[3][i] + th1 * r[4][i])));
        }
    }
}
