//! Mamdani fuzzy inference, as MATLAB users know it from `evalfis`.
//!
//! A [`Fis`] is read from a TOML file ([`Fis::from_file`]), evaluated with [`Fis::eval`]
//! (allocation-free, for controller loops) or [`Fis::eval_named`], and sampled on a grid
//! with [`Fis::surface`] (what `ridelab fis surface` writes).
//!
//! # Inference
//!
//! 1. **Fuzzify.** Each input is clamped to its universe [min, max] (an input beyond an
//!    end counts as that end; ±∞ too; NaN is an error), then every term's membership
//!    μ is evaluated: triangle, trapezoid or Gaussian ([`Membership`], with equations).
//! 2. **Fire.** A rule's firing strength is `weight · AND(μ of the terms it names)`, AND =
//!    min (default) or product. Inputs a rule does not name are "don't care".
//! 3. **Implication** = min: each consequent term is clipped at the firing strength.
//!    **Aggregation** = max over the rules. Together: the output set is
//!    μ_out(x) = maxₜ min(levelₜ, μₜ(x)), levelₜ = the largest firing strength among the
//!    rules that conclude term t.
//! 4. **Defuzzify** ([`Defuzzification`]) over the output universe:
//!    * `centroid` (default): ∫ x μ_out dx / ∫ μ_out dx, by the trapezoidal rule on a grid
//!      of N evenly spaced points including both ends, N = `options.points`, default
//!      [`DEFAULT_POINTS`] = 1001. MATLAB's evalfis uses 101 points by default
//!      (`evalfisOptions` `NumSamplePoints`) and a plain sum. Against an independent
//!      20 001-point reference (tests/fixtures/fuzzy/) the study 001 controller's
//!      discretisation error is 2.4e-6 of the output range at N = 1001 and 2.4e-4 at
//!      N = 101, which is why the default is 1001. The sums pair grid points from both
//!      ends, so a controller whose terms and universes are mirror images (as study 001's)
//!      is exactly odd and gives exactly 0 at the origin.
//!    * `bisector`: the smallest x where the area under μ_out (μ linear between grid points)
//!      reaches half the total.
//!    * `mom`, `som`, `lom`: mean, smallest and largest of the set where μ_out is largest.
//!      These are exact (closed form from the clipped term shapes, no grid): MATLAB finds
//!      them on its grid, so its values can differ by up to half a grid step.
//!
//! **No rule fires** (μ_out is zero on the whole universe, e.g. every firing strength is
//! 0): the output is its `no_rule_output`, by default the middle of its universe. That is
//! MATLAB's behaviour: evalfis warns "No rules fired for Output k" and returns the mean
//! of the output's range. The result is never NaN.
//!
//! # Cost
//!
//! [`Fis::eval`] works in buffers sized once by [`Fis::new`]; it allocates nothing and
//! takes `&mut self` for that reason (clone the `Fis` per controller). Each output term
//! is sampled on the grid at construction (terms × N values: 56 kB for the study 001
//! output), so an evaluation costs one membership evaluation per input term, one AND per
//! rule antecedent, then for centroid/bisector one min and one max per grid point within
//! the support of each fired output term, plus one pass over the N grid points;
//! mom/som/lom need no grid (O(terms · log terms)). For the study 001 controller (14
//! input terms, 49 rules, typically 4 fired output terms each a third of the universe
//! wide, N = 1001) that is a few thousand floating-point operations per call: 25 µs in
//! a debug build (test `evaluation_cost_in_this_build`); not benchmarked in release.
//!
//! # File format
//!
//! ```toml
//! schema_version = 1                 # required
//! name = "my-fis"                    # optional (default: the file stem)
//! description = "..."                # optional
//!
//! [options]                          # optional, every key optional
//! and = "min"                        # "min" (default) | "product" (alias "prod")
//! implication = "min"                # only "min"
//! aggregation = "max"                # only "max"
//! defuzzification = "centroid"       # "centroid" (default) | "bisector" | "mom" | "som" | "lom"
//! points = 1001                      # grid for centroid/bisector, 2 to 1 000 000
//!
//! [[inputs]]                         # one table per input, in evaluation order
//! name = "deflection"                # no spaces, commas, quotes or `=`
//! unit = "m"                         # optional, for labels
//! universe = [-0.08, 0.08]           # [min, max], min < max
//! [inputs.terms]                     # term name = membership function
//! NL = { type = "triangle", points = [-0.08, -0.08, -0.04] }        # a <= b <= c
//! ZE = { type = "trapezoid", points = [-0.06, -0.01, 0.01, 0.06] }  # a <= b <= c <= d
//! PL = { type = "gaussian", mean = 0.08, sigma = 0.02 }             # sigma > 0
//!
//! [[outputs]]
//! name = "force"
//! universe = [-3000, 3000]
//! no_rule_output = 0.0               # optional; default: the universe midpoint
//! [outputs.terms]
//! # ...
//!
//! [[rules]]                          # list form (any number of inputs and outputs)
//! if = { deflection = "NL", velocity = "PS" }
//! then = { force = "NM" }
//! weight = 1.0                       # optional, in [0, 1], default 1
//!
//! [rule_table]                       # table form (one rule per cell, weight 1)
//! rows = "velocity"                  # input whose terms label the rows
//! columns = "deflection"             # input whose terms label the columns
//! output = "force"
//! header = ["PL", "PM", "PS", "ZE", "NS", "NM", "NL"]   # each column term once
//! [rule_table.cells]                 # one row per term of `rows`
//! NL = ["PM", "PS", "ZE", "NS", "NS", "NS", "NM"]
//! # ...
//! ```
//!
//! Both rule forms may be given; the rules add up. Term types also accept MATLAB's names
//! `trimf`, `trapmf`, `gaussmf`. Terms are kept sorted left to right by the centre of
//! their core (TOML does not keep a table's key order); rules refer to terms by name, so
//! their order never matters. Unknown keys, unknown operator or term names, a table of
//! the wrong size, a universe with min ≥ max, MF points out of order, σ ≤ 0, non-finite
//! numbers, duplicate variable names and weights outside [0, 1] are errors with the key
//! path, e.g. `inputs[0].terms.NL.points: triangle points must satisfy a <= b <= c ...`.
//! (A duplicate term name is a duplicate TOML key, which the TOML parser rejects with
//! its line and column.)

pub mod affine_model;
pub mod mamdani;
pub mod membership;
pub mod spec;
pub mod takagi_sugeno;
pub mod ts_blend;
pub mod ts_spec;
pub mod ts_validation;

pub use mamdani::{
    grid, AndOperator, Defuzzification, Fis, FisParts, Rule, Term, Variable, DEFAULT_POINTS,
    MAX_POINTS,
};
pub use membership::Membership;

use crate::error::{Error, Result};
use std::fmt::Write as _;

/// Largest accepted grid size per input for [`Fis::surface`] (points² evaluations).
pub const MAX_SURFACE_POINTS: usize = 2001;

/// A FIS with two inputs sampled on an N×N grid spanning both universes.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// The two input names (first, second).
    pub inputs: [String; 2],
    /// The output names.
    pub outputs: Vec<String>,
    /// Grid of the first input (N values, both universe ends included).
    pub x: Vec<f64>,
    /// Grid of the second input.
    pub y: Vec<f64>,
    /// `values[o][i * y.len() + j]` = output `o` at `(x[i], y[j])`: the first input
    /// varies slowest.
    pub values: Vec<Vec<f64>>,
}

/// Number text for CSV ([`crate::number::format`], as the CLI writes).
fn num(v: f64) -> String {
    crate::number::format(v)
}

impl Surface {
    /// Output `o` at grid point `(i, j)`.
    pub fn at(&self, o: usize, i: usize, j: usize) -> f64 {
        self.values[o][i * self.y.len() + j]
    }

    /// `surface.csv`: header `<input 1>,<input 2>,<output>...`, then N×N rows with the
    /// first input varying slowest.
    pub fn to_csv(&self) -> String {
        let mut s = format!("{},{}", self.inputs[0], self.inputs[1]);
        for o in &self.outputs {
            s.push(',');
            s.push_str(o);
        }
        s.push('\n');
        for (i, &x) in self.x.iter().enumerate() {
            for (j, &y) in self.y.iter().enumerate() {
                let _ = write!(s, "{},{}", num(x), num(y));
                for o in 0..self.outputs.len() {
                    let _ = write!(s, ",{}", num(self.at(o, i, j)));
                }
                s.push('\n');
            }
        }
        s
    }
}

impl Fis {
    /// Samples every output on a `points` × `points` grid spanning both input universes.
    /// The FIS must have exactly two inputs; 2 ≤ points ≤ [`MAX_SURFACE_POINTS`].
    pub fn surface(&mut self, points: usize) -> Result<Surface> {
        if self.inputs().len() != 2 {
            return Err(Error::invalid(
                "inputs",
                format!(
                    "a control surface needs exactly two inputs, this FIS has {} ({})",
                    self.inputs().len(),
                    self.input_names().join(", ")
                ),
            ));
        }
        if !(2..=MAX_SURFACE_POINTS).contains(&points) {
            return Err(Error::invalid(
                "points",
                format!("must be from 2 to {MAX_SURFACE_POINTS}, got {points}"),
            ));
        }
        let (a, b) = (&self.inputs()[0], &self.inputs()[1]);
        let x = grid(a.universe.0, a.universe.1, points);
        let y = grid(b.universe.0, b.universe.1, points);
        let inputs = [a.name.clone(), b.name.clone()];
        let outputs: Vec<String> = self.output_names().iter().map(|s| s.to_string()).collect();
        let mut values = vec![Vec::with_capacity(points * points); outputs.len()];
        let mut out = vec![0.0; outputs.len()];
        for &xi in &x {
            for &yj in &y {
                self.eval(&[xi, yj], &mut out)?;
                for (v, &o) in values.iter_mut().zip(&out) {
                    v.push(o);
                }
            }
        }
        Ok(Surface {
            inputs,
            outputs,
            x,
            y,
            values,
        })
    }
}
