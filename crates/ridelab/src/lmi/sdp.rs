//! A small semidefinite program: minimise cᵀv subject to F_k(v) ⪯ 0 for affine symmetric
//! F_k, solved by Clarabel's PSD-triangle cones (feature `lmi`).
//!
//! Clarabel solves min cᵀv s.t. A v + s = b, s ∈ K. An LMI F(v) = F₀ + Σ v_k F_k ⪯ 0 is
//! s = svec(−F(v)) ∈ S₊, i.e. b = svec(−F₀), column k of A = svec(F_k), where svec takes the
//! upper triangle by columns with off-diagonal entries scaled by √2 (Clarabel's convention).

use super::affine::MatExpr;
use crate::error::{Error, Result};
use serde::Serialize;

/// Triplets (row, variable, value) of A, b, and the order of each PSD cone.
pub type ConeData = (Vec<(usize, usize, f64)>, Vec<f64>, Vec<usize>);

/// One LMI F(v) ⪯ 0, named for reports (`"Υ_3,7"`).
#[derive(Debug, Clone)]
pub struct Lmi {
    pub name: String,
    pub f: MatExpr,
}

/// minimise cᵀv over v ∈ ℝⁿ subject to every LMI.
#[derive(Debug, Clone, Default)]
pub struct Sdp {
    pub n_vars: usize,
    pub objective: Vec<f64>,
    pub lmis: Vec<Lmi>,
}

/// How the solver finished. Only `Solved` and `AlmostSolved` carry a usable point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SdpStatus {
    Solved,
    AlmostSolved,
    Infeasible,
    /// A certificate of infeasibility at reduced accuracy: not proof enough to say
    /// "infeasible", so the PDC layer reports the solver as having failed.
    AlmostInfeasible,
    Unbounded,
    MaxIterations,
    NumericalError,
    Other,
}

impl SdpStatus {
    pub fn has_solution(self) -> bool {
        matches!(self, SdpStatus::Solved | SdpStatus::AlmostSolved)
    }
    pub fn as_str(self) -> &'static str {
        match self {
            SdpStatus::Solved => "solved",
            SdpStatus::AlmostSolved => "almost_solved",
            SdpStatus::Infeasible => "infeasible",
            SdpStatus::AlmostInfeasible => "almost_infeasible",
            SdpStatus::Unbounded => "unbounded",
            SdpStatus::MaxIterations => "max_iterations",
            SdpStatus::NumericalError => "numerical_error",
            SdpStatus::Other => "other",
        }
    }
}

/// The solver's answer and its statistics.
#[derive(Debug, Clone)]
pub struct SdpSolution {
    pub status: SdpStatus,
    pub v: Vec<f64>,
    pub objective: f64,
    pub iterations: u32,
    pub solve_time: f64,
}

/// Solver settings (Clarabel's defaults, which are tight, with a larger iteration cap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdpSettings {
    pub max_iter: u32,
    pub tol_gap: f64,
    pub tol_feas: f64,
}

impl Default for SdpSettings {
    fn default() -> Self {
        SdpSettings {
            max_iter: 400,
            tol_gap: 1e-8,
            tol_feas: 1e-8,
        }
    }
}

impl Sdp {
    /// Checks shapes and variable indices before solving.
    fn check(&self) -> Result<()> {
        if self.objective.len() != self.n_vars {
            return Err(Error::invalid(
                "sdp.objective",
                format!(
                    "has {} entries for {} variables",
                    self.objective.len(),
                    self.n_vars
                ),
            ));
        }
        for l in &self.lmis {
            if l.f.rows != l.f.cols {
                return Err(Error::invalid(format!("sdp.{}", l.name), "is not square"));
            }
            if l.f.entries.iter().any(|e| {
                !e.constant.is_finite()
                    || e.terms
                        .iter()
                        .any(|&(k, c)| k >= self.n_vars || !c.is_finite())
            }) {
                return Err(Error::invalid(
                    format!("sdp.{}", l.name),
                    "non-finite coefficient or unknown variable",
                ));
            }
        }
        Ok(())
    }

    /// Triplets (row, var, value) of A, the vector b and the cone sizes for the stacked
    /// svec cones.
    pub fn triplets(&self) -> ConeData {
        let s2 = std::f64::consts::SQRT_2;
        let mut trip = Vec::new();
        let mut b = Vec::new();
        let mut sizes = Vec::new();
        for l in &self.lmis {
            let n = l.f.rows;
            sizes.push(n);
            for c in 0..n {
                for r in 0..=c {
                    // Use the symmetric part, so a slightly asymmetric build is harmless.
                    let (e1, e2) = (l.f.at(r, c), l.f.at(c, r));
                    let sym = e1.add_scaled(e2, 1.0);
                    let w = if r == c { 0.5 } else { 0.5 * s2 };
                    let row = b.len();
                    b.push(-w * sym.constant);
                    for &(k, v) in &sym.terms {
                        trip.push((row, k, w * v));
                    }
                }
            }
        }
        (trip, b, sizes)
    }

    /// Solves with Clarabel. Infeasibility and solver trouble are statuses, not errors.
    #[cfg(feature = "lmi")]
    pub fn solve(&self, settings: &SdpSettings) -> Result<SdpSolution> {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{
            DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
        };
        self.check()?;
        let (mut trip, b, sizes) = self.triplets();
        let m = b.len();
        trip.sort_by_key(|&(r, c, _)| (c, r));
        let mut colptr = vec![0usize; self.n_vars + 1];
        for &(_, c, _) in &trip {
            colptr[c + 1] += 1;
        }
        for k in 0..self.n_vars {
            colptr[k + 1] += colptr[k];
        }
        let rowval: Vec<usize> = trip.iter().map(|t| t.0).collect();
        let nzval: Vec<f64> = trip.iter().map(|t| t.2).collect();
        let a = CscMatrix::new(m, self.n_vars, colptr, rowval, nzval);
        let p = CscMatrix::zeros((self.n_vars, self.n_vars));
        let cones: Vec<SupportedConeT<f64>> = sizes
            .iter()
            .map(|&n| SupportedConeT::PSDTriangleConeT(n))
            .collect();
        let st = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(settings.max_iter)
            .tol_gap_abs(settings.tol_gap)
            .tol_gap_rel(settings.tol_gap)
            .tol_feas(settings.tol_feas)
            .build()
            .map_err(|e| Error::Linalg(format!("clarabel settings: {e}")))?;
        let mut solver = DefaultSolver::new(&p, &self.objective, &a, &b, &cones, st)
            .map_err(|e| Error::Linalg(format!("clarabel setup: {e:?}")))?;
        solver.solve();
        let sol = &solver.solution;
        let status = match sol.status {
            SolverStatus::Solved => SdpStatus::Solved,
            SolverStatus::AlmostSolved => SdpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible => SdpStatus::Infeasible,
            SolverStatus::AlmostPrimalInfeasible => SdpStatus::AlmostInfeasible,
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                SdpStatus::Unbounded
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => SdpStatus::MaxIterations,
            SolverStatus::NumericalError | SolverStatus::InsufficientProgress => {
                SdpStatus::NumericalError
            }
            _ => SdpStatus::Other,
        };
        Ok(SdpSolution {
            status,
            v: sol.x.clone(),
            objective: sol.obj_val,
            iterations: sol.iterations,
            solve_time: sol.solve_time,
        })
    }

    /// Without the `lmi` feature there is no SDP solver: a typed error says how to get one.
    #[cfg(not(feature = "lmi"))]
    pub fn solve(&self, _settings: &SdpSettings) -> Result<SdpSolution> {
        self.check()?;
        Err(Error::Unsupported(
            "LMI synthesis needs the `lmi` feature (Clarabel's SDP with Debian libopenblas-dev): \
             build with `cargo build --features lmi`"
                .into(),
        ))
    }
}

#[cfg(all(test, feature = "lmi"))]
mod tests {
    use super::super::affine::{scaled_identity, sym_var};
    use super::*;
    use nalgebra::DMatrix;

    /// min trace X s.t. X ⪰ C: the optimum is X = C when C ⪰ 0 (closed form).
    #[test]
    fn smallest_trace_above_a_psd_matrix_is_that_matrix() {
        let c = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]);
        let x = sym_var(2, 0);
        let f = MatExpr::from_const(&c).add_scaled(&x, -1.0); // C − X ⪯ 0
        let sdp = Sdp {
            n_vars: 3,
            objective: vec![1.0, 0.0, 1.0],
            lmis: vec![Lmi {
                name: "C-X".into(),
                f,
            }],
        };
        let s = sdp.solve(&SdpSettings::default()).expect("solve");
        assert_eq!(s.status, SdpStatus::Solved);
        assert!((s.objective - 3.0).abs() < 1e-7, "{}", s.objective);
        assert!((s.v[1] - 0.5).abs() < 1e-6);
        let _ = scaled_identity(1, None, 1.0);
    }

    #[test]
    fn contradictory_lmis_are_reported_infeasible() {
        // X ⪯ −I and X ⪰ I.
        let x = sym_var(1, 0);
        let i = scaled_identity(1, None, 1.0);
        let sdp = Sdp {
            n_vars: 1,
            objective: vec![0.0],
            lmis: vec![
                Lmi {
                    name: "a".into(),
                    f: x.add(&i),
                },
                Lmi {
                    name: "b".into(),
                    f: i.add_scaled(&x, -1.0),
                },
            ],
        };
        let s = sdp.solve(&SdpSettings::default()).expect("solve");
        assert_eq!(s.status, SdpStatus::Infeasible);
    }
}
