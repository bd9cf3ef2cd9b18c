//! LQG: the LQR gain on a steady-state Kalman estimate from noisy measured channels.

use super::signature::gather;
use super::{Controller, Measurement, Reads, Signature};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// u = −K x̂ with the estimator x̂̇ = A x̂ + B u + L (y − C x̂ − D u), integrated over each
/// sample by its exact zero-order-hold discretisation (u and y held), y the measured
/// channels plus Gaussian noise of the stated standard deviations (seeded ChaCha8, one
/// stream per run). L = P Cᵀ V⁻¹ from the filter Riccati equation (the dual CARE).
#[derive(Debug, Clone)]
pub struct Lqg {
    pub sample_time: f64,
    pub k: DMatrix<f64>,
    /// Discretised estimator: x̂⁺ = F x̂ + G [u; y].
    pub f: DMatrix<f64>,
    pub g: DMatrix<f64>,
    /// Feedthrough of the commands into the measured channels (y = C x + D u).
    pub d: DMatrix<f64>,
    pub measured: Vec<String>,
    pub noise_std: Vec<f64>,
    pub seed: u64,
    /// The design's state and command names (K's columns and rows), bound by name.
    pub states: Vec<String>,
    pub commands: Vec<String>,
    state_index: Vec<usize>,
    command_index: Vec<usize>,
    x: Vec<f64>,
    index: Vec<usize>,
    xhat: DVector<f64>,
    rng: ChaCha8Rng,
    u: Vec<f64>,
    /// Largest |x − x̂| seen (per state norm), reported.
    pub max_error: f64,
    /// Per-sample work space, sized once: [u; y], −K x̂, D Δu, G [u; y], F x̂.
    uy: DVector<f64>,
    u_new: DVector<f64>,
    du: DVector<f64>,
    shift: DVector<f64>,
    g_uy: DVector<f64>,
    f_x: DVector<f64>,
}

impl Lqg {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        sample_time: f64,
        k: DMatrix<f64>,
        f: DMatrix<f64>,
        g: DMatrix<f64>,
        d: DMatrix<f64>,
        measured: Vec<String>,
        noise_std: Vec<f64>,
        seed: u64,
        states: Vec<String>,
        commands: Vec<String>,
    ) -> Self {
        let n = f.nrows();
        let nu = k.nrows();
        let (n_uy, n_y) = (g.ncols(), d.nrows());
        Self {
            x: vec![0.0; states.len()],
            states,
            commands,
            state_index: Vec::new(),
            command_index: Vec::new(),
            sample_time,
            k,
            f,
            g,
            d,
            measured,
            noise_std,
            seed,
            index: Vec::new(),
            xhat: DVector::zeros(n),
            rng: ChaCha8Rng::seed_from_u64(seed),
            u: vec![0.0; nu],
            max_error: 0.0,
            uy: DVector::zeros(n_uy),
            u_new: DVector::zeros(nu),
            du: DVector::zeros(nu),
            shift: DVector::zeros(n_y),
            g_uy: DVector::zeros(n),
            f_x: DVector::zeros(n),
        }
    }

    /// The controller of an LQG design (a fresh estimate and noise stream).
    pub fn from_design(d: &crate::design::LqgDesign) -> Self {
        Self::new(
            d.sample_time,
            d.lqr.solution.k.clone(),
            d.f.clone(),
            d.g.clone(),
            d.d.clone(),
            d.measured.clone(),
            d.noise_std.clone(),
            d.noise_seed,
            d.lqr.states.clone(),
            d.lqr.inputs.clone(),
        )
    }

    fn normal(&mut self) -> f64 {
        let u = |r: &mut ChaCha8Rng| ((r.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let (a, b) = (u(&mut self.rng), u(&mut self.rng));
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

impl Controller for Lqg {
    fn name(&self) -> &str {
        "lqg"
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time)
    }
    fn reads(&self) -> Option<Reads> {
        // The true state enters only the estimation-error report (`max_error`).
        Some(Reads::new(self.index.clone(), self.state_index.clone()))
    }
    fn bind(&mut self, sig: &Signature) -> Result<()> {
        if self.k.shape() != (self.commands.len(), self.states.len()) {
            return Err(Error::invalid(
                "control",
                format!(
                    "the gain is {}×{}, its design names {} commands and {} states",
                    self.k.nrows(),
                    self.k.ncols(),
                    self.commands.len(),
                    self.states.len()
                ),
            ));
        }
        self.state_index = sig.states_named("lqg", &self.states)?;
        self.command_index = sig.commands_exactly("lqg", &self.commands)?;
        let channels = sig.channels;
        self.index = self
            .measured
            .iter()
            .map(|m| {
                channels.iter().position(|c| &c.name == m).ok_or_else(|| {
                    Error::invalid(
                        format!("design.lqg.measured.{m}"),
                        "unknown measured channel (see channels.json of a run for the names)",
                    )
                })
            })
            .collect::<Result<_>>()?;
        self.xhat.fill(0.0);
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
        self.u.iter_mut().for_each(|v| *v = 0.0);
        self.max_error = 0.0;
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        // Measurement at this sample, then the held command's control from the estimate;
        // the estimate then advances over the sample with u and y held.
        let ny = self.index.len();
        let nu = self.u.len();
        for k in 0..ny {
            let noise = self.noise_std[k] * self.normal();
            self.uy[nu + k] = m.channels[self.index[k]] + noise;
        }
        gather(m.state, &self.state_index, &mut self.x);
        let err = self
            .xhat
            .iter()
            .zip(&self.x)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        self.max_error = self.max_error.max(err);
        // u = −(K x̂), negated after the product as before (the same signed zeros).
        self.u_new.gemv(1.0, &self.k, &self.xhat, 0.0);
        self.u_new.neg_mut();
        // The channels were measured under the previous command; the estimator's model
        // holds the new one over the coming sample: shift y by D (u_new − u_old).
        for i in 0..nu {
            self.du[i] = self.u_new[i] - self.u[i];
        }
        self.shift.gemv(1.0, &self.d, &self.du, 0.0);
        for k in 0..ny {
            self.uy[nu + k] += self.shift[k];
        }
        for (i, &c) in self.command_index.iter().enumerate() {
            let u = self.u_new[i];
            commands[c] = u;
            self.u[i] = u;
            self.uy[i] = u;
        }
        // x̂⁺ = F x̂ + G [u; y], the two products summed as before.
        self.f_x.gemv(1.0, &self.f, &self.xhat, 0.0);
        self.g_uy.gemv(1.0, &self.g, &self.uy, 0.0);
        for i in 0..self.xhat.len() {
            self.xhat[i] = self.f_x[i] + self.g_uy[i];
        }
        Ok(())
    }
    fn report(&self) -> Vec<(String, f64)> {
        vec![("max_estimation_error".into(), self.max_error)]
    }
}
