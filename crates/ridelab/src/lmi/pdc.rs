//! Parallel distributed compensation (PDC) for a T-S model by LMIs (Tanaka & Wang, "Fuzzy
//! Control Systems Design and Analysis", Wiley 2001, Thms 2.2, 2.8 and §3.3–3.4).
//!
//! Model ẋ = Σ h_i (A_i x + B_i u + E_i w), performance z = Σ h_i (C_i x + D_i u + F_i w),
//! law u = Σ h_j K_j x. Decision variables X = Xᵀ ≻ 0 (n×n) and M_j (m×n); K_j = M_j X⁻¹,
//! P = X⁻¹, V(x) = xᵀ P x. With Υ_ij = He(A_i X + B_i M_j) + 2αX:
//!
//! * stabilisation with decay rate α: X ⪰ I (the Lyapunov conditions are homogeneous in
//!   (X, M), so without an input bound this only fixes the scale; with one it is a choice), Υ_ii ⪯ −μI, Υ_ij + Υ_ji ⪯ −2μI (i < j); minimise tr X.
//!   Then V̇ ≤ −2αV along every blend of the rules: |x(t)| decays at least like e^{−αt}.
//! * H∞ attenuation: X ⪰ μI, Ψ_ii ⪯ −μI, Ψ_ij + Ψ_ji ⪯ −2μI (i < j), minimise γ, with
//!   Ψ_ij = [[Υ_ij, E_i, (C_i X + D_i M_j)ᵀ], [E_iᵀ, −γI, F_iᵀ], [C_i X + D_i M_j, F_i, −γI]].
//!   Then, from x(0) = 0, ∫₀ᵀ|z|² dt ≤ γ² ∫₀ᵀ|w|² dt for every T (bounded-real lemma after a
//!   congruence with diag(X⁻¹, I, I)).
//! * input bound (optional, either problem; Thm 2.8): [[X, M_jᵀ], [M_j, μ_u² I]] ⪰ 0 for
//!   every j and [[1, x_kᵀ], [x_k, X]] ⪰ 0 for given points x_k: on the ellipsoid
//!   {xᵀ P x ≤ 1}, which then holds every x_k, |K_j x| ≤ μ_u.
//!
//! μ is a small strictness margin (absolute; by default the smallest of 1e-9, 1e-7, 1e-5 of
//! the largest |A_i| entry whose solution verifies), so a solution satisfies the strict
//! inequalities, which [`check`] verifies independently with
//! the eigenvalues of each block rebuilt from the returned matrices.

use super::affine::{full_var, scaled_identity, sym_var, MatExpr};
use super::sdp::{Lmi, Sdp, SdpSettings, SdpStatus};
use crate::error::{Error, Result};
use crate::fuzzy::takagi_sugeno::{TsModel, TsSystem};
use nalgebra::DMatrix;

/// Which LMI problem to solve; study files name it `synthesis.problem = "hinf"` or
/// `"stabilisation"` (also spelt `"stabilization"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PdcProblem {
    /// Quadratic stabilisation with a decay rate; minimises tr X.
    #[serde(alias = "stabilization")]
    Stabilisation,
    /// H∞ attenuation from w to the performance output; minimises γ.
    Hinf,
}

impl PdcProblem {
    /// The name study files and controller.json use.
    pub fn as_str(self) -> &'static str {
        match self {
            PdcProblem::Stabilisation => "stabilisation",
            PdcProblem::Hinf => "hinf",
        }
    }
}

/// The performance output z = C_i x + D_i u + F_i w, per rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Performance {
    pub names: Vec<String>,
    pub c: Vec<DMatrix<f64>>,
    pub d: Vec<DMatrix<f64>>,
    pub f: Vec<DMatrix<f64>>,
}

impl Performance {
    /// z_k = weight_k · y_k for named outputs of `model` (see [`TsModel::output`]); errors
    /// name the entry (`synthesis.performance[k]`) and list what the model knows.
    pub fn from_outputs(
        model: &dyn TsModel,
        ts: &TsSystem,
        outputs: &[(String, f64)],
    ) -> Result<Self> {
        let r = ts.rules.len();
        let mut rows = Vec::new();
        for (k, (name, w)) in outputs.iter().enumerate() {
            if outputs[..k].iter().any(|(n, _)| n == name) {
                return Err(Error::invalid(
                    format!("synthesis.performance[{k}].output"),
                    format!("`{name}` is listed twice; give it one weight"),
                ));
            }
            let Some(row) = model.output(name) else {
                return Err(Error::invalid(
                    format!("synthesis.performance[{k}].output"),
                    format!("unknown output `{name}`; allowed: a state name or an output the model defines"),
                ));
            };
            if !(w.is_finite() && *w > 0.0) {
                return Err(Error::invalid(
                    format!("synthesis.performance[{k}].weight"),
                    format!("must be finite and > 0, got {w}"),
                ));
            }
            rows.push((row, *w));
        }
        let (n, m, nw, nz) = (
            ts.states.len(),
            ts.inputs.len(),
            ts.disturbances.len(),
            rows.len(),
        );
        let mut perf = Performance {
            names: outputs.iter().map(|o| o.0.clone()).collect(),
            c: vec![DMatrix::zeros(nz, n); r],
            d: vec![DMatrix::zeros(nz, m); r],
            f: vec![DMatrix::zeros(nz, nw); r],
        };
        for (i, rule) in ts.rules.iter().enumerate() {
            for (k, (row, w)) in rows.iter().enumerate() {
                let (c, d, f) = row.for_rule(rule);
                for (q, v) in c.iter().enumerate() {
                    perf.c[i][(k, q)] = w * v;
                }
                for (q, v) in d.iter().enumerate() {
                    perf.d[i][(k, q)] = w * v;
                }
                for (q, v) in f.iter().enumerate() {
                    perf.f[i][(k, q)] = w * v;
                }
            }
        }
        Ok(perf)
    }
}

/// |u| ≤ `limit` on the ellipsoid that holds every point (Tanaka & Wang Thm 2.8).
#[derive(Debug, Clone, PartialEq)]
pub struct InputBound {
    pub limit: f64,
    pub points: Vec<Vec<f64>>,
}

/// What to synthesise.
#[derive(Debug, Clone)]
pub struct PdcSpec {
    pub problem: PdcProblem,
    /// α ≥ 0 in s⁻¹.
    pub decay_rate: f64,
    pub performance: Option<Performance>,
    pub input_bound: Option<InputBound>,
    /// Strictness margin μ; `None` tries 1e-9, 1e-7, 1e-5 · max |A_i| (of the scaled
    /// problem) and keeps the first solution that verifies.
    pub margin: Option<f64>,
    /// H∞ only: test this γ (feasibility, minimising nothing) instead of minimising γ.
    pub fixed_gamma: Option<f64>,
    /// H∞ only: tighten the minimised γ by bisection on fixed-γ feasibility (see
    /// [`synthesize`]).
    pub refine_gamma: bool,
    /// Typical magnitude of each state (its unit), or `None`. The LMIs are solved for
    /// x̃ = T⁻¹x with T = diag(scale) and mapped back (X = T X̃ T, M_j = M̃_j T), which keeps
    /// a model whose states differ by orders of magnitude (metres, amperes, a Bouc-Wen
    /// variable) solvable. Every LMI is congruence-invariant and the normalisation and
    /// objective are written for the original X (X̃ ⪰ T⁻², tr X = Σ s_k² X̃_kk), so the
    /// scaled problem is the same problem. The independent check uses the original
    /// matrices.
    pub state_scale: Option<Vec<f64>>,
    pub settings: SdpSettings,
}

/// One LMI at the returned solution: its largest eigenvalue in the "⪯ 0" form.
#[derive(Debug, Clone, PartialEq)]
pub struct LmiCheck {
    pub name: String,
    pub max_eigenvalue: f64,
    /// Largest |entry| of the block, for relative reading.
    pub scale: f64,
    /// Strict (Lyapunov, H∞: must be < 0) or not (input bound, points: ⪯ 0, which an
    /// optimum meets with equality, so within 1e-7 of the block's scale).
    pub strict: bool,
}

impl LmiCheck {
    pub fn holds(&self) -> bool {
        if self.strict {
            self.max_eigenvalue < 0.0
        } else {
            self.max_eigenvalue <= 1e-7 * self.scale.max(1.0)
        }
    }
}

/// The outcome: a controller only when the solver found a point and every LMI holds.
#[derive(Debug, Clone)]
pub struct PdcDesign {
    pub status: PdcStatus,
    pub solver_status: SdpStatus,
    /// K_j in rule order (empty unless `status` is `Feasible`).
    pub gains: Vec<DMatrix<f64>>,
    pub x: Option<DMatrix<f64>>,
    pub p: Option<DMatrix<f64>>,
    pub gamma: Option<f64>,
    pub objective: Option<f64>,
    pub checks: Vec<LmiCheck>,
    pub n_lmis: usize,
    pub n_vars: usize,
    pub iterations: u32,
    pub solve_time: f64,
    /// The strictness margin μ the accepted solve used (in the solved coordinates).
    pub margin: f64,
    /// H∞ refinement: the largest γ proven infeasible (the optimum lies in
    /// [gamma_lower, gamma]), and how many fixed-γ solves it took.
    pub gamma_lower: Option<f64>,
    pub refinement_solves: usize,
}

impl PdcDesign {
    /// The largest eigenvalue over every checked LMI block ("⪯ 0" form), if any was checked.
    pub fn largest_lmi_eigenvalue(&self) -> Option<f64> {
        self.checks
            .iter()
            .map(|c| c.max_eigenvalue)
            .reduce(f64::max)
    }
}

/// Whether there is a controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PdcStatus {
    /// Solved and verified: every LMI strictly holds at the returned X, M_j (and γ).
    Feasible,
    /// The solver proved the LMIs infeasible.
    Infeasible,
    /// The solver returned a point, but some LMI fails the independent check.
    FailedCheck,
    /// The solver stopped without an answer (see `solver_status`).
    SolverFailed,
}

impl PdcStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            PdcStatus::Feasible => "feasible",
            PdcStatus::Infeasible => "infeasible",
            PdcStatus::FailedCheck => "failed_check",
            PdcStatus::SolverFailed => "solver_failed",
        }
    }
}

/// Rule pairs (i, j), i ≤ j, in the order the LMIs are listed: every diagonal condition,
/// and the cross condition of each pair whose input matrices differ. When B_i = B_j (and,
/// for H∞, D_i = D_j), Υ_ij + Υ_ji = Υ_ii + Υ_jj (the sum takes A_i, A_j, B M_i and B M_j
/// once each, and E, F and −γI alike), so the pair's LMI is the sum of two diagonal ones
/// and adds nothing. With every B (and D) the same, the closed loop is exactly
/// Σ_i h_i (A_i + B K_i) and only the diagonal remains (Tanaka & Wang 2001, Thm 2.3 and
/// its H∞ counterpart); with every B different, all r(r+1)/2 pairs.
fn pairs(ts: &TsSystem, spec: &PdcSpec) -> Vec<(usize, usize)> {
    let r = ts.rules.len();
    let d = match (spec.problem, &spec.performance) {
        (PdcProblem::Hinf, Some(p)) => Some(&p.d),
        _ => None,
    };
    let same_inputs =
        |i: usize, j: usize| ts.rules[i].b == ts.rules[j].b && d.is_none_or(|d| d[i] == d[j]);
    (0..r)
        .flat_map(|i| (i..r).map(move |j| (i, j)))
        .filter(|&(i, j)| i == j || !same_inputs(i, j))
        .collect()
}

/// Checks the spec against the model; errors are located (`synthesis.*`).
fn validate(ts: &TsSystem, spec: &PdcSpec) -> Result<()> {
    let (n, m, nw) = (ts.states.len(), ts.inputs.len(), ts.disturbances.len());
    if !(spec.decay_rate.is_finite() && spec.decay_rate >= 0.0) {
        return Err(Error::invalid(
            "synthesis.decay_rate",
            format!("must be finite and ≥ 0 (s⁻¹), got {}", spec.decay_rate),
        ));
    }
    if let Some(mu) = spec.margin {
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(Error::invalid("synthesis.margin", "must be finite and ≥ 0"));
        }
    }
    if let Some(sc) = &spec.state_scale {
        if sc.len() != n || sc.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(Error::invalid(
                "synthesis.state_scale",
                format!("needs {n} finite positive entries (one per state)"),
            ));
        }
    }
    if ts.rules.is_empty() || m == 0 {
        return Err(Error::invalid(
            "synthesis",
            "the model needs at least one rule and one input",
        ));
    }
    if let Some(ib) = &spec.input_bound {
        if !(ib.limit.is_finite() && ib.limit > 0.0) {
            return Err(Error::invalid("synthesis.input_bound.limit", "must be > 0"));
        }
        for (k, p) in ib.points.iter().enumerate() {
            if p.len() != n || p.iter().any(|v| !v.is_finite()) {
                return Err(Error::invalid(
                    format!("synthesis.input_bound.points[{k}]"),
                    format!("must have {n} finite entries (one per state)"),
                ));
            }
        }
    }
    if spec.problem == PdcProblem::Hinf {
        let Some(perf) = &spec.performance else {
            return Err(Error::invalid(
                "synthesis.performance",
                "H∞ synthesis needs at least one performance output",
            ));
        };
        let nz = perf.names.len();
        if nz == 0 || nw == 0 {
            return Err(Error::invalid(
                "synthesis.performance",
                "H∞ synthesis needs at least one performance output and one disturbance",
            ));
        }
        let r = ts.rules.len();
        for (name, mats, cols) in [("C", &perf.c, n), ("D", &perf.d, m), ("F", &perf.f, nw)] {
            if mats.len() != r || mats.iter().any(|x| x.shape() != (nz, cols)) {
                return Err(Error::invalid(
                    format!("synthesis.performance.{name}"),
                    format!("needs {r} matrices of {nz}×{cols}"),
                ));
            }
        }
    }
    Ok(())
}

/// Decision-variable layout: X, then M_0 … M_{r−1}, then γ (H∞ only).
struct Layout {
    n: usize,
    m: usize,
    r: usize,
    gamma: Option<usize>,
    total: usize,
}

impl Layout {
    fn new(n: usize, m: usize, r: usize, hinf: bool) -> Self {
        let base = n * (n + 1) / 2 + r * m * n;
        Layout {
            n,
            m,
            r,
            gamma: hinf.then_some(base),
            total: base + usize::from(hinf),
        }
    }
    fn x(&self) -> MatExpr {
        sym_var(self.n, 0)
    }
    fn mj(&self, j: usize) -> MatExpr {
        full_var(
            self.m,
            self.n,
            self.n * (self.n + 1) / 2 + j * self.m * self.n,
        )
    }
    /// X and the M_j from a decision vector.
    fn unpack(&self, v: &[f64]) -> (DMatrix<f64>, Vec<DMatrix<f64>>) {
        let x = self.x().eval(v);
        let ms = (0..self.r).map(|j| self.mj(j).eval(v)).collect();
        (x, ms)
    }
}

fn default_margin(ts: &TsSystem) -> f64 {
    let amax = ts
        .rules
        .iter()
        .map(|r| r.a.amax())
        .fold(0.0_f64, f64::max)
        .max(1.0);
    1e-6 * amax
}

/// Builds the SDP of `spec` for `ts` (see the module docs for the LMIs).
pub fn build_sdp(ts: &TsSystem, spec: &PdcSpec) -> Result<Sdp> {
    build_sdp_in(ts, spec, &vec![1.0; ts.states.len()])
}

/// The SDP in coordinates x̃ = T⁻¹x with T = diag(`scale`), with the stabilisation
/// normalisation and objective written for the *original* X = T X̃ T (X ⪰ I ⇔
/// X̃ ⪰ T⁻², tr X = Σ s_k² X̃_kk), so the scaled problem is the same problem.
fn build_sdp_in(ts: &TsSystem, spec: &PdcSpec, scale: &[f64]) -> Result<Sdp> {
    validate(ts, spec)?;
    let (n, m, r) = (ts.states.len(), ts.inputs.len(), ts.rules.len());
    let hinf = spec.problem == PdcProblem::Hinf;
    let lay = Layout::new(n, m, r, hinf && spec.fixed_gamma.is_none());
    let mu = spec.margin.unwrap_or_else(|| default_margin(ts));
    let x = lay.x();
    let ms: Vec<MatExpr> = (0..r).map(|j| lay.mj(j)).collect();
    let alpha2x = MatExpr::zeros(n, n).add_scaled(&x, 2.0 * spec.decay_rate);
    let ax: Vec<MatExpr> = ts
        .rules
        .iter()
        .map(|rl| MatExpr::left_mul(&rl.a, &x))
        .collect();
    // Υ_ij = He(A_i X + B_i M_j) + 2αX, and for H∞ the row C_i X + D_i M_j.
    let upsilon = |i: usize, j: usize| {
        ax[i]
            .add(&MatExpr::left_mul(&ts.rules[i].b, &ms[j]))
            .he()
            .add(&alpha2x)
    };
    let mut lmis = Vec::new();
    let psi = |i: usize, j: usize| -> MatExpr {
        let perf = spec.performance.as_ref().expect("validated");
        let g = lay.gamma;
        let fixed = spec.fixed_gamma.unwrap_or(0.0);
        let nw = ts.disturbances.len();
        let nz = perf.names.len();
        let cz = MatExpr::left_mul(&perf.c[i], &x).add(&MatExpr::left_mul(&perf.d[i], &ms[j]));
        let e = MatExpr::from_const(&ts.rules[i].e);
        let f = MatExpr::from_const(&perf.f[i]);
        let up = upsilon(i, j);
        let (et, ft, czt) = (e.transpose(), f.transpose(), cz.transpose());
        let gw = scaled_identity(nw, g, if g.is_some() { -1.0 } else { -fixed });
        let gz = scaled_identity(nz, g, if g.is_some() { -1.0 } else { -fixed });
        MatExpr::blocks(
            &[n, nw, nz],
            &[n, nw, nz],
            &[
                vec![Some(&up), Some(&e), Some(&czt)],
                vec![Some(&et), Some(&gw), Some(&ft)],
                vec![Some(&cz), Some(&f), Some(&gz)],
            ],
        )
    };
    let block = |i: usize, j: usize| if hinf { psi(i, j) } else { upsilon(i, j) };
    for (i, j) in pairs(ts, spec) {
        let (f, name, k) = if i == j {
            (block(i, i), format!("rule {i}"), 1.0)
        } else {
            (block(i, j).add(&block(j, i)), format!("rules {i},{j}"), 2.0)
        };
        let size = f.rows;
        lmis.push(Lmi {
            name,
            f: f.add(&scaled_identity(size, None, k * mu)),
        });
    }
    // X ⪰ I (stabilisation: scale) or X ⪰ μI (H∞: strictly positive), in x̃ coordinates.
    let floor = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        n,
        scale.iter().map(|s| if hinf { mu } else { 1.0 / (s * s) }),
    ));
    lmis.push(Lmi {
        name: "X".into(),
        f: MatExpr::from_const(&floor).add_scaled(&x, -1.0),
    });
    if let Some(ib) = &spec.input_bound {
        let lim = MatExpr::from_const(&DMatrix::identity(m, m).scale(ib.limit * ib.limit));
        for (j, mj) in ms.iter().enumerate() {
            let mt = mj.transpose();
            let b = MatExpr::blocks(
                &[n, m],
                &[n, m],
                &[vec![Some(&x), Some(&mt)], vec![Some(mj), Some(&lim)]],
            );
            lmis.push(Lmi {
                name: format!("input bound {j}"),
                f: MatExpr::zeros(n + m, n + m).add_scaled(&b, -1.0),
            });
        }
        for (k, p) in ib.points.iter().enumerate() {
            let one = MatExpr::from_const(&DMatrix::from_element(1, 1, 1.0));
            let col = MatExpr::from_const(&DMatrix::from_column_slice(n, 1, p));
            let row = col.transpose();
            let b = MatExpr::blocks(
                &[1, n],
                &[1, n],
                &[vec![Some(&one), Some(&row)], vec![Some(&col), Some(&x)]],
            );
            lmis.push(Lmi {
                name: format!("point {k}"),
                f: MatExpr::zeros(n + 1, n + 1).add_scaled(&b, -1.0),
            });
        }
    }
    let mut objective = vec![0.0; lay.total];
    match (lay.gamma, hinf) {
        (Some(g), _) => objective[g] = 1.0,
        // A fixed γ: a feasibility problem (its solution sits inside, not on the boundary).
        (None, true) => {}
        (None, false) => {
            // tr X = Σ s_c² X̃_cc: the diagonal variables of the upper triangle by columns.
            let mut k = 0;
            for (c, s) in scale.iter().enumerate() {
                k += c;
                objective[k] = s * s;
                k += 1;
            }
        }
    }
    Ok(Sdp {
        n_vars: lay.total,
        objective,
        lmis,
    })
}

/// Every LMI of `spec` evaluated directly from the matrices (independently of the SDP
/// build), in the "⪯ 0" form without the margin; `gamma` only for H∞.
pub fn check(
    ts: &TsSystem,
    spec: &PdcSpec,
    x: &DMatrix<f64>,
    m: &[DMatrix<f64>],
    gamma: Option<f64>,
) -> Vec<LmiCheck> {
    let n = x.nrows();
    let a2 = 2.0 * spec.decay_rate;
    let ups = |i: usize, j: usize| {
        let q = &ts.rules[i].a * x + &ts.rules[i].b * &m[j];
        &q + q.transpose() + x * a2
    };
    let blk = |i: usize, j: usize| -> DMatrix<f64> {
        match (spec.problem, spec.performance.as_ref(), gamma) {
            (PdcProblem::Hinf, Some(p), Some(g)) => {
                let (nw, nz) = (ts.disturbances.len(), p.names.len());
                let s = n + nw + nz;
                let cz = &p.c[i] * x + &p.d[i] * &m[j];
                let mut b = DMatrix::zeros(s, s);
                b.view_mut((0, 0), (n, n)).copy_from(&ups(i, j));
                b.view_mut((0, n), (n, nw)).copy_from(&ts.rules[i].e);
                b.view_mut((n, 0), (nw, n))
                    .copy_from(&ts.rules[i].e.transpose());
                b.view_mut((0, n + nw), (n, nz)).copy_from(&cz.transpose());
                b.view_mut((n + nw, 0), (nz, n)).copy_from(&cz);
                b.view_mut((n, n + nw), (nw, nz))
                    .copy_from(&p.f[i].transpose());
                b.view_mut((n + nw, n), (nz, nw)).copy_from(&p.f[i]);
                for k in n..s {
                    b[(k, k)] = -g;
                }
                b
            }
            _ => ups(i, j),
        }
    };
    let mut out = Vec::new();
    let mut push = |name: String, b: DMatrix<f64>| {
        let sym = (&b + b.transpose()) * 0.5;
        let max = sym.clone().symmetric_eigenvalues().max();
        let strict = !(name.starts_with("input bound") || name.starts_with("point"));
        out.push(LmiCheck {
            name,
            max_eigenvalue: max,
            scale: sym.amax(),
            strict,
        });
    };
    for (i, j) in pairs(ts, spec) {
        if i == j {
            push(format!("rule {i}"), blk(i, i));
        } else {
            push(format!("rules {i},{j}"), blk(i, j) + blk(j, i));
        }
    }
    push("X".into(), -x.clone());
    if let Some(ib) = &spec.input_bound {
        let nu = m.first().map_or(0, |k| k.nrows());
        for (j, mj) in m.iter().enumerate() {
            let mut b = DMatrix::zeros(n + nu, n + nu);
            b.view_mut((0, 0), (n, n)).copy_from(x);
            b.view_mut((n, 0), (nu, n)).copy_from(mj);
            b.view_mut((0, n), (n, nu)).copy_from(&mj.transpose());
            for k in 0..nu {
                b[(n + k, n + k)] = ib.limit * ib.limit;
            }
            push(format!("input bound {j}"), -b);
        }
        for (k, p) in ib.points.iter().enumerate() {
            let mut b = DMatrix::zeros(n + 1, n + 1);
            b[(0, 0)] = 1.0;
            for (q, v) in p.iter().enumerate() {
                b[(0, q + 1)] = *v;
                b[(q + 1, 0)] = *v;
            }
            b.view_mut((1, 1), (n, n)).copy_from(x);
            push(format!("point {k}"), -b);
        }
    }
    out
}

/// The problem in x̃ = T⁻¹x: Ã = T⁻¹AT, B̃ = T⁻¹B, Ẽ = T⁻¹E, C̃ = CT, x̃_k = T⁻¹x_k.
fn scaled(ts: &TsSystem, spec: &PdcSpec, sc: &[f64]) -> (TsSystem, PdcSpec) {
    let t = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(sc));
    let ti = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        sc.len(),
        sc.iter().map(|v| 1.0 / v),
    ));
    let mut ts2 = ts.clone();
    for r in &mut ts2.rules {
        r.a = &ti * &r.a * &t;
        r.b = &ti * &r.b;
        r.e = &ti * &r.e;
    }
    let mut spec2 = spec.clone();
    spec2.state_scale = None;
    if let Some(p) = &mut spec2.performance {
        p.c = p.c.iter().map(|c| c * &t).collect();
    }
    if let Some(ib) = &mut spec2.input_bound {
        for p in &mut ib.points {
            for (v, s) in p.iter_mut().zip(sc) {
                *v /= s;
            }
        }
    }
    (ts2, spec2)
}

/// Builds, solves and verifies. Infeasibility, solver failure and a failed check are
/// statuses with no gains; only errors in the spec or model are `Err`.
pub fn synthesize(ts: &TsSystem, spec: &PdcSpec) -> Result<PdcDesign> {
    let d = synthesize_at_margins(ts, spec)?;
    if spec.problem != PdcProblem::Hinf || spec.fixed_gamma.is_some() || !spec.refine_gamma {
        return Ok(d);
    }
    refine_gamma(ts, spec, d)
}

/// The H∞ refinement stops when the best verified γ is within this factor of a γ proven
/// infeasible: the optimum is then certified to 0.5 %.
const GAMMA_BRACKET: f64 = 1.005;

/// The first downward probes of the H∞ refinement, as divisors of the best verified γ:
/// the minimiser is usually within a few per cent of the optimum (the bench half car's
/// 0.3 %, the study half car's 9.6 %, where Clarabel stops "almost solved"), and only a
/// badly conditioned model needs the steps of 4 that follow.
const PROBE_LADDER: [f64; 3] = [GAMMA_BRACKET, 1.05, 1.25];

/// H∞: the minimising solve can stop far above the optimum on badly conditioned models
/// (γ should scale exactly with the output weights; on the study half car weights ×0.01
/// gave 2.4·10⁴ instead of ≤ 10²), while feasibility at a fixed γ is well posed. So the
/// minimised γ is first tested against γ/1.005: when the minimiser landed within 0.5 %
/// of the optimum that one solve proves it (the bench half car: 0.3 % above; a plain
/// bisection from γ/4 spent 9 solves to confirm that). While no γ is proven infeasible
/// the probes go down a ladder, [`PROBE_LADDER`] and then γ/4 each time, and from the
/// first infeasible one γ is bisected (geometric mean) between it (`lo`) and the best
/// verified `hi` until hi/lo ≤ [`GAMMA_BRACKET`] or 16 solves. Only verified designs
/// are kept, and `gamma_lower` is set only from proofs of infeasibility.
fn refine_gamma(ts: &TsSystem, spec: &PdcSpec, first: PdcDesign) -> Result<PdcDesign> {
    let Some(mut hi) = first.gamma.filter(|_| first.status == PdcStatus::Feasible) else {
        return Ok(first);
    };
    let mut best = first;
    let mut lo = 0.0f64;
    let mut solves = 0;
    let mut ladder = PROBE_LADDER.into_iter();
    while solves < 16 && (lo == 0.0 || hi / lo > GAMMA_BRACKET) {
        let mid = if lo == 0.0 {
            hi / ladder.next().unwrap_or(4.0)
        } else {
            (lo * hi).sqrt()
        };
        let attempt = PdcSpec {
            fixed_gamma: Some(mid),
            ..spec.clone()
        };
        let d = synthesize_at_margins(ts, &attempt)?;
        solves += 1;
        match d.status {
            PdcStatus::Feasible => {
                hi = mid;
                let (iterations, solve_time) = (best.iterations, best.solve_time);
                best = d;
                best.iterations += iterations;
                best.solve_time += solve_time;
            }
            PdcStatus::Infeasible => {
                lo = mid;
                best.iterations += d.iterations;
                best.solve_time += d.solve_time;
            }
            // No certificate either way: stop rather than claim a bound.
            _ => break,
        }
        if lo == 0.0 && hi < 1e-12 {
            break;
        }
    }
    best.gamma_lower = (lo > 0.0).then_some(lo);
    best.refinement_solves = solves;
    Ok(best)
}

/// One synthesis with the margin ladder (see [`PdcSpec::margin`]).
fn synthesize_at_margins(ts: &TsSystem, spec: &PdcSpec) -> Result<PdcDesign> {
    validate(ts, spec)?;
    let (ts_s, spec_s) = match &spec.state_scale {
        Some(sc) => scaled(ts, spec, sc),
        None => (ts.clone(), spec.clone()),
    };
    if spec.margin.is_some() {
        return synthesize_once(ts, spec, &ts_s, &spec_s);
    }
    // An absolute margin distorts the optimum when the natural scale of X is small, so try
    // the smallest first and keep the first design that verifies (1e-9, 1e-7, 1e-5 of the
    // largest |Ã| entry). Infeasibility is final: a larger margin only shrinks the set.
    let base = default_margin(&ts_s) / 1e-6;
    let mut last = None;
    for rel in [1e-9, 1e-7, 1e-5] {
        let attempt = PdcSpec {
            margin: Some(rel * base),
            ..spec_s.clone()
        };
        let d = synthesize_once(ts, spec, &ts_s, &attempt)?;
        if matches!(d.status, PdcStatus::Feasible | PdcStatus::Infeasible) {
            return Ok(d);
        }
        last = Some(d);
    }
    Ok(last.expect("three attempts"))
}

/// One solve of the (scaled) problem `spec_s` and its verification against `ts`, `spec`.
fn synthesize_once(
    ts: &TsSystem,
    spec: &PdcSpec,
    ts_s: &TsSystem,
    spec_s: &PdcSpec,
) -> Result<PdcDesign> {
    let ones = vec![1.0; ts.states.len()];
    let sdp = build_sdp_in(ts_s, spec_s, spec.state_scale.as_deref().unwrap_or(&ones))?;
    let sol = sdp.solve(&spec.settings)?;
    let (n, m, r) = (ts.states.len(), ts.inputs.len(), ts.rules.len());
    let lay = Layout::new(
        n,
        m,
        r,
        spec.problem == PdcProblem::Hinf && spec.fixed_gamma.is_none(),
    );
    let mut design = PdcDesign {
        status: PdcStatus::SolverFailed,
        solver_status: sol.status,
        gains: Vec::new(),
        x: None,
        p: None,
        gamma: None,
        objective: None,
        checks: Vec::new(),
        n_lmis: sdp.lmis.len(),
        n_vars: sdp.n_vars,
        iterations: sol.iterations,
        solve_time: sol.solve_time,
        margin: spec_s.margin.unwrap_or_else(|| default_margin(ts_s)),
        gamma_lower: None,
        refinement_solves: 0,
    };
    if sol.status == SdpStatus::Infeasible {
        design.status = PdcStatus::Infeasible;
        return Ok(design);
    }
    if !sol.status.has_solution() || sol.v.iter().any(|v| !v.is_finite()) {
        return Ok(design);
    }
    let (mut x, mut ms) = lay.unpack(&sol.v);
    if let Some(sc) = &spec.state_scale {
        let t = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(sc));
        x = &t * x * &t;
        ms = ms.iter().map(|mj| mj * &t).collect();
    }
    let gamma = lay.gamma.map(|g| sol.v[g]).or(spec.fixed_gamma);
    let checks = check(ts, spec, &x, &ms, gamma);
    design.checks = checks;
    design.objective = Some(sol.objective);
    let Some(chol) = x.clone().cholesky() else {
        design.status = PdcStatus::FailedCheck;
        return Ok(design);
    };
    let p = chol.inverse();
    if !design.checks.iter().all(LmiCheck::holds) {
        design.status = PdcStatus::FailedCheck;
        return Ok(design);
    }
    design.gains = ms.iter().map(|mj| mj * &p).collect();
    design.x = Some(x);
    design.p = Some(p);
    design.gamma = gamma;
    design.status = PdcStatus::Feasible;
    Ok(design)
}
