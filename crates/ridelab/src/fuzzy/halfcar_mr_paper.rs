//! Source study 000's simplified T-S model: the half car of [`HalfCarMr`] without the coil
//! lag (the commanded current acts at once) and with heuristically changed Bouc-Wen
//! constants γ, β, δ, which the paper made "to reduce ill-conditioning" (values lost; ours
//! are inputs). 10 states, u = i − i₀ entering through B(θ) = Σ ρ_j b_j, premises
//! (ρ_f, ε_f, ρ_r, ε_r). It is exact for *its own* equations; compared with the full
//! nonlinear model it has two modelling errors, which `ts validate` reports separately.

use super::halfcar_mr::{epsilon_or_current_range, HalfCarMr, PremiseSet};
use super::takagi_sugeno::{OutputRow, Premise, TsModel};
use nalgebra::DMatrix;

#[derive(Debug, Clone, PartialEq)]
pub struct HalfCarMrPaper {
    pub base: HalfCarMr,
    /// Heuristic Bouc-Wen constants (m⁻², m⁻², –).
    pub gamma: f64,
    pub beta: f64,
    pub delta: f64,
    /// Sectors of (ρ_f, ε_f, ρ_r, ε_r).
    pub bounds: [(f64, f64); 4],
}

impl HalfCarMrPaper {
    /// ε_j with the heuristic constants.
    fn epsilon(&self, x: &[f64]) -> [f64; 2] {
        let d = self.base.deflections(x);
        [0, 1].map(|j| {
            let (v, z) = (d[j].1, x[8 + j]);
            -self.gamma * v.abs() * z.abs() - self.beta * v * z
        })
    }
    fn pad(x: &[f64]) -> Vec<f64> {
        let mut p = x.to_vec();
        p.resize(12, 0.0);
        p
    }
}

impl TsModel for HalfCarMrPaper {
    fn states(&self) -> Vec<String> {
        self.base.states()[..10].to_vec()
    }
    fn inputs(&self) -> Vec<String> {
        self.base.inputs()
    }
    fn disturbances(&self) -> Vec<String> {
        self.base.disturbances()
    }
    fn premises(&self) -> Vec<Premise> {
        let base = HalfCarMr {
            premise_set: PremiseSet::ForcePerAmpere,
            bounds: self.bounds,
            ..self.base.clone()
        };
        base.premises()
    }
    /// ρ_j from the state; ε_j with the heuristic γ, β.
    fn premise_values(&self, x: &[f64], _u: &[f64]) -> Vec<f64> {
        let xp = Self::pad(x);
        let r = self.base.force_per_ampere(&xp);
        let e = self.epsilon(&xp);
        vec![r[0], e[0], r[1], e[1]]
    }
    /// A(θ) = the mechanics at i₀ with ε_j; B(θ) column j = ρ_j times the force direction of
    /// damper j (the coil-offset column of the full model, which here is the input).
    fn matrices(&self, th: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let m = &self.base;
        let i0 = m.nominal_current;
        let (a12, e12) = m.mechanics(
            |j| m.force_row(j, i0, Some(th[2 * j])),
            [th[1], th[3]],
            self.delta,
        );
        let a = a12.view((0, 0), (10, 10)).into_owned();
        let b = a12.view((0, 10), (10, 2)).into_owned();
        let e = e12.view((0, 0), (10, 2)).into_owned();
        (a, b, e)
    }
    fn premise_range(&self, j: usize) -> (f64, f64) {
        epsilon_or_current_range(
            PremiseSet::ForcePerAmpere,
            j,
            self.gamma,
            self.beta,
            self.base.current_range,
        )
    }
    fn output(&self, name: &str) -> Option<OutputRow> {
        let mut row = self.base.output(name)?;
        if row.x[10..].iter().chain(&row.dx[10..]).any(|v| *v != 0.0) {
            return None;
        }
        row.x.truncate(10);
        row.dx.truncate(10);
        Some(row)
    }
}
