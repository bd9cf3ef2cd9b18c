//! Controller design: each design returns its gains together with the names of the
//! states and inputs they were designed on (so that `control::Signature` binds them by
//! name) and its own verification (Riccati residuals, closed-loop eigenvalues), in the
//! manner of python-control's `lqr` returning K, P and the closed-loop poles.
//!
//! - [`lqr`]: LQR from output and state weights on the linearised vehicle;
//! - [`lqg`]: LQR on a steady-state Kalman estimate from noisy measured channels;
//! - [`mpc`]: the prediction model and weights of the MPC's QP.
//!
//! PDC synthesis by LMIs is `lmi::pdc` (it needs the T-S model of `fuzzy::takagi_sugeno`).

pub mod lqg;
pub mod lqr;
pub mod mpc;

pub use lqg::{design_lqg, LqgDesign};
pub use lqr::{design_lqr, LqrDesign, LqrWeights};
pub use mpc::{design_mpc, MpcSettings};

/// The design a scenario's controller is built from, made once when the scenario is
/// built and shared by every run.
#[derive(Debug, Clone)]
pub enum Design {
    Lqr(Box<LqrDesign>),
    Lqg(Box<LqgDesign>),
    Mpc(Box<crate::control::MpcModel>),
}

impl Design {
    /// The LQR design underneath (LQR and LQG; the MPC keeps only its discretised model).
    pub fn lqr(&self) -> Option<&LqrDesign> {
        match self {
            Design::Lqr(d) => Some(d),
            Design::Lqg(g) => Some(&g.lqr),
            Design::Mpc(_) => None,
        }
    }
}
