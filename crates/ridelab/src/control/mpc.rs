//! Model predictive control as a QP per sample: the condensed problem over the inputs of
//! the horizon, with hard actuator limits and soft suspension-travel limits, solved by
//! projected Newton ([`super::mpc_qp`]) warm-started from the previous sample; optionally
//! with road preview (the road under each wheel over the horizon as a known disturbance).
//!
//! # The problem
//!
//! With the prediction model x_{k+1} = A_d x_k + B_d u_k + E_d w_k (zero-order hold at
//! T_s; w_k the road heights and rates under the wheels), the cost over the horizon N is
//!
//! J = Σ_{k=0}^{N−1} T_s (x_kᵀQx_k + 2x_kᵀN u_k + u_kᵀRu_k + 2x_kᵀS_x w_k + 2u_kᵀS_u w_k)
//!     + x_NᵀP x_N + ρ Σ_{k,t} s_{k,t}²,
//!
//! subject to |u_k| ≤ u_max per actuator and |C_t x_{k+1}| ≤ t_max + s_{k,t}, s ≥ 0 for
//! every travel row t. Q, N, R are the LQR's (the weighted outputs y = Cx + Du + D_w w);
//! S_x = Σ w_o c_oᵀ d_{w,o} and S_u = Σ w_o d_oᵀ d_{w,o} are the same outputs' coupling
//! to the road (the tyre force is k_t times the tyre's deflection, not the wheel's
//! height), and P is the continuous LQR's cost-to-go. Condensing X = Φx_0 + ΓU + ΨW gives
//! ½UᵀHU + (F x_0 + F_w W)ᵀU with H, F, F_w fixed, and travel rows a_rᵀU + (G x_0 +
//! G_w W)_r; only the linear terms change from sample to sample.
//!
//! Without preview W = 0: the road is an unmeasured disturbance, as in the LQR. With
//! preview, w_k is read from the road at t + (k + ½)T_s (the midpoint of the hold
//! interval) at each wheel's own position: the rear wheels read the same profile a
//! wheelbase later, exactly as the plant does.

use super::mpc_qp::PenaltyQp;
use super::signature::gather;
use super::{Controller, Measurement, Reads, Signature};
use crate::error::{Error, Result};
use crate::road::{Road, Side};
use nalgebra::{DMatrix, DVector};

/// The largest horizon accepted (samples): the condensed matrices grow as N² and each
/// solve as N³.
pub const MAX_HORIZON: usize = 400;

/// The largest number of predicted state values n_x·N: the condensed set-up holds dense
/// (n_x N)² matrices (32 MB at this size) and costs O((n_x N)² n_u N).
pub const MAX_PREDICTED_STATES: usize = 2000;

/// One column of w: the road height (m) or rate (m/s) under one wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadInput {
    /// Distance the wheel runs behind the front axle (m) and its track.
    pub lag: f64,
    pub side: Side,
    /// Rate (m/s) rather than height (m).
    pub rate: bool,
}

/// The prediction model and weights of an MPC (module documentation): discrete
/// x⁺ = A_d x + B_d u + E_d w (zero-order hold over the sample time T_s), stage weights
/// Q, N, R and the road couplings S_x, S_u, terminal cost P, travel rows y_t = C_t x with
/// |y_t| ≤ t_max + s, s ≥ 0 penalised by ρ_s Σ s², |u| ≤ u_max.
#[derive(Debug, Clone)]
pub struct MpcModel {
    pub ad: DMatrix<f64>,
    pub bd: DMatrix<f64>,
    /// Road input matrix, one column per [`RoadInput`].
    pub ed: DMatrix<f64>,
    pub q: DMatrix<f64>,
    pub r: DMatrix<f64>,
    pub n: DMatrix<f64>,
    /// Cost couplings of the states (nx × nw) and of the commands (nu × nw) to w.
    pub sx: DMatrix<f64>,
    pub su: DMatrix<f64>,
    pub p: DMatrix<f64>,
    /// One row per constrained travel output (of x).
    pub travel_rows: DMatrix<f64>,
    pub travel_max: f64,
    pub slack_weight: f64,
    pub u_max: f64,
    pub horizon: usize,
    pub sample_time: f64,
    /// What each column of `ed` reads from the road.
    pub road_inputs: Vec<RoadInput>,
    /// Whether the road ahead enters the prediction.
    pub preview: bool,
    /// The design's state names (the columns of A_d) and its commands, bound by name.
    pub states: Vec<String>,
    pub commands: Vec<String>,
}

pub use crate::linalg::c2d;

/// The condensed prediction: X = Φ x0 + Γ U + Ψ W over x_1 … x_N.
struct Prediction {
    phi: DMatrix<f64>,
    gamma: DMatrix<f64>,
    psi: DMatrix<f64>,
}

/// Φ, and the block lower-triangular Γ (from B_d) and Ψ (from E_d).
fn predict_matrices(m: &MpcModel) -> Prediction {
    let (nx, nu, nw, hn) = (m.ad.nrows(), m.bd.ncols(), m.ed.ncols(), m.horizon);
    let mut phi = DMatrix::<f64>::zeros(nx * hn, nx);
    let mut gamma = DMatrix::<f64>::zeros(nx * hn, nu * hn);
    let mut psi = DMatrix::<f64>::zeros(nx * hn, nw * hn);
    // A_d^j B_d and A_d^j E_d for j = 0 … N−1.
    let mut ab = m.bd.clone();
    let mut ae = m.ed.clone();
    let mut apow = DMatrix::<f64>::identity(nx, nx);
    for j in 0..hn {
        apow = &m.ad * &apow;
        phi.view_mut((j * nx, 0), (nx, nx)).copy_from(&apow);
        for k in j..hn {
            // x_{k+1} gets A_d^{k−i} B_d u_i: block (k, k − j) is A_d^j B_d.
            gamma
                .view_mut((k * nx, (k - j) * nu), (nx, nu))
                .copy_from(&ab);
            psi.view_mut((k * nx, (k - j) * nw), (nx, nw))
                .copy_from(&ae);
        }
        ab = &m.ad * ab;
        ae = &m.ad * ae;
    }
    Prediction { phi, gamma, psi }
}

/// MPC controller: the condensed QP over U = [u_0 … u_{N−1}] (module documentation).
pub struct Mpc {
    model: MpcModel,
    pred: Prediction,
    /// Linear term F x0 + F_w W and row offsets G x0 + G_w W.
    f: DMatrix<f64>,
    fw: DMatrix<f64>,
    g: DMatrix<f64>,
    gw: DMatrix<f64>,
    qp: PenaltyQp,
    road: Option<Road>,
    pub solves: u64,
    pub failures: u64,
    pub max_slack: f64,
    pub solve_time_total: f64,
    pub solve_time_max: f64,
    pub iterations_total: u64,
    /// The plant's index of each design state and of each command, by name.
    state_index: Vec<usize>,
    command_index: Vec<usize>,
    /// The design's states gathered from the plant, and as a vector.
    gathered: Vec<f64>,
    x: DVector<f64>,
    w: DVector<f64>,
    lin: DVector<f64>,
    offsets: DVector<f64>,
    /// The solution, kept as the next sample's warm start.
    u: Vec<f64>,
}

impl Mpc {
    /// Builds the QP (Hessian and rows fixed; the linear term and the row offsets
    /// updated each sample). `road` is the run's road, needed with preview. Errors:
    /// inconsistent dimensions (`control`), a horizon outside 1 ..= [`MAX_HORIZON`]
    /// (`control.horizon`), preview without a road (`control.preview`).
    pub fn new(model: MpcModel, road: Option<Road>) -> Result<Self> {
        let nx = model.ad.nrows();
        let nu = model.bd.ncols();
        let nw = model.ed.ncols();
        if model.states.len() != nx
            || model.commands.len() != nu
            || model.road_inputs.len() != nw
            || nu == 0
        {
            return Err(Error::invalid(
                "control",
                format!(
                    "the MPC model has {nx} states, {nu} commands and {nw} road inputs; its design names {}, {} and {}",
                    model.states.len(),
                    model.commands.len(),
                    model.road_inputs.len()
                ),
            ));
        }
        let hn = model.horizon;
        if !(1..=MAX_HORIZON).contains(&hn) {
            return Err(Error::invalid(
                "control.horizon",
                format!("must be 1 to {MAX_HORIZON} samples, got {hn}"),
            ));
        }
        if nx * hn > MAX_PREDICTED_STATES {
            return Err(Error::invalid(
                "control.horizon",
                format!(
                    "{hn} samples of this model's {nx} states are {} predicted values; allowed: at most {MAX_PREDICTED_STATES}, i.e. a horizon of at most {} samples",
                    nx * hn,
                    MAX_PREDICTED_STATES / nx.max(1)
                ),
            ));
        }
        if model.preview && road.is_none() {
            return Err(Error::invalid(
                "control.preview",
                "road preview needs the run's road",
            ));
        }
        let pred = predict_matrices(&model);
        let nt = model.travel_rows.nrows();
        let ts = model.sample_time;
        // Cost over x_1 … x_N (x_0 is fixed): Q T_s for k < N, P at N.
        let mut qbar = DMatrix::<f64>::zeros(nx * hn, nx * hn);
        for k in 0..hn {
            let w = if k + 1 == hn {
                model.p.clone()
            } else {
                &model.q * ts
            };
            qbar.view_mut((k * nx, k * nx), (nx, nx)).copy_from(&w);
        }
        // Cross terms x_k N u_k and x_k S_x w_k for k = 1 … N−1 (those of x_0 are linear
        // in U or constant); u_k S_u w_k and R for k = 0 … N−1.
        let mut nbar = DMatrix::<f64>::zeros(nx * hn, nu * hn);
        let mut sxbar = DMatrix::<f64>::zeros(nx * hn, nw * hn);
        let mut subar = DMatrix::<f64>::zeros(nu * hn, nw * hn);
        let mut rbar = DMatrix::<f64>::zeros(nu * hn, nu * hn);
        for k in 0..hn {
            if k >= 1 {
                nbar.view_mut(((k - 1) * nx, k * nu), (nx, nu))
                    .copy_from(&(&model.n * ts));
                sxbar
                    .view_mut(((k - 1) * nx, k * nw), (nx, nw))
                    .copy_from(&(&model.sx * ts));
            }
            subar
                .view_mut((k * nu, k * nw), (nu, nw))
                .copy_from(&(&model.su * ts));
            rbar.view_mut((k * nu, k * nu), (nu, nu))
                .copy_from(&(&model.r * ts));
        }
        let (gamma, phi, psi) = (&pred.gamma, &pred.phi, &pred.psi);
        let qg_n = &qbar * gamma + &nbar;
        let huu = gamma.transpose() * &qg_n + nbar.transpose() * gamma + &rbar;
        let hess = &huu + huu.transpose();
        // Linear term 2[(Q̄Γ + N̄)ᵀ(Φ x0 + Ψ W) + ΓᵀS̄_x W + S̄_u W] plus 2 T_s Nᵀ x0 in
        // the u_0 block.
        let mut f = qg_n.transpose() * phi * 2.0;
        for j in 0..nu {
            for i in 0..nx {
                f[(j, i)] += 2.0 * ts * model.n[(i, j)];
            }
        }
        let fw = (qg_n.transpose() * psi + gamma.transpose() * &sxbar + &subar) * 2.0;
        // Travel rows: row k·n_t + t is C_t x_{k+1} = C_t(Φ_k x0 + Γ_k U + Ψ_k W).
        let m = nt * hn;
        let mut rows = DMatrix::<f64>::zeros(m, nu * hn);
        let mut g = DMatrix::<f64>::zeros(m, nx);
        let mut gw = DMatrix::<f64>::zeros(m, nw * hn);
        for k in 0..hn {
            let ct = &model.travel_rows;
            rows.view_mut((k * nt, 0), (nt, nu * hn))
                .copy_from(&(ct * gamma.view((k * nx, 0), (nx, nu * hn))));
            g.view_mut((k * nt, 0), (nt, nx))
                .copy_from(&(ct * phi.view((k * nx, 0), (nx, nx))));
            gw.view_mut((k * nt, 0), (nt, nw * hn))
                .copy_from(&(ct * psi.view((k * nx, 0), (nx, nw * hn))));
        }
        let bound = model.u_max;
        let qp = PenaltyQp::new(
            hess,
            rows,
            model.travel_max,
            model.slack_weight,
            vec![-bound; nu * hn],
            vec![bound; nu * hn],
            QP_TOLERANCE * bound,
        );
        Ok(Self {
            f,
            fw,
            g,
            gw,
            qp,
            road,
            solves: 0,
            failures: 0,
            max_slack: 0.0,
            solve_time_total: 0.0,
            solve_time_max: 0.0,
            iterations_total: 0,
            state_index: Vec::new(),
            command_index: Vec::new(),
            gathered: vec![0.0; nx],
            x: DVector::zeros(nx),
            w: DVector::zeros(nw * hn),
            lin: DVector::zeros(nu * hn),
            offsets: DVector::zeros(m),
            u: vec![0.0; nu * hn],
            pred,
            model,
        })
    }

    /// Predicted states x_1 … x_N for x0, inputs U (u_0 first, each of n_u values) and
    /// road inputs W (w_0 first; empty for none).
    pub fn predict(&self, x0: &[f64], u: &[f64], w: &[f64]) -> Vec<f64> {
        let x = DVector::from_column_slice(x0);
        let uu = DVector::from_column_slice(u);
        let mut out = &self.pred.phi * x + &self.pred.gamma * uu;
        if !w.is_empty() {
            out += &self.pred.psi * DVector::from_column_slice(w);
        }
        out.as_slice().to_vec()
    }

    /// The condensed cost's U-dependent part ½UᵀHU + (F x0 + F_w W)ᵀU for state x0, road
    /// inputs W (empty for none) and inputs U: J(U) − J(0) of the module documentation
    /// without the slack term, for checks of the condensing.
    pub fn condensed_cost(&self, x0: &[f64], w: &[f64], u: &[f64]) -> f64 {
        let mut lin = &self.f * DVector::from_column_slice(x0);
        if !w.is_empty() {
            lin += &self.fw * DVector::from_column_slice(w);
        }
        self.qp.quadratic(lin.as_slice(), u)
    }

    /// Fills W from the road over the horizon starting at time t (s).
    fn preview(&mut self, t: f64) {
        let Some(road) = &self.road else { return };
        let ts = self.model.sample_time;
        let nw = self.model.road_inputs.len();
        for k in 0..self.model.horizon {
            let tk = t + (k as f64 + 0.5) * ts;
            for (j, ri) in self.model.road_inputs.iter().enumerate() {
                let (h, r) = road.input(tk, ri.lag, ri.side);
                self.w[k * nw + j] = if ri.rate { r } else { h };
            }
        }
    }

    /// Solves the QP for state x0 (in the design's order) at time t (s): the commands
    /// u_0 (one per actuator) are the first n_u entries of the kept solution. Returns
    /// whether the solve converged.
    pub fn solve_at(&mut self, t: f64, x0: &[f64]) -> bool {
        self.x.copy_from_slice(x0);
        self.lin.gemv(1.0, &self.f, &self.x, 0.0);
        self.offsets.gemv(1.0, &self.g, &self.x, 0.0);
        if self.model.preview {
            self.preview(t);
            self.lin.gemv(1.0, &self.fw, &self.w, 1.0);
            self.offsets.gemv(1.0, &self.gw, &self.w, 1.0);
        }
        // Warm start: last sample's plan moved one step on, its last input held.
        let nu = self.model.bd.ncols();
        let n = self.u.len();
        self.u.copy_within(nu..n, 0);
        let t0 = std::time::Instant::now();
        let out = self
            .qp
            .solve(self.lin.as_slice(), self.offsets.as_slice(), &mut self.u);
        let dt = t0.elapsed().as_secs_f64();
        self.solves += 1;
        self.solve_time_total += dt;
        self.solve_time_max = self.solve_time_max.max(dt);
        self.iterations_total += u64::from(out.iterations);
        self.max_slack = self.max_slack.max(out.max_slack);
        if !out.converged {
            self.failures += 1;
        }
        out.converged
    }

    /// The first sample's commands of the current plan (N, one per actuator).
    pub fn first_commands(&self) -> &[f64] {
        &self.u[..self.model.bd.ncols()]
    }
}

/// The QP's residual tolerance as a fraction of the force limit (1e-6 × 10 kN = 0.01 N).
const QP_TOLERANCE: f64 = 1e-6;

impl Controller for Mpc {
    fn name(&self) -> &str {
        "mpc"
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.model.sample_time)
    }
    fn reads(&self) -> Option<Reads> {
        Some(Reads::new(Vec::new(), self.state_index.clone()))
    }
    fn bind(&mut self, sig: &Signature) -> Result<()> {
        self.state_index = sig.states_named("mpc", &self.model.states)?;
        self.command_index = sig.commands_exactly("mpc", &self.model.commands)?;
        Ok(())
    }
    /// One QP per sample; a solve that does not converge within its iteration limit
    /// still applies its last iterate (inside the box, with a lower cost than the warm
    /// start) and is counted under `failures`.
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        let mut x = std::mem::take(&mut self.gathered);
        gather(m.state, &self.state_index, &mut x);
        self.solve_at(m.t, &x);
        self.gathered = x;
        let u_max = self.model.u_max;
        for (&c, u) in self.command_index.iter().zip(&self.u) {
            commands[c] = u.clamp(-u_max, u_max);
        }
        Ok(())
    }
    fn report(&self) -> Vec<(String, f64)> {
        vec![
            ("solves".into(), self.solves as f64),
            ("failures".into(), self.failures as f64),
            ("max_travel_slack_m".into(), self.max_slack),
            (
                "mean_solve_time_s".into(),
                self.solve_time_total / (self.solves.max(1) as f64),
            ),
            ("max_solve_time_s".into(), self.solve_time_max),
            (
                "mean_iterations".into(),
                self.iterations_total as f64 / (self.solves.max(1) as f64),
            ),
        ]
    }
}
