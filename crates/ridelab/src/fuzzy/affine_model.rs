//! A T-S-ready model written in a TOML file instead of Rust: ẋ = A(θ) x + B(θ) u + E w with
//! A(θ) = A₀ + Σ_j θ_j A_j, B(θ) = B₀ + Σ_j θ_j B_j, and each premise θ_j a product of named
//! states and inputs (a factor may be `abs(name)`), with its sector [min, max].
//!
//! Any nonlinearity of the form "a product of states times a state" fits, e.g. a damper
//! force c·|v|·v is θ = |v| multiplying the v column. Because A and B are affine in θ, the
//! 2^p-rule T-S model built from it is exact inside the sectors (docs/takagi-sugeno.md).

use super::takagi_sugeno::{Premise, TsModel};
use crate::error::{Error, Result};
use nalgebra::DMatrix;
use serde::Deserialize;

/// `[model]` with `type = "affine"` (docs/takagi-sugeno.md, "Study file").
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AffineSpec {
    #[serde(rename = "type")]
    pub kind: String,
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    #[serde(default)]
    pub disturbances: Vec<String>,
    /// A₀, rows.
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    #[serde(rename = "B")]
    pub b: Vec<Vec<f64>>,
    #[serde(rename = "E", default)]
    pub e: Vec<Vec<f64>>,
    #[serde(default)]
    pub premise: Vec<AffinePremiseSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AffinePremiseSpec {
    pub name: String,
    /// Factors: state or input names, or `abs(name)`.
    pub product: Vec<String>,
    pub min: f64,
    pub max: f64,
    /// A_j (default zero).
    #[serde(rename = "A", default)]
    pub a: Option<Vec<Vec<f64>>>,
    /// B_j (default zero).
    #[serde(rename = "B", default)]
    pub b: Option<Vec<Vec<f64>>>,
}

/// A factor of a premise: index into [x; u] and whether it is |·|.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Factor {
    index: usize,
    abs: bool,
}

/// The checked model.
#[derive(Debug, Clone, PartialEq)]
pub struct AffineModel {
    states: Vec<String>,
    inputs: Vec<String>,
    disturbances: Vec<String>,
    a0: DMatrix<f64>,
    b0: DMatrix<f64>,
    e: DMatrix<f64>,
    premises: Vec<Premise>,
    factors: Vec<Vec<Factor>>,
    aj: Vec<DMatrix<f64>>,
    bj: Vec<DMatrix<f64>>,
}

/// A rows×cols matrix from rows, or a located error naming the expected size.
fn matrix(path: &str, rows: &[Vec<f64>], r: usize, c: usize) -> Result<DMatrix<f64>> {
    if rows.len() != r || rows.iter().any(|row| row.len() != c) {
        let got_c = rows.first().map_or(0, |x| x.len());
        return Err(Error::invalid(
            path,
            format!(
                "must be {r}×{c} (rows × columns for the states, inputs and disturbances named), got {}×{got_c}",
                rows.len()
            ),
        ));
    }
    if rows.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::invalid(path, "non-finite entry"));
    }
    Ok(DMatrix::from_row_iterator(
        r,
        c,
        rows.iter().flatten().copied(),
    ))
}

fn unique(path: &str, names: &[String], taken: &mut Vec<String>) -> Result<()> {
    for (k, n) in names.iter().enumerate() {
        if n.is_empty() || taken.contains(n) {
            return Err(Error::invalid(
                format!("{path}[{k}]"),
                format!("`{n}` is empty or used twice; names must be unique"),
            ));
        }
        taken.push(n.clone());
    }
    Ok(())
}

impl AffineModel {
    /// Checks names, sizes, factors and bounds; errors are located under `model`.
    pub fn from_spec(s: &AffineSpec) -> Result<Self> {
        let (n, m, nw) = (s.states.len(), s.inputs.len(), s.disturbances.len());
        if n == 0 {
            return Err(Error::invalid("model.states", "needs at least one state"));
        }
        let mut taken = Vec::new();
        unique("model.states", &s.states, &mut taken)?;
        unique("model.inputs", &s.inputs, &mut taken)?;
        unique("model.disturbances", &s.disturbances, &mut taken)?;
        let a0 = matrix("model.A", &s.a, n, n)?;
        let b0 = matrix("model.B", &s.b, n, m)?;
        let e = if s.e.is_empty() && nw == 0 {
            DMatrix::zeros(n, 0)
        } else {
            matrix("model.E", &s.e, n, nw)?
        };
        if s.premise.len() > 16 {
            return Err(Error::invalid(
                "model.premise",
                "at most 16 premises (2^16 rules)",
            ));
        }
        let known: Vec<&String> = s.states.iter().chain(&s.inputs).collect();
        let mut premises = Vec::new();
        let mut factors = Vec::new();
        let (mut aj, mut bj) = (Vec::new(), Vec::new());
        for (j, p) in s.premise.iter().enumerate() {
            let path = format!("model.premise[{j}]");
            if p.product.is_empty() {
                return Err(Error::invalid(
                    format!("{path}.product"),
                    "needs at least one factor (a state or input name, or abs(name))",
                ));
            }
            let mut fs = Vec::new();
            for (k, f) in p.product.iter().enumerate() {
                let (name, abs) = match f.strip_prefix("abs(").and_then(|r| r.strip_suffix(')')) {
                    Some(inner) => (inner, true),
                    None => (f.as_str(), false),
                };
                let Some(index) = known.iter().position(|s| s.as_str() == name) else {
                    return Err(Error::invalid(
                        format!("{path}.product[{k}]"),
                        format!(
                            "unknown state or input `{name}`; allowed: {}",
                            known
                                .iter()
                                .map(|s| s.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                };
                fs.push(Factor { index, abs });
            }
            if !(p.min.is_finite() && p.max.is_finite() && p.min < p.max) {
                return Err(Error::invalid(
                    path.clone(),
                    format!(
                        "`{}`: bounds must be finite with min < max, got [{}, {}]",
                        p.name, p.min, p.max
                    ),
                ));
            }
            aj.push(match &p.a {
                Some(rows) => matrix(&format!("{path}.A"), rows, n, n)?,
                None => DMatrix::zeros(n, n),
            });
            bj.push(match &p.b {
                Some(rows) => matrix(&format!("{path}.B"), rows, n, m)?,
                None => DMatrix::zeros(n, m),
            });
            premises.push(Premise {
                name: p.name.clone(),
                min: p.min,
                max: p.max,
            });
            factors.push(fs);
        }
        let mut names: Vec<String> = Vec::new();
        let pn: Vec<String> = premises.iter().map(|p| p.name.clone()).collect();
        unique("model.premise", &pn, &mut names)?;
        Ok(AffineModel {
            states: s.states.clone(),
            inputs: s.inputs.clone(),
            disturbances: s.disturbances.clone(),
            a0,
            b0,
            e,
            premises,
            factors,
            aj,
            bj,
        })
    }

    /// The first premise factor that is an input, as (premise, input name): a PDC law
    /// u = Σ h_j(θ) K_j x needs premises of the state only.
    pub fn premise_on_input(&self) -> Option<(usize, String)> {
        let n = self.states.len();
        self.factors.iter().enumerate().find_map(|(j, fs)| {
            fs.iter()
                .find(|f| f.index >= n)
                .map(|f| (j, self.inputs[f.index - n].clone()))
        })
    }

    /// The sectors, in premise order.
    pub fn bounds(&self) -> Vec<(f64, f64)> {
        self.premises.iter().map(|p| (p.min, p.max)).collect()
    }
    /// Replaces the sectors (same order and count as the premises).
    pub fn set_bounds(&mut self, b: &[(f64, f64)]) {
        for (p, (lo, hi)) in self.premises.iter_mut().zip(b) {
            p.min = *lo;
            p.max = *hi;
        }
    }
    pub fn premise_names(&self) -> Vec<&str> {
        self.premises.iter().map(|p| p.name.as_str()).collect()
    }

    /// The nonlinear right-hand side: A(θ(x, u)) x + B(θ(x, u)) u + E w.
    pub fn rhs(&self, x: &[f64], u: &[f64], w: &[f64]) -> Vec<f64> {
        let th = self.premise_values(x, u);
        let (a, b, e) = self.matrices(&th);
        let dx = &a * nalgebra::DVector::from_column_slice(x)
            + &b * nalgebra::DVector::from_column_slice(u)
            + &e * nalgebra::DVector::from_column_slice(w);
        dx.iter().copied().collect()
    }
}

impl TsModel for AffineModel {
    fn states(&self) -> Vec<String> {
        self.states.clone()
    }
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }
    fn disturbances(&self) -> Vec<String> {
        self.disturbances.clone()
    }
    fn premises(&self) -> Vec<Premise> {
        self.premises.clone()
    }
    fn premise_values(&self, x: &[f64], u: &[f64]) -> Vec<f64> {
        let n = x.len();
        self.factors
            .iter()
            .map(|fs| {
                fs.iter()
                    .map(|f| {
                        let v = if f.index < n {
                            x[f.index]
                        } else {
                            u.get(f.index - n).copied().unwrap_or(0.0)
                        };
                        if f.abs {
                            v.abs()
                        } else {
                            v
                        }
                    })
                    .product()
            })
            .collect()
    }
    fn matrices(&self, th: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let mut a = self.a0.clone();
        let mut b = self.b0.clone();
        for (j, t) in th.iter().enumerate() {
            a += &self.aj[j] * *t;
            b += &self.bj[j] * *t;
        }
        (a, b, self.e.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::super::takagi_sugeno::build;
    use super::*;

    /// A mass with a quadratic damper: ẍ = −k x − c |v| v + u + w, premise θ = |v| on the
    /// velocity column; the 2-rule model is exact for |v| inside its sector.
    fn spec() -> AffineSpec {
        toml::from_str(
            r#"
            type = "affine"
            states = ["x", "v"]
            inputs = ["u"]
            disturbances = ["w"]
            A = [[0.0, 1.0], [-4.0, 0.0]]
            B = [[0.0], [1.0]]
            E = [[0.0], [1.0]]
            [[premise]]
            name = "speed"
            product = ["abs(v)"]
            min = 0.0
            max = 2.0
            A = [[0.0, 0.0], [0.0, -0.5]]
            "#,
        )
        .expect("spec")
    }

    #[test]
    fn quadratic_damper_is_exact_inside_its_sector() {
        let m = AffineModel::from_spec(&spec()).expect("model");
        let ts = build(&m).expect("build");
        assert_eq!(ts.rules.len(), 2);
        assert_eq!(ts.rules[1].a[(1, 1)], -1.0); // −0.5 · 2.0
        for &(x, v) in &[(0.1, 1.5), (-0.3, -0.7), (0.0, 1.99)] {
            let th = m.premise_values(&[x, v], &[0.3]);
            let got = ts.rhs(&th, &[x, v], &[0.3], &[0.1]);
            let want = [v, -4.0 * x - 0.5 * v.abs() * v + 0.3 + 0.1];
            assert!((got[1] - want[1]).abs() < 1e-14 && (got[0] - want[0]).abs() < 1e-14);
        }
    }

    #[test]
    fn bad_affine_models_are_located() {
        let mut s = spec();
        s.premise[0].product = vec!["abs(speed)".into()];
        let e = AffineModel::from_spec(&s).expect_err("unknown state");
        assert!(
            e.to_string().contains(
                "model.premise[0].product[0]: unknown state or input `speed`; allowed: x, v, u"
            ),
            "{e}"
        );
        let mut s = spec();
        s.premise[0].a = Some(vec![vec![0.0, 0.0]]);
        let e = AffineModel::from_spec(&s).expect_err("wrong size");
        assert!(
            e.to_string().contains("model.premise[0].A: must be 2×2"),
            "{e}"
        );
        let mut s = spec();
        s.premise[0].min = 3.0;
        let e = AffineModel::from_spec(&s).expect_err("min ≥ max");
        assert!(
            e.to_string()
                .contains("model.premise[0]: `speed`: bounds must be finite with min < max"),
            "{e}"
        );
        let mut s = spec();
        s.b = vec![vec![0.0, 1.0], vec![1.0, 0.0]];
        let e = AffineModel::from_spec(&s).expect_err("B size");
        assert!(e.to_string().contains("model.B: must be 2×1"), "{e}");
    }
}
