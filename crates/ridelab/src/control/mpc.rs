//! Model predictive control as a QP per sample (Clarabel, reused through its data-update
//! API), with hard actuator limits and a soft suspension-travel constraint.

use super::signature::gather;
use super::{Controller, Measurement, Reads, Signature};
use crate::error::{Error, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use nalgebra::DMatrix;

/// The prediction model and weights of an MPC: discrete x⁺ = A_d x + B_d u (zero-order
/// hold over the sample time T_s), stage cost T_s (xᵀQx + 2xᵀNu + uᵀRu), terminal cost
/// xᵀPx (the continuous LQR's P, the cost-to-go of the unconstrained law), travel rows
/// y_t = C_t x with |y_t| ≤ t_max + s, s ≥ 0 penalised by ρ_s Σ s², |u| ≤ u_max.
#[derive(Debug, Clone)]
pub struct MpcModel {
    pub ad: DMatrix<f64>,
    pub bd: DMatrix<f64>,
    pub q: DMatrix<f64>,
    pub r: DMatrix<f64>,
    pub n: DMatrix<f64>,
    pub p: DMatrix<f64>,
    /// One row per constrained travel output (of x).
    pub travel_rows: DMatrix<f64>,
    pub travel_max: f64,
    pub slack_weight: f64,
    pub u_max: f64,
    pub horizon: usize,
    pub sample_time: f64,
    /// The design's state names (the columns of A_d) and its one command, bound by name.
    pub states: Vec<String>,
    pub commands: Vec<String>,
}

pub use crate::linalg::c2d;

fn csc(m: &DMatrix<f64>, upper_only: bool) -> CscMatrix<f64> {
    let (rows, cols) = m.shape();
    let mut colptr = vec![0];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    for j in 0..cols {
        for i in 0..rows {
            if upper_only && i > j {
                continue;
            }
            // Dense storage: the pattern never changes under data updates.
            rowval.push(i);
            nzval.push(m[(i, j)]);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows, cols, colptr, rowval, nzval)
}

/// MPC controller: the condensed QP over z = [u_0 … u_{N−1}, s_1 … s_N] (single input).
pub struct Mpc {
    model: MpcModel,
    /// Predictions X = Φ x0 + Γ U over x_1 … x_N.
    phi: DMatrix<f64>,
    gamma: DMatrix<f64>,
    /// q = F x0 (linear term), b = b0 + G x0 (constraint offsets).
    f: DMatrix<f64>,
    b0: Vec<f64>,
    g: DMatrix<f64>,
    solver: Option<DefaultSolver<f64>>,
    pub solves: u64,
    pub failures: u64,
    pub max_slack: f64,
    pub solve_time_total: f64,
    pub solve_time_max: f64,
    pub iterations_total: u64,
    /// The plant's index of each design state and of the command, by name.
    state_index: Vec<usize>,
    command_index: usize,
    x: Vec<f64>,
}

impl Mpc {
    /// Builds the QP (Hessian and constraint matrix fixed; q and b updated each sample).
    pub fn new(model: MpcModel) -> Result<Self> {
        let nx = model.ad.nrows();
        let nu = model.bd.ncols();
        if nu != 1 {
            return Err(Error::invalid(
                "control.type",
                "mpc handles one actuator (the quarter car) for now",
            ));
        }
        if model.states.len() != nx || model.commands.len() != nu {
            return Err(Error::invalid(
                "control",
                format!(
                    "the MPC model has {nx} states and {nu} command, its design names {} and {}",
                    model.states.len(),
                    model.commands.len()
                ),
            ));
        }
        let hn = model.horizon;
        if hn == 0 {
            return Err(Error::invalid(
                "control.horizon",
                "must be at least 1 sample",
            ));
        }
        let nt = model.travel_rows.nrows();
        // Φ, Γ for x_1..x_N.
        let mut phi = DMatrix::<f64>::zeros(nx * hn, nx);
        let mut gamma = DMatrix::<f64>::zeros(nx * hn, nu * hn);
        let mut apow = DMatrix::<f64>::identity(nx, nx);
        for k in 0..hn {
            apow = &model.ad * &apow;
            phi.view_mut((k * nx, 0), (nx, nx)).copy_from(&apow);
            for j in 0..=k {
                let mut blk = model.bd.clone();
                for _ in 0..(k - j) {
                    blk = &model.ad * blk;
                }
                gamma.view_mut((k * nx, j * nu), (nx, nu)).copy_from(&blk);
            }
        }
        // Cost over x_0 (fixed), x_1..x_N and u_0..u_{N−1}.
        let ts = model.sample_time;
        let mut qbar = DMatrix::<f64>::zeros(nx * hn, nx * hn);
        for k in 0..hn {
            let w = if k + 1 == hn {
                model.p.clone()
            } else {
                &model.q * ts
            };
            qbar.view_mut((k * nx, k * nx), (nx, nx)).copy_from(&w);
        }
        // Cross terms x_k N u_k for k = 1..N−1 (x_0 N u_0 is linear in U).
        let mut nbar = DMatrix::<f64>::zeros(nx * hn, nu * hn);
        for k in 1..hn {
            nbar.view_mut(((k - 1) * nx, k * nu), (nx, nu))
                .copy_from(&(&model.n * ts));
        }
        let rbar = DMatrix::<f64>::identity(nu * hn, nu * hn) * (model.r[(0, 0)] * ts);
        let huu = gamma.transpose() * &qbar * &gamma
            + gamma.transpose() * &nbar
            + nbar.transpose() * &gamma
            + &rbar;
        let nz = nu * hn + hn;
        let mut hess = DMatrix::<f64>::zeros(nz, nz);
        hess.view_mut((0, 0), (nu * hn, nu * hn))
            .copy_from(&(&huu * 2.0));
        for k in 0..hn {
            hess[(nu * hn + k, nu * hn + k)] = 2.0 * model.slack_weight;
        }
        let hess = (&hess + hess.transpose()) * 0.5;
        // Linear term: 2 [(Qbar Γ + Nbar)ᵀ Φ + (x_0 N u_0 row)] x0.
        let mut f = DMatrix::<f64>::zeros(nz, nx);
        let fu = (&qbar * &gamma + &nbar).transpose() * &phi * 2.0;
        f.view_mut((0, 0), (nu * hn, nx)).copy_from(&fu);
        for i in 0..nx {
            f[(0, i)] += 2.0 * ts * model.n[(i, 0)];
        }
        // Constraints A z ≤ b: u ≤ u_max, −u ≤ u_max, ±C_t x_k − s_k ≤ t_max, −s_k ≤ 0.
        let m_rows = 2 * nu * hn + 2 * nt * hn + hn;
        let mut a = DMatrix::<f64>::zeros(m_rows, nz);
        let mut b0 = vec![0.0; m_rows];
        let mut g = DMatrix::<f64>::zeros(m_rows, nx);
        let mut r = 0;
        for k in 0..nu * hn {
            a[(r, k)] = 1.0;
            b0[r] = model.u_max;
            a[(r + 1, k)] = -1.0;
            b0[r + 1] = model.u_max;
            r += 2;
        }
        for k in 0..hn {
            let ct_gamma = &model.travel_rows * gamma.view((k * nx, 0), (nx, nu * hn));
            let ct_phi = &model.travel_rows * phi.view((k * nx, 0), (nx, nx));
            for t in 0..nt {
                for sign in [1.0, -1.0] {
                    for j in 0..nu * hn {
                        a[(r, j)] = sign * ct_gamma[(t, j)];
                    }
                    a[(r, nu * hn + k)] = -1.0;
                    b0[r] = model.travel_max;
                    for i in 0..nx {
                        g[(r, i)] = -sign * ct_phi[(t, i)];
                    }
                    r += 1;
                }
            }
        }
        for k in 0..hn {
            a[(r, nu * hn + k)] = -1.0;
            r += 1;
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(100)
            .build()
            .map_err(|e| Error::Linalg(format!("mpc: solver settings: {e}")))?;
        let q0 = vec![0.0; nz];
        let cones = [NonnegativeConeT(m_rows)];
        let solver = DefaultSolver::new(
            &csc(&hess, true),
            &q0,
            &csc(&a, false),
            &b0,
            &cones,
            settings,
        )
        .map_err(|e| Error::Linalg(format!("mpc: {e:?}")))?;
        Ok(Self {
            model,
            phi,
            gamma,
            f,
            b0,
            g,
            solver: Some(solver),
            solves: 0,
            failures: 0,
            max_slack: 0.0,
            solve_time_total: 0.0,
            solve_time_max: 0.0,
            iterations_total: 0,
            state_index: Vec::new(),
            command_index: 0,
            x: Vec::new(),
        })
    }

    /// Predicted states x_1..x_N for x0 and inputs U (for tests).
    pub fn predict(&self, x0: &[f64], u: &[f64]) -> Vec<f64> {
        let x = nalgebra::DVector::from_column_slice(x0);
        let uu = nalgebra::DVector::from_column_slice(u);
        (&self.phi * x + &self.gamma * uu).as_slice().to_vec()
    }

    /// Solves the QP for state x0; returns u_0 and the largest slack, or None on failure.
    pub fn solve(&mut self, x0: &[f64]) -> Option<(f64, f64)> {
        let x = nalgebra::DVector::from_column_slice(x0);
        let q: Vec<f64> = (&self.f * &x).as_slice().to_vec();
        let gx = &self.g * &x;
        let b: Vec<f64> = self.b0.iter().zip(gx.iter()).map(|(b, g)| b + g).collect();
        let solver = self.solver.as_mut()?;
        solver.update_q(&q).ok()?;
        solver.update_b(&b).ok()?;
        let t0 = std::time::Instant::now();
        solver.solve();
        let dt = t0.elapsed().as_secs_f64();
        self.solves += 1;
        self.solve_time_total += dt;
        self.solve_time_max = self.solve_time_max.max(dt);
        self.iterations_total += u64::from(solver.info.iterations);
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let z = &solver.solution.x;
                let hn = self.model.horizon;
                let slack = z[hn..].iter().fold(0.0f64, |m, s| m.max(*s));
                Some((z[0], slack))
            }
            _ => None,
        }
    }
}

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
        if sig.commands.len() != 1 || self.model.commands.len() != 1 {
            return Err(Error::invalid(
                "control.type",
                format!(
                    "mpc drives one actuator; this vehicle has {} commanded elements",
                    sig.commands.len()
                ),
            ));
        }
        self.state_index = sig.states_named("mpc", &self.model.states)?;
        self.command_index = sig.commands_exactly("mpc", &self.model.commands)?[0];
        self.x = vec![0.0; self.state_index.len()];
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        gather(m.state, &self.state_index, &mut self.x);
        let x = std::mem::take(&mut self.x);
        let solved = self.solve(&x);
        self.x = x;
        let u = match solved {
            Some((u, s)) => {
                self.max_slack = self.max_slack.max(s);
                u
            }
            None => {
                self.failures += 1;
                0.0
            }
        };
        commands[self.command_index] = u.clamp(-self.model.u_max, self.model.u_max);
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
