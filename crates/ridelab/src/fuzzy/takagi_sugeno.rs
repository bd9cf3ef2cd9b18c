//! Takagi–Sugeno fuzzy models by sector nonlinearity (Tanaka & Wang, "Fuzzy Control
//! Systems Design and Analysis", Wiley 2001, §2.2).
//!
//! A model ẋ = A(θ) x + B(θ) u + E w whose matrices depend on p premise variables
//! θ_j = θ_j(x, u) ∈ [θ_j,min, θ_j,max] is rewritten, inside those sectors, exactly as
//! ẋ = Σ_i h_i(θ) (A_i x + B_i u + E w) with 2^p vertex systems A_i = A(θ^(i)), θ^(i)_j the
//! lower (bit 0) or upper (bit 1) bound, and memberships
//! h_i = Π_j M_j^{σ_j},  M_j^1 = (θ_j − θ_j,min)/(θ_j,max − θ_j,min),  M_j^0 = 1 − M_j^1.
//! The h_i are ≥ 0 and sum to 1; the rewriting is exact whenever A, B are multi-affine in
//! θ (affine in each θ_j separately), which is how the nonlinear terms are chosen.

use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// At most this many premises in a model (2^16 rules); `build` refuses more.
pub const MAX_PREMISES: usize = 16;

/// A premise variable: a named nonlinear term and its sector.
#[derive(Debug, Clone, PartialEq)]
pub struct Premise {
    pub name: String,
    pub min: f64,
    pub max: f64,
}

/// A model in T-S-ready form. Implement it for your own system (docs/takagi-sugeno.md).
pub trait TsModel: Sync {
    fn states(&self) -> Vec<String>;
    fn inputs(&self) -> Vec<String>;
    fn disturbances(&self) -> Vec<String>;
    fn premises(&self) -> Vec<Premise>;
    /// θ(x, u): the premise variables at a state and input.
    fn premise_values(&self, x: &[f64], u: &[f64]) -> Vec<f64>;
    /// θ(x, u) into `theta` (one per premise). The default calls `premise_values`;
    /// models simulated at length override it so that it allocates nothing.
    fn premise_values_into(&self, x: &[f64], u: &[f64], theta: &mut [f64]) {
        theta.copy_from_slice(&self.premise_values(x, u));
    }
    /// A(θ), B(θ), E: the matrices with the premise variables frozen at `theta`.
    fn matrices(&self, theta: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);
    /// Where premise j can be at all, whatever the motion (e.g. ε ≤ 0 for a Bouc-Wen term
    /// with γ ≥ |β|); envelope bounds are clipped to it. Default: unbounded.
    fn premise_range(&self, _j: usize) -> (f64, f64) {
        (f64::NEG_INFINITY, f64::INFINITY)
    }
    /// A named output y = sₓ·x + s_ẋ·ẋ + s_w·w (for performance outputs of a synthesis).
    /// The default knows the states by name; models add their own (accelerations, travel).
    fn output(&self, name: &str) -> Option<OutputRow> {
        let states = self.states();
        let k = states.iter().position(|s| s == name)?;
        let mut row = OutputRow::zeros(states.len(), self.disturbances().len());
        row.x[k] = 1.0;
        Some(row)
    }
}

/// Coefficients of an output on the state, the state derivative and the disturbance.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputRow {
    pub x: Vec<f64>,
    pub dx: Vec<f64>,
    pub w: Vec<f64>,
}

impl OutputRow {
    pub fn zeros(n_states: usize, n_disturbances: usize) -> Self {
        OutputRow {
            x: vec![0.0; n_states],
            dx: vec![0.0; n_states],
            w: vec![0.0; n_disturbances],
        }
    }
    /// y = c_i x + d_i u + f_i w for rule i: c_i = sₓ + s_ẋ A_i, d_i = s_ẋ B_i,
    /// f_i = s_w + s_ẋ E_i.
    pub fn for_rule(&self, rule: &Rule) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let sdx = nalgebra::RowDVector::from_row_slice(&self.dx);
        let c = nalgebra::RowDVector::from_row_slice(&self.x) + &sdx * &rule.a;
        let d = &sdx * &rule.b;
        let f = nalgebra::RowDVector::from_row_slice(&self.w) + &sdx * &rule.e;
        (
            c.iter().copied().collect(),
            d.iter().copied().collect(),
            f.iter().copied().collect(),
        )
    }
}

/// One rule (vertex) of the T-S model.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    /// Bit j: 0 for the lower bound of premise j, 1 for the upper.
    pub vertex: Vec<u8>,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub e: DMatrix<f64>,
}

/// The T-S model: premises and 2^p rules in binary order (premise 0 the most significant).
#[derive(Debug, Clone)]
pub struct TsSystem {
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub disturbances: Vec<String>,
    pub premises: Vec<Premise>,
    pub rules: Vec<Rule>,
}

/// Where a premise left its sector (a T-S model is exact only inside).
#[derive(Debug, Clone, PartialEq)]
pub struct SectorExit {
    pub premise: String,
    pub value: f64,
    /// Distance outside [min, max] (same unit as the premise).
    pub by: f64,
}

/// Builds the vertex systems; checks bounds (finite, min < max), premise names, and that
/// every vertex's matrices have the sizes the names imply. Errors name the premise or
/// matrix (`premises[k]`, `rules[i].A`).
pub fn build(model: &dyn TsModel) -> Result<TsSystem> {
    let (states, inputs, dist) = (model.states(), model.inputs(), model.disturbances());
    let premises = model.premises();
    let p = premises.len();
    if p > MAX_PREMISES {
        return Err(Error::invalid(
            "premises",
            format!("{p} premises would make 2^{p} rules; allowed: at most {MAX_PREMISES}"),
        ));
    }
    for (k, pr) in premises.iter().enumerate() {
        if !(pr.min.is_finite() && pr.max.is_finite() && pr.min < pr.max) {
            return Err(Error::invalid(
                format!("premises[{k}]"),
                format!(
                    "`{}`: bounds must be finite with min < max, got [{}, {}]",
                    pr.name, pr.min, pr.max
                ),
            ));
        }
    }
    let (nx, nu, nw) = (states.len(), inputs.len(), dist.len());
    let mut rules = Vec::with_capacity(1 << p);
    for i in 0..(1usize << p) {
        let vertex: Vec<u8> = (0..p).map(|j| ((i >> (p - 1 - j)) & 1) as u8).collect();
        let theta: Vec<f64> = premises
            .iter()
            .zip(&vertex)
            .map(|(pr, &bit)| if bit == 1 { pr.max } else { pr.min })
            .collect();
        let (a, b, e) = model.matrices(&theta);
        for (name, m, shape) in [
            ("A", &a, (nx, nx)),
            ("B", &b, (nx, nu)),
            ("E", &e, (nx, nw)),
        ] {
            if m.shape() != shape {
                return Err(Error::invalid(
                    format!("rules[{i}].{name}"),
                    format!(
                        "is {:?}, must be {:?} for {nx} states, {nu} inputs, {nw} disturbances",
                        m.shape(),
                        shape
                    ),
                ));
            }
            if m.iter().any(|v| !v.is_finite()) {
                return Err(Error::invalid(
                    format!("rules[{i}].{name}"),
                    "non-finite entry",
                ));
            }
        }
        rules.push(Rule { vertex, a, b, e });
    }
    Ok(TsSystem {
        states,
        inputs,
        disturbances: dist,
        premises,
        rules,
    })
}

impl TsSystem {
    /// Memberships h_i(θ) in rule order, with θ clipped to the sectors, and the premises
    /// that were outside (so a caller can say when and by how much).
    pub fn memberships(&self, theta: &[f64]) -> (Vec<f64>, Vec<SectorExit>) {
        let exits = self
            .premises
            .iter()
            .zip(theta)
            .filter(|(pr, &t)| t < pr.min || t > pr.max)
            .map(|(pr, &t)| SectorExit {
                premise: pr.name.clone(),
                value: t,
                by: if t < pr.min { pr.min - t } else { t - pr.max },
            })
            .collect();
        let mut m = vec![0.0; self.premises.len()];
        self.grades_into(theta, &mut m);
        let h = (0..self.rules.len())
            .map(|i| self.membership(&m, i))
            .collect();
        (h, exits)
    }

    /// M_j^1(θ_j) = (θ_j − θ_j,min)/(θ_j,max − θ_j,min), clipped to [0, 1], for every
    /// premise, into `m` (module docs).
    pub fn grades_into(&self, theta: &[f64], m: &mut [f64]) {
        grades_into(&self.premises, theta, m);
    }

    /// The membership h_i = Π_j M_j^{σ_ij} of rule i from the grades `m` of
    /// [`TsSystem::grades_into`] (the same product, in the same order, as `memberships`).
    pub fn membership(&self, m: &[f64], rule: usize) -> f64 {
        self.rules[rule]
            .vertex
            .iter()
            .zip(m)
            .map(|(&bit, &g)| if bit == 1 { g } else { 1.0 - g })
            .product()
    }

    /// ẋ = Σ h_i (A_i x + B_i u + E_i w) at premise values θ (a new vector; see
    /// [`TsSystem::rhs_into`] for the form that allocates nothing).
    pub fn rhs(&self, theta: &[f64], x: &[f64], u: &[f64], w: &[f64]) -> Vec<f64> {
        let mut dx = vec![0.0; x.len()];
        self.rhs_into(theta, x, u, w, &mut dx);
        dx
    }

    /// ẋ = Σ h_i (A_i x + B_i u + E_i w) into `dx`, allocating nothing: the form a
    /// simulation calls at every right-hand-side evaluation. Rules with h_i = 0 (a premise
    /// at a sector bound) are skipped. Each rule is accumulated column by column,
    /// dx += A_i[:, c] (h_i x_c), over the column-major storage.
    pub fn rhs_into(&self, theta: &[f64], x: &[f64], u: &[f64], w: &[f64], dx: &mut [f64]) {
        let mut m = [0.0; MAX_PREMISES];
        let m = &mut m[..self.premises.len()];
        self.grades_into(theta, m);
        dx.fill(0.0);
        for (i, r) in self.rules.iter().enumerate() {
            let h = self.membership(m, i);
            if h == 0.0 {
                continue;
            }
            add_columns(&r.a, x, h, dx);
            add_columns(&r.b, u, h, dx);
            add_columns(&r.e, w, h, dx);
        }
    }

    /// The `ts_model.json` document of docs/outputs.md: `{"states", "inputs",
    /// "disturbances", "premises": [{"name", "min", "max"}], "rules": [{"vertex", "A", "B",
    /// "E"}]}`, matrices as row-major arrays of rows, rules in binary order. Keys are sorted
    /// (serde_json's ordered map), so the same model gives the same bytes.
    pub fn to_json(&self) -> serde_json::Value {
        use crate::linalg::matrix_rows;
        use serde_json::json;
        json!({
            "states": self.states,
            "inputs": self.inputs,
            "disturbances": self.disturbances,
            "premises": self.premises.iter().map(|p| json!({"name": p.name, "min": p.min, "max": p.max})).collect::<Vec<_>>(),
            "rules": self.rules.iter().map(|r| json!({
                "vertex": r.vertex,
                "A": matrix_rows(&r.a),
                "B": matrix_rows(&r.b),
                "E": matrix_rows(&r.e),
            })).collect::<Vec<_>>(),
        })
    }
}

/// M_j^1(θ_j) = (θ_j − θ_j,min)/(θ_j,max − θ_j,min), clipped to [0, 1], for every
/// premise of `premises`, into `m` (module docs).
pub fn grades_into(premises: &[Premise], theta: &[f64], m: &mut [f64]) {
    for ((o, pr), &t) in m.iter_mut().zip(premises).zip(theta) {
        *o = ((t - pr.min) / (pr.max - pr.min)).clamp(0.0, 1.0);
    }
}

/// y += M (h v), column by column over M's column-major storage (contiguous reads).
fn add_columns(m: &DMatrix<f64>, v: &[f64], h: f64, y: &mut [f64]) {
    let rows = m.nrows();
    if rows == 0 {
        return;
    }
    for (col, &vc) in m.as_slice().chunks_exact(rows).zip(v) {
        let hv = h * vc;
        for (o, &a) in y.iter_mut().zip(col) {
            *o += a * hv;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ẋ1 = −x1 + x1·x2 (θ1 = x2 ∈ [−1, 2]), ẋ2 = −2 x2 + (1 + x1²) u (θ2 = x1² ∈ [0, 4]),
    /// disturbance on x1. Worked by hand: A(θ) = [[−1 + θ1, 0], [0, −2]], B = [0; 1 + θ2].
    struct Toy;

    impl TsModel for Toy {
        fn states(&self) -> Vec<String> {
            vec!["x1".into(), "x2".into()]
        }
        fn inputs(&self) -> Vec<String> {
            vec!["u".into()]
        }
        fn disturbances(&self) -> Vec<String> {
            vec!["w".into()]
        }
        fn premises(&self) -> Vec<Premise> {
            vec![
                Premise {
                    name: "x2".into(),
                    min: -1.0,
                    max: 2.0,
                },
                Premise {
                    name: "x1^2".into(),
                    min: 0.0,
                    max: 4.0,
                },
            ]
        }
        fn premise_values(&self, x: &[f64], _u: &[f64]) -> Vec<f64> {
            vec![x[1], x[0] * x[0]]
        }
        fn matrices(&self, t: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
            (
                DMatrix::from_row_slice(2, 2, &[-1.0 + t[0], 0.0, 0.0, -2.0]),
                DMatrix::from_row_slice(2, 1, &[0.0, 1.0 + t[1]]),
                DMatrix::from_row_slice(2, 1, &[1.0, 0.0]),
            )
        }
    }

    #[test]
    fn vertices_and_memberships_match_the_hand_worked_values() {
        let ts = build(&Toy).expect("build");
        assert_eq!(ts.rules.len(), 4);
        // Rule order: (θ1, θ2) = (min,min), (min,max), (max,min), (max,max).
        let a11: Vec<f64> = ts.rules.iter().map(|r| r.a[(0, 0)]).collect();
        let b2: Vec<f64> = ts.rules.iter().map(|r| r.b[(1, 0)]).collect();
        assert_eq!(a11, [-2.0, -2.0, 1.0, 1.0]);
        assert_eq!(b2, [1.0, 5.0, 1.0, 5.0]);
        assert_eq!(ts.rules[2].vertex, [1, 0]);
        // x = (1, 0.5): θ = (0.5, 1): M1 = 0.5, M2 = 0.25.
        let (h, exits) = ts.memberships(&[0.5, 1.0]);
        let want = [0.5 * 0.75, 0.5 * 0.25, 0.5 * 0.75, 0.5 * 0.25];
        for (a, b) in h.iter().zip(want) {
            assert!((a - b).abs() < 1e-15);
        }
        assert!(exits.is_empty());
    }

    #[test]
    fn memberships_are_a_partition_of_unity_and_the_model_is_exact_inside() {
        let ts = build(&Toy).expect("build");
        for k in 0..200 {
            let x = [-1.9 + 0.019 * k as f64, -0.9 + 0.0145 * k as f64];
            let u = [0.3 - 0.002 * k as f64];
            let w = [0.1];
            let theta = Toy.premise_values(&x, &u);
            let (h, _) = ts.memberships(&theta);
            assert!(h.iter().all(|v| (0.0..=1.0).contains(v)));
            assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            let exact = [
                -x[0] + x[0] * x[1] + w[0],
                -2.0 * x[1] + (1.0 + x[0] * x[0]) * u[0],
            ];
            let dx = ts.rhs(&theta, &x, &u, &w);
            for i in 0..2 {
                assert!(
                    (dx[i] - exact[i]).abs() < 1e-13,
                    "at {x:?}: {dx:?} vs {exact:?}"
                );
            }
        }
        // Outside its sector the premise is reported with its distance.
        let (_, exits) = ts.memberships(&[2.5, 1.0]);
        assert_eq!(
            exits,
            vec![SectorExit {
                premise: "x2".into(),
                value: 2.5,
                by: 0.5
            }]
        );
    }

    struct Bad(f64, usize);
    impl TsModel for Bad {
        fn states(&self) -> Vec<String> {
            vec!["x".into()]
        }
        fn inputs(&self) -> Vec<String> {
            vec![]
        }
        fn disturbances(&self) -> Vec<String> {
            vec![]
        }
        fn premises(&self) -> Vec<Premise> {
            vec![Premise {
                name: "p".into(),
                min: self.0,
                max: 1.0,
            }]
        }
        fn premise_values(&self, _x: &[f64], _u: &[f64]) -> Vec<f64> {
            vec![0.0]
        }
        fn matrices(&self, _t: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
            (
                DMatrix::zeros(self.1, self.1),
                DMatrix::zeros(1, 0),
                DMatrix::zeros(1, 0),
            )
        }
    }

    #[test]
    fn bad_models_are_located() {
        let e = build(&Bad(1.0, 1)).expect_err("min = max");
        assert!(e
            .to_string()
            .contains("premises[0]: `p`: bounds must be finite with min < max"));
        let e = build(&Bad(0.0, 2)).expect_err("wrong size");
        assert!(e
            .to_string()
            .contains("rules[0].A: is (2, 2), must be (1, 1)"));
    }
}
