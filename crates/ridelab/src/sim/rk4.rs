//! Classical fourth-order Runge–Kutta with a fixed step.

// Stage loops are written with indices to mirror the Butcher tableau term by term.
#![allow(clippy::needless_range_loop)]

use super::dense::{Dense, StepEnds};
use super::stepper::{Attempt, Stepper};
use super::{Plant, SolverStats};

/// Classical RK4 (Kutta 1901): x₁ = x₀ + h/6 (k₁ + 2k₂ + 2k₃ + k₄). Global error O(h⁴) on
/// smooth pieces. Each segment between breakpoints / controller samples is divided into
/// equal steps no longer than `step` (s), so steps land on every segment end. Dense
/// output is cubic Hermite from the end states and derivatives (f at the step end is the
/// next step's k₁, so it costs nothing extra inside a segment).
pub struct Rk4 {
    step: f64,
    n: usize,
    ends: StepEnds,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    /// `step` is the largest step in s (validated by the caller: finite, > 0).
    pub fn new(step: f64, n_states: usize) -> Self {
        let z = vec![0.0; n_states];
        Self {
            step,
            n: n_states,
            ends: StepEnds::new(n_states),
            k2: z.clone(),
            k3: z.clone(),
            k4: z.clone(),
            tmp: z,
        }
    }
}

impl Stepper for Rk4 {
    fn start(&mut self, plant: &dyn Plant, t: f64, x: &[f64], u: &[f64], stats: &mut SolverStats) {
        self.ends.t0 = t;
        self.ends.x0.copy_from_slice(x);
        plant.rhs(t, x, u, &mut self.ends.f0);
        stats.rhs_evals += 1;
    }

    fn propose(
        &mut self,
        _plant: &dyn Plant,
        t: f64,
        _x: &[f64],
        _u: &[f64],
        t_end: f64,
        _stats: &mut SolverStats,
    ) -> f64 {
        let span = t_end - t;
        let n = (span / self.step - 1e-9).ceil().max(1.0);
        span / n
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
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.ends.f0[i];
        }
        plant.rhs(t + 0.5 * h, &self.tmp, u, &mut self.k2);
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k2[i];
        }
        plant.rhs(t + 0.5 * h, &self.tmp, u, &mut self.k3);
        for i in 0..n {
            self.tmp[i] = x[i] + h * self.k3[i];
        }
        plant.rhs(t + h, &self.tmp, u, &mut self.k4);
        for i in 0..n {
            self.ends.x1[i] = x[i]
                + h / 6.0 * (self.ends.f0[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        self.ends.t0 = t;
        self.ends.t1 = t + h;
        self.ends.x0.copy_from_slice(x);
        plant.rhs(self.ends.t1, &self.ends.x1, u, &mut self.ends.f1);
        stats.rhs_evals += 4;
        Attempt { accepted: true }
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
        false
    }
}
