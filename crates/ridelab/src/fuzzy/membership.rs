//! Membership functions: triangular, trapezoidal and Gaussian, as MATLAB's `trimf`,
//! `trapmf` and `gaussmf` define them.

use crate::error::{Error, Result};

/// One membership function μ(x) ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Membership {
    /// Triangle with feet `a`, `c` and peak `b` (a ≤ b ≤ c):
    ///
    /// μ(x) = (x − a)/(b − a) for a < x < b, 1 at x = b, (c − x)/(c − b) for b < x < c,
    /// and 0 outside (a, c).
    ///
    /// `a = b` or `b = c` is a shoulder: a vertical edge at the peak (μ(b) = 1, μ = 0
    /// beyond it). Put a shoulder at the end of its universe: since inputs are clamped to
    /// the universe, the term then holds μ = 1 up to and beyond that end.
    Triangle { a: f64, b: f64, c: f64 },
    /// Trapezoid with feet `a`, `d` and plateau `[b, c]` (a ≤ b ≤ c ≤ d):
    ///
    /// μ(x) = min(rise, fall), rise = 0 for x < a, (x − a)/(b − a) for a ≤ x < b, 1 for
    /// x ≥ b; fall = 1 for x ≤ c, (d − x)/(d − c) for c < x ≤ d, 0 for x > d.
    ///
    /// `a = b` or `c = d` is a vertical edge (a shoulder at the end of a universe).
    Trapezoid { a: f64, b: f64, c: f64, d: f64 },
    /// Gaussian μ(x) = exp(−(x − mean)² / (2 σ²)), σ > 0 (MATLAB `gaussmf(x, [σ, mean])`).
    Gaussian { mean: f64, sigma: f64 },
}

fn finite_all(path: &str, values: &[f64]) -> Result<()> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(Error::invalid(
            path,
            format!("every value must be a finite number, got {v}"),
        )),
        None => Ok(()),
    }
}

fn format_points(p: &[f64]) -> String {
    let s: Vec<String> = p.iter().map(|v| format!("{v}")).collect();
    format!("[{}]", s.join(", "))
}

impl Membership {
    /// A triangle from `[a, b, c]`; `path` names the points in errors.
    pub fn triangle(path: &str, p: &[f64]) -> Result<Self> {
        if p.len() != 3 {
            return Err(Error::invalid(
                path,
                format!(
                    "a triangle needs 3 points [a, b, c] with a <= b <= c, got {} values",
                    p.len()
                ),
            ));
        }
        finite_all(path, p)?;
        if !(p[0] <= p[1] && p[1] <= p[2]) || p[0] == p[2] {
            return Err(Error::invalid(
                path,
                format!(
                    "triangle points must satisfy a <= b <= c with a < c, got {}",
                    format_points(p)
                ),
            ));
        }
        Ok(Membership::Triangle {
            a: p[0],
            b: p[1],
            c: p[2],
        })
    }

    /// A trapezoid from `[a, b, c, d]`; `path` names the points in errors.
    pub fn trapezoid(path: &str, p: &[f64]) -> Result<Self> {
        if p.len() != 4 {
            return Err(Error::invalid(
                path,
                format!(
                    "a trapezoid needs 4 points [a, b, c, d] with a <= b <= c <= d, got {} values",
                    p.len()
                ),
            ));
        }
        finite_all(path, p)?;
        if !(p[0] <= p[1] && p[1] <= p[2] && p[2] <= p[3]) || p[0] == p[3] {
            return Err(Error::invalid(
                path,
                format!(
                    "trapezoid points must satisfy a <= b <= c <= d with a < d, got {}",
                    format_points(p)
                ),
            ));
        }
        Ok(Membership::Trapezoid {
            a: p[0],
            b: p[1],
            c: p[2],
            d: p[3],
        })
    }

    /// A Gaussian; `path` is the term's path (errors name `.mean` / `.sigma`).
    pub fn gaussian(path: &str, mean: f64, sigma: f64) -> Result<Self> {
        crate::error::require_finite(&format!("{path}.mean"), mean)?;
        crate::error::require_positive(&format!("{path}.sigma"), sigma)?;
        Ok(Membership::Gaussian { mean, sigma })
    }

    /// Re-checks the parameters (for a value built directly rather than with
    /// [`Membership::triangle`], [`Membership::trapezoid`] or [`Membership::gaussian`]).
    pub fn check(&self, path: &str) -> Result<()> {
        match *self {
            Membership::Triangle { a, b, c } => {
                Membership::triangle(&format!("{path}.points"), &[a, b, c]).map(|_| ())
            }
            Membership::Trapezoid { a, b, c, d } => {
                Membership::trapezoid(&format!("{path}.points"), &[a, b, c, d]).map(|_| ())
            }
            Membership::Gaussian { mean, sigma } => {
                Membership::gaussian(path, mean, sigma).map(|_| ())
            }
        }
    }

    /// μ(x). Never NaN for a finite `x`.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        match *self {
            Membership::Triangle { a, b, c } => {
                if x == b {
                    1.0
                } else if x > a && x < b {
                    (x - a) / (b - a)
                } else if x > b && x < c {
                    (c - x) / (c - b)
                } else {
                    0.0
                }
            }
            Membership::Trapezoid { a, b, c, d } => {
                let rise = if x >= b {
                    1.0
                } else if x >= a {
                    (x - a) / (b - a)
                } else {
                    0.0
                };
                let fall = if x <= c {
                    1.0
                } else if x <= d {
                    (d - x) / (d - c)
                } else {
                    0.0
                };
                rise.min(fall)
            }
            Membership::Gaussian { mean, sigma } => {
                let z = (x - mean) / sigma;
                (-0.5 * z * z).exp()
            }
        }
    }

    /// The interval where μ = 1 (for a Gaussian, its mean): `[b, b]`, `[b, c]`, `[m, m]`.
    pub fn core(&self) -> (f64, f64) {
        match *self {
            Membership::Triangle { b, .. } => (b, b),
            Membership::Trapezoid { b, c, .. } => (b, c),
            Membership::Gaussian { mean, .. } => (mean, mean),
        }
    }

    /// The largest value of μ on `[lo, hi]`. Every shape here is unimodal, so it is μ at
    /// the point of the core nearest to the interval.
    pub fn sup_on(&self, lo: f64, hi: f64) -> f64 {
        let (l, r) = self.core();
        if r < lo {
            self.eval(lo)
        } else if l > hi {
            self.eval(hi)
        } else {
            1.0
        }
    }

    /// The superlevel set {x : μ(x) ≥ h} for 0 < h ≤ 1, an interval that contains the
    /// core (computed in closed form, not on a grid).
    pub fn superlevel(&self, h: f64) -> (f64, f64) {
        match *self {
            Membership::Triangle { a, b, c } => {
                ((a + h * (b - a)).min(b), (c - h * (c - b)).max(b))
            }
            Membership::Trapezoid { a, b, c, d } => {
                ((a + h * (b - a)).min(b), (d - h * (d - c)).max(c))
            }
            Membership::Gaussian { mean, sigma } => {
                let w = sigma * (-2.0 * h.ln()).max(0.0).sqrt();
                (mean - w, mean + w)
            }
        }
    }

    /// The support {x : μ(x) > 0}, closed; infinite for a Gaussian.
    pub fn support(&self) -> (f64, f64) {
        match *self {
            Membership::Triangle { a, c, .. } => (a, c),
            Membership::Trapezoid { a, d, .. } => (a, d),
            Membership::Gaussian { .. } => (f64::NEG_INFINITY, f64::INFINITY),
        }
    }
}
