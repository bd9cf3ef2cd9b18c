//! CMA-ES with IPOP restarts, in ask-and-tell form over the unit cube [0, 1]ⁿ.
//!
//! The covariance matrix adaptation evolution strategy as N. Hansen, "The CMA Evolution
//! Strategy: A Tutorial", arXiv:1604.00772 (2016), gives it in its positive-weights form
//! (λ = 4 + ⌊3 ln n⌋, μ = ⌊λ/2⌋ positive log-linear weights, the learning rates c_σ, d_σ,
//! c_c, c₁, c_μ of its Table 1 for those weights, rank-one and rank-μ updates, cumulative
//! step-size adaptation with the h_σ stall; not the active CMA of negative weights), restarted with a doubled population when a run
//! converges or stalls (IPOP: A. Auger and N. Hansen, "A restart CMA evolution strategy
//! with increasing population size", CEC 2005). Samples outside the cube are mirrored
//! back into it (x → 2 − x above 1, −x below 0); the update uses the mirrored points,
//! the ones evaluated. Ranking is by Deb's rules ([`Fitness::cmp_single`]), so
//! constraints need no penalty weight.

use super::fitness::Fitness;
use super::Method;
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand_chacha::ChaCha8Rng;
use rand_core::Rng as _;

/// A standard normal draw (Box–Muller on two 53-bit uniforms in (0, 1)).
pub fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u = |r: &mut ChaCha8Rng| ((r.next_u64() >> 11) as f64 + 0.5) / 9_007_199_254_740_992.0;
    let (a, b) = (u(rng), u(rng));
    (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

/// A uniform draw in (0, 1).
pub fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) / 9_007_199_254_740_992.0
}

/// Folds x into [0, 1] by reflection at the faces.
pub fn mirror(x: f64) -> f64 {
    let y = x.rem_euclid(2.0);
    if y > 1.0 {
        2.0 - y
    } else {
        y
    }
}

/// Settings of [`CmaEs`].
#[derive(Debug, Clone)]
pub struct CmaEsSettings {
    /// First mean (unit cube); later restarts start from uniform random means.
    pub start: Vec<f64>,
    /// Initial step size in the unit cube (default 0.3: the optimum is within about
    /// three σ of any start).
    pub sigma0: f64,
    /// Population of the first run (0: 4 + ⌊3 ln n⌋).
    pub population: usize,
    /// Restarts after the first run (each doubles the population).
    pub restarts: usize,
    /// A run has converged when σ·max √Cᵢᵢ (the search's extent in the unit cube) is
    /// below this, or its best fitness has not changed by more than `tol_fun` times its
    /// magnitude (relative) in 10 + ⌈30 n / λ⌉ generations.
    pub tol_x: f64,
    pub tol_fun: f64,
}

/// The state of one CMA-ES run.
#[derive(Debug, Clone)]
struct Run {
    lambda: usize,
    mu: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    mean: DVector<f64>,
    sigma: f64,
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    generation: usize,
    history: Vec<f64>,
}

impl Run {
    fn new(n: usize, lambda: usize, mean: Vec<f64>, sigma: f64) -> Self {
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| (lambda as f64 / 2.0 + 0.5).ln() - (i as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        Self {
            lambda,
            mu,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n: nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf)),
            mean: DVector::from_vec(mean),
            sigma,
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            generation: 0,
            history: Vec::new(),
        }
    }
}

/// CMA-ES with IPOP restarts ([`Method`]).
#[derive(Debug, Clone)]
pub struct CmaEs {
    n: usize,
    settings: CmaEsSettings,
    rng: ChaCha8Rng,
    run: Run,
    restarts_done: usize,
    asked: Vec<DVector<f64>>,
    finished: Option<String>,
}

impl CmaEs {
    pub fn new(settings: CmaEsSettings, rng: ChaCha8Rng) -> Self {
        let n = settings.start.len();
        let lambda = if settings.population == 0 {
            4 + (3.0 * (n as f64).ln()).floor() as usize
        } else {
            settings.population.max(2)
        };
        let run = Run::new(n, lambda, settings.start.clone(), settings.sigma0);
        Self {
            n,
            settings,
            rng,
            run,
            restarts_done: 0,
            asked: Vec::new(),
            finished: None,
        }
    }

    /// Why the current run should stop, if it should.
    fn converged(&self) -> Option<&'static str> {
        let r = &self.run;
        let extent = r.sigma * (0..self.n).map(|i| r.c[(i, i)].sqrt()).fold(0.0, f64::max);
        if extent < self.settings.tol_x {
            return Some("the search's extent fell below tol_x");
        }
        let window = 10 + (30 * self.n).div_ceil(r.lambda);
        if r.history.len() > window {
            let last = &r.history[r.history.len() - window..];
            let (lo, hi) = last
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            if hi.is_finite() && hi - lo <= self.settings.tol_fun * lo.abs().max(1e-300) {
                return Some("the best fitness stopped changing (tol_fun)");
            }
        }
        let (dmin, dmax) =
            r.d.iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        if dmax / dmin.max(1e-300) > 1e7 || !r.sigma.is_finite() {
            return Some("the covariance matrix became ill-conditioned");
        }
        None
    }
}

impl Method for CmaEs {
    fn ask(&mut self) -> Vec<Vec<f64>> {
        if self.finished.is_some() {
            return Vec::new();
        }
        let r = &self.run;
        self.asked = (0..r.lambda)
            .map(|_| {
                let z = DVector::from_fn(self.n, |_, _| normal(&mut self.rng));
                let y = &r.b * r.d.component_mul(&z);
                (&r.mean + y * r.sigma).map(mirror)
            })
            .collect();
        self.asked
            .iter()
            .map(|x| x.iter().copied().collect())
            .collect()
    }

    fn tell(&mut self, fitness: &[Fitness]) {
        let n = self.n;
        let mut order: Vec<usize> = (0..fitness.len()).collect();
        order.sort_by(|&a, &b| fitness[a].cmp_single(&fitness[b]));
        let r = &mut self.run;
        let best = &fitness[order[0]];
        r.history.push(if best.feasible() {
            best.objectives[0]
        } else {
            f64::INFINITY
        });
        let old = r.mean.clone();
        let ys: Vec<DVector<f64>> = order[..r.mu]
            .iter()
            .map(|&k| (&self.asked[k] - &old) / r.sigma)
            .collect();
        let mut y_w = DVector::zeros(n);
        for (w, y) in r.weights.iter().zip(&ys) {
            y_w += y * *w;
        }
        r.mean = &old + &y_w * r.sigma;
        // C^{-1/2} = B D^{-1} Bᵀ.
        let inv_sqrt = &r.b * DMatrix::from_diagonal(&r.d.map(|v| 1.0 / v)) * r.b.transpose();
        r.p_sigma = &r.p_sigma * (1.0 - r.c_sigma)
            + inv_sqrt * &y_w * (r.c_sigma * (2.0 - r.c_sigma) * r.mu_eff).sqrt();
        r.generation += 1;
        let norm = r.p_sigma.norm();
        let h_sigma = norm / (1.0 - (1.0 - r.c_sigma).powi(2 * r.generation as i32)).sqrt()
            < (1.4 + 2.0 / (n as f64 + 1.0)) * r.chi_n;
        let h = if h_sigma { 1.0 } else { 0.0 };
        r.p_c = &r.p_c * (1.0 - r.c_c) + &y_w * (h * (r.c_c * (2.0 - r.c_c) * r.mu_eff).sqrt());
        let mut rank_mu = DMatrix::zeros(n, n);
        for (w, y) in r.weights.iter().zip(&ys) {
            rank_mu += y * y.transpose() * *w;
        }
        let delta = (1.0 - h) * r.c_c * (2.0 - r.c_c);
        r.c = &r.c * (1.0 - r.c_1 - r.c_mu)
            + (&r.p_c * r.p_c.transpose() + &r.c * delta) * r.c_1
            + rank_mu * r.c_mu;
        r.sigma *= ((r.c_sigma / r.d_sigma) * (norm / r.chi_n - 1.0)).exp();
        // Keep C symmetric against rounding, then B and D from its eigendecomposition.
        r.c = (&r.c + r.c.transpose()) * 0.5;
        let e = SymmetricEigen::new(r.c.clone());
        r.b = e.eigenvectors;
        r.d = e.eigenvalues.map(|v| v.max(1e-300).sqrt());
        if let Some(why) = self.converged() {
            if self.restarts_done >= self.settings.restarts {
                self.finished = Some(format!("{why}, after {} restart(s)", self.restarts_done));
            } else {
                self.restarts_done += 1;
                let mean: Vec<f64> = (0..n).map(|_| uniform(&mut self.rng)).collect();
                let lambda = self.run.lambda * 2;
                self.run = Run::new(n, lambda, mean, self.settings.sigma0);
            }
        }
    }

    fn finished(&self) -> Option<&str> {
        self.finished.as_deref()
    }

    fn describe(&self) -> String {
        format!(
            "CMA-ES, population {} in restart {}, σ = {:.3e}",
            self.run.lambda, self.restarts_done, self.run.sigma
        )
    }
}
