//! The Mamdani inference engine: fuzzify, fire the rules, clip, aggregate, defuzzify.
//! See the module docs of [`crate::fuzzy`] for the operators and their cost.

use super::membership::Membership;
use crate::error::{Error, Result};
use serde::Deserialize;
use std::collections::BTreeMap;

/// Default number of grid points for the centroid and bisector (MATLAB's evalfis uses 101).
pub const DEFAULT_POINTS: usize = 1001;
/// Largest accepted `options.points`.
pub const MAX_POINTS: usize = 1_000_000;

/// The AND of a rule's antecedents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AndOperator {
    /// min(μ₁, μ₂, …) (MATLAB `AndMethod = "min"`).
    #[default]
    Min,
    /// μ₁ · μ₂ · … (MATLAB `"prod"`, accepted as an alias).
    #[serde(alias = "prod")]
    Product,
}

/// How an aggregated output set becomes one number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Defuzzification {
    /// ∫ x μ(x) dx / ∫ μ(x) dx, both by the trapezoidal rule on the grid.
    #[default]
    Centroid,
    /// The x that splits the area under μ in two equal halves (the smallest such x),
    /// exact for μ linear between grid points.
    Bisector,
    /// Mean of maximum: the mean of the set where μ is largest (exact, no grid).
    Mom,
    /// Smallest of maximum (exact, no grid).
    Som,
    /// Largest of maximum (exact, no grid).
    Lom,
}

impl Defuzzification {
    /// The name used in FIS files.
    pub fn name(self) -> &'static str {
        match self {
            Defuzzification::Centroid => "centroid",
            Defuzzification::Bisector => "bisector",
            Defuzzification::Mom => "mom",
            Defuzzification::Som => "som",
            Defuzzification::Lom => "lom",
        }
    }
}

/// A named membership function of a variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    pub name: String,
    pub mf: Membership,
}

/// An input or output variable: its universe [min, max] and its terms.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    /// Unit for labels (may be empty).
    pub unit: String,
    pub universe: (f64, f64),
    /// Sorted left to right by the centre of each term's core.
    pub terms: Vec<Term>,
}

impl Variable {
    /// Index of the term called `name`.
    pub fn term_index(&self, name: &str) -> Option<usize> {
        self.terms.iter().position(|t| t.name == name)
    }

    /// The term names, comma separated (for "allowed: …" messages).
    pub fn term_list(&self) -> String {
        let v: Vec<&str> = self.terms.iter().map(|t| t.name.as_str()).collect();
        v.join(", ")
    }

    /// "name [unit]" or "name".
    pub fn label(&self) -> String {
        if self.unit.is_empty() {
            self.name.clone()
        } else {
            format!("{} [{}]", self.name, self.unit)
        }
    }
}

/// One rule: IF every (input, term) of `antecedents` THEN every (output, term) of
/// `consequents`, with `weight` ∈ [0, 1]. Indices refer to [`Fis::inputs`] /
/// [`Fis::outputs`] and their terms. Inputs a rule does not name are "don't care".
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    pub antecedents: Vec<(usize, usize)>,
    pub consequents: Vec<(usize, usize)>,
    pub weight: f64,
}

/// Everything a FIS is made of, validated by [`Fis::new`] (a FIS file is turned into one
/// of these by [`super::spec`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FisParts {
    pub name: String,
    pub description: String,
    pub inputs: Vec<Variable>,
    pub outputs: Vec<Variable>,
    /// Per output: the value returned when no rule fires.
    pub no_rule_output: Vec<f64>,
    pub rules: Vec<Rule>,
    pub and: AndOperator,
    pub defuzzification: Defuzzification,
    pub points: usize,
}

/// `n` evenly spaced points from `lo` to `hi` (both included exactly), n ≥ 2. Computed
/// as (lo·(n−1−i) + hi·i)/(n−1), so that a symmetric universe (lo = −hi) gives a grid
/// that is exactly symmetric: x[n−1−i] = −x[i].
pub fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let last = n.saturating_sub(1).max(1);
    (0..n)
        .map(|i| {
            if i == 0 {
                lo
            } else if i + 1 == n {
                hi
            } else {
                (lo * (last - i) as f64 + hi * i as f64) / last as f64
            }
        })
        .collect()
}

/// Per-output precomputed data for defuzzification.
#[derive(Debug, Clone)]
struct OutputCache {
    /// Grid over the universe (`points` values).
    x: Vec<f64>,
    /// For each term, its μ sampled on `x` (`terms × points`, term-major).
    samples: Vec<f64>,
    /// For each term, the index range `[first, last]` where its samples are > 0
    /// (`first > last` when the term is zero on the whole grid).
    nonzero: Vec<(usize, usize)>,
    /// For each term, the largest μ on the universe.
    sup: Vec<f64>,
}

/// A Mamdani fuzzy inference system, ready to evaluate.
///
/// [`Fis::eval`] takes `&mut self` because it works in buffers the FIS owns (sized at
/// construction), so that an evaluation allocates nothing. Clone a `Fis` for each
/// controller that needs its own.
#[derive(Debug, Clone)]
pub struct Fis {
    parts: FisParts,
    in_offset: Vec<usize>,
    out_offset: Vec<usize>,
    cache: Vec<OutputCache>,
    // Scratch, reused by every evaluation.
    mu: Vec<f64>,
    level: Vec<f64>,
    agg: Vec<f64>,
    spans: Vec<(f64, f64)>,
}

fn names_list(vars: &[Variable]) -> String {
    let v: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
    v.join(", ")
}

impl Fis {
    /// Checks the parts (indices in range, weights in [0, 1], points within limits,
    /// universes ordered) and precomputes the grids.
    pub fn new(parts: FisParts) -> Result<Self> {
        if parts.inputs.is_empty() {
            return Err(Error::invalid("inputs", "at least one input is needed"));
        }
        if parts.outputs.is_empty() {
            return Err(Error::invalid("outputs", "at least one output is needed"));
        }
        if !(2..=MAX_POINTS).contains(&parts.points) {
            return Err(Error::invalid(
                "options.points",
                format!(
                    "must be a whole number from 2 to {MAX_POINTS}, got {}",
                    parts.points
                ),
            ));
        }
        if parts.no_rule_output.len() != parts.outputs.len() {
            return Err(Error::invalid(
                "outputs",
                "one no_rule_output value per output is needed",
            ));
        }
        for (kind, vars) in [("inputs", &parts.inputs), ("outputs", &parts.outputs)] {
            for (k, v) in vars.iter().enumerate() {
                let (lo, hi) = v.universe;
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(Error::invalid(
                        format!("{kind}[{k}].universe"),
                        format!("must be [min, max] with finite min < max, got [{lo}, {hi}]"),
                    ));
                }
                if v.terms.is_empty() {
                    return Err(Error::invalid(
                        format!("{kind}[{k}].terms"),
                        "at least one term is needed",
                    ));
                }
                for (j, t) in v.terms.iter().enumerate() {
                    let path = format!("{kind}[{k}].terms.{}", t.name);
                    t.mf.check(&path)?;
                    if v.terms[..j].iter().any(|u| u.name == t.name) {
                        return Err(Error::invalid(
                            path,
                            format!("duplicate term name `{}`", t.name),
                        ));
                    }
                }
            }
        }
        let all: Vec<&str> = parts
            .inputs
            .iter()
            .chain(&parts.outputs)
            .map(|v| v.name.as_str())
            .collect();
        for (k, name) in all.iter().enumerate() {
            if all[..k].contains(name) {
                let ni = parts.inputs.len();
                let path = if k < ni {
                    format!("inputs[{k}].name")
                } else {
                    format!("outputs[{}].name", k - ni)
                };
                return Err(Error::invalid(
                    path,
                    format!("duplicate variable name `{name}`; names must be unique"),
                ));
            }
        }
        for (k, &v) in parts.no_rule_output.iter().enumerate() {
            crate::error::require_finite(&format!("outputs[{k}].no_rule_output"), v)?;
        }
        for (r, rule) in parts.rules.iter().enumerate() {
            if !(rule.weight.is_finite() && (0.0..=1.0).contains(&rule.weight)) {
                return Err(Error::invalid(
                    format!("rules[{r}].weight"),
                    format!("must be a number from 0 to 1, got {}", rule.weight),
                ));
            }
            if rule.antecedents.is_empty() || rule.consequents.is_empty() {
                return Err(Error::invalid(
                    format!("rules[{r}]"),
                    "a rule needs at least one input term and one output term",
                ));
            }
            let bad_in = rule
                .antecedents
                .iter()
                .any(|&(v, t)| parts.inputs.get(v).is_none_or(|var| t >= var.terms.len()));
            let bad_out = rule
                .consequents
                .iter()
                .any(|&(v, t)| parts.outputs.get(v).is_none_or(|var| t >= var.terms.len()));
            if bad_in || bad_out {
                return Err(Error::invalid(
                    format!("rules[{r}]"),
                    "refers to a variable or term index that does not exist",
                ));
            }
        }
        let mut in_offset = Vec::with_capacity(parts.inputs.len());
        let mut n = 0;
        for v in &parts.inputs {
            in_offset.push(n);
            n += v.terms.len();
        }
        let mu = vec![0.0; n];
        let mut out_offset = Vec::with_capacity(parts.outputs.len());
        let mut n = 0;
        for v in &parts.outputs {
            out_offset.push(n);
            n += v.terms.len();
        }
        let level = vec![0.0; n];
        let cache: Vec<OutputCache> = parts
            .outputs
            .iter()
            .map(|v| {
                let (lo, hi) = v.universe;
                let x = grid(lo, hi, parts.points);
                let mut samples = Vec::with_capacity(v.terms.len() * x.len());
                let mut nonzero = Vec::with_capacity(v.terms.len());
                for t in &v.terms {
                    let start = samples.len();
                    samples.extend(x.iter().map(|&xi| t.mf.eval(xi)));
                    let s = &samples[start..];
                    let first = s.iter().position(|&m| m > 0.0).unwrap_or(s.len());
                    let last = s.iter().rposition(|&m| m > 0.0).unwrap_or(0);
                    nonzero.push((first, last));
                }
                let sup = v.terms.iter().map(|t| t.mf.sup_on(lo, hi)).collect();
                OutputCache {
                    x,
                    samples,
                    nonzero,
                    sup,
                }
            })
            .collect();
        let max_terms = parts
            .outputs
            .iter()
            .map(|v| v.terms.len())
            .max()
            .unwrap_or(0);
        Ok(Fis {
            agg: vec![0.0; parts.points],
            spans: Vec::with_capacity(max_terms),
            parts,
            in_offset,
            out_offset,
            cache,
            mu,
            level,
        })
    }

    /// The FIS's name (`name` in the file, or empty).
    pub fn name(&self) -> &str {
        &self.parts.name
    }

    /// The file's `description` (or empty).
    pub fn description(&self) -> &str {
        &self.parts.description
    }

    pub fn inputs(&self) -> &[Variable] {
        &self.parts.inputs
    }

    pub fn outputs(&self) -> &[Variable] {
        &self.parts.outputs
    }

    pub fn rules(&self) -> &[Rule] {
        &self.parts.rules
    }

    pub fn input_names(&self) -> Vec<&str> {
        self.parts.inputs.iter().map(|v| v.name.as_str()).collect()
    }

    pub fn output_names(&self) -> Vec<&str> {
        self.parts.outputs.iter().map(|v| v.name.as_str()).collect()
    }

    /// Universe `(min, max)` of input `k`, or `None` if there is no such input.
    pub fn input_universe(&self, k: usize) -> Option<(f64, f64)> {
        self.parts.inputs.get(k).map(|v| v.universe)
    }

    /// Universe `(min, max)` of output `k`, or `None` if there is no such output.
    pub fn output_universe(&self, k: usize) -> Option<(f64, f64)> {
        self.parts.outputs.get(k).map(|v| v.universe)
    }

    /// Value returned for output `k` when no rule fires.
    pub fn no_rule_output(&self, k: usize) -> Option<f64> {
        self.parts.no_rule_output.get(k).copied()
    }

    pub fn and_operator(&self) -> AndOperator {
        self.parts.and
    }

    pub fn defuzzification(&self) -> Defuzzification {
        self.parts.defuzzification
    }

    /// Switches the defuzzification method (cheap: the grids do not change).
    pub fn set_defuzzification(&mut self, method: Defuzzification) {
        self.parts.defuzzification = method;
    }

    /// Number of grid points for the centroid and bisector.
    pub fn points(&self) -> usize {
        self.parts.points
    }

    /// Evaluates the FIS: `inputs` in the order of [`Fis::inputs`], results written to
    /// `outputs` in the order of [`Fis::outputs`]. Inputs are clamped to their universe
    /// (±∞ too); a NaN input is an error. Allocates nothing unless it fails.
    pub fn eval(&mut self, inputs: &[f64], outputs: &mut [f64]) -> Result<()> {
        let p = &self.parts;
        if inputs.len() != p.inputs.len() || outputs.len() != p.outputs.len() {
            return Err(Error::invalid(
                "eval",
                format!(
                    "this FIS takes {} inputs ({}) and gives {} outputs ({}), got {} and {}",
                    p.inputs.len(),
                    names_list(&p.inputs),
                    p.outputs.len(),
                    names_list(&p.outputs),
                    inputs.len(),
                    outputs.len()
                ),
            ));
        }
        // Fuzzify.
        for (k, (var, &x)) in p.inputs.iter().zip(inputs).enumerate() {
            if x.is_nan() {
                return Err(Error::invalid(
                    format!("input `{}`", var.name),
                    "must be a number, got NaN",
                ));
            }
            let x = x.clamp(var.universe.0, var.universe.1);
            let mu = &mut self.mu[self.in_offset[k]..self.in_offset[k] + var.terms.len()];
            for (m, t) in mu.iter_mut().zip(&var.terms) {
                *m = t.mf.eval(x);
            }
        }
        // Fire: the clip level of each output term is the largest firing strength among
        // the rules that conclude it (min implication + max aggregation collapse to this).
        self.level.fill(0.0);
        for rule in &p.rules {
            let mut s = 1.0_f64;
            for &(v, t) in &rule.antecedents {
                let m = self.mu[self.in_offset[v] + t];
                s = match p.and {
                    AndOperator::Min => s.min(m),
                    AndOperator::Product => s * m,
                };
            }
            let s = rule.weight * s;
            if s > 0.0 {
                for &(v, t) in &rule.consequents {
                    let l = &mut self.level[self.out_offset[v] + t];
                    *l = l.max(s);
                }
            }
        }
        // Defuzzify.
        for (o, out) in outputs.iter_mut().enumerate() {
            let var = &p.outputs[o];
            let levels = &self.level[self.out_offset[o]..self.out_offset[o] + var.terms.len()];
            let value = match p.defuzzification {
                Defuzzification::Centroid | Defuzzification::Bisector => {
                    let c = &self.cache[o];
                    aggregate(c, levels, &mut self.agg);
                    if p.defuzzification == Defuzzification::Centroid {
                        centroid(&c.x, &self.agg)
                    } else {
                        bisector(&c.x, &self.agg)
                    }
                }
                method => of_maximum(method, var, &self.cache[o].sup, levels, &mut self.spans),
            };
            *out = value.unwrap_or(p.no_rule_output[o]);
        }
        Ok(())
    }

    /// Evaluates with named inputs (every input exactly once) and returns the outputs by
    /// name. Allocates; use [`Fis::eval`] in loops.
    pub fn eval_named(&mut self, inputs: &BTreeMap<String, f64>) -> Result<BTreeMap<String, f64>> {
        let allowed = names_list(&self.parts.inputs);
        for name in inputs.keys() {
            if !self.parts.inputs.iter().any(|v| v.name == *name) {
                return Err(Error::invalid(
                    format!("input `{name}`"),
                    format!("no such input; allowed: {allowed}"),
                ));
            }
        }
        let mut x = Vec::with_capacity(self.parts.inputs.len());
        for v in &self.parts.inputs {
            match inputs.get(&v.name) {
                Some(&value) => x.push(value),
                None => {
                    return Err(Error::invalid(
                        format!("input `{}`", v.name),
                        format!("missing; every input needs a value: {allowed}"),
                    ))
                }
            }
        }
        let mut y = vec![0.0; self.parts.outputs.len()];
        self.eval(&x, &mut y)?;
        Ok(self
            .parts
            .outputs
            .iter()
            .zip(y)
            .map(|(v, y)| (v.name.clone(), y))
            .collect())
    }
}

/// agg(xᵢ) = maxₜ min(levelₜ, μₜ(xᵢ)) over the terms that fired.
fn aggregate(c: &OutputCache, levels: &[f64], agg: &mut [f64]) {
    agg.fill(0.0);
    let n = c.x.len();
    for (t, &l) in levels.iter().enumerate() {
        let (first, last) = c.nonzero[t];
        if l <= 0.0 || first > last {
            continue;
        }
        let s = &c.samples[t * n + first..=t * n + last];
        for (a, &m) in agg[first..=last].iter_mut().zip(s) {
            *a = a.max(m.min(l));
        }
    }
}

/// Trapezoidal-rule centroid on a uniform grid; `None` when the area is zero. The sums
/// add the grid points in pairs from both ends (x[i] with x[n−1−i]), so that a mirrored
/// set on a symmetric grid gives exactly the negated centroid (an odd controller stays
/// exactly odd, and gives exactly 0 where it should).
fn centroid(x: &[f64], mu: &[f64]) -> Option<f64> {
    let n = mu.len();
    let w = |i: usize| if i == 0 || i + 1 == n { 0.5 } else { 1.0 };
    let mut den = 0.0;
    let mut num = 0.0;
    for i in 0..n / 2 {
        let j = n - 1 - i;
        let (a, b) = (w(i) * mu[i], w(j) * mu[j]);
        den += a + b;
        num += a * x[i] + b * x[j];
    }
    if n % 2 == 1 {
        let m = n / 2;
        den += mu[m];
        num += mu[m] * x[m];
    }
    (den > 0.0).then(|| (num / den).clamp(x[0], x[n - 1]))
}

/// The smallest x where the area under the piecewise-linear μ reaches half the total.
fn bisector(x: &[f64], mu: &[f64]) -> Option<f64> {
    let n = mu.len();
    let total: f64 = (0..n - 1).map(|j| 0.5 * (mu[j] + mu[j + 1])).sum();
    if total <= 0.0 {
        return None;
    }
    let half = 0.5 * total;
    let mut acc = 0.0;
    for j in 0..n - 1 {
        let seg = 0.5 * (mu[j] + mu[j + 1]);
        if acc + seg >= half && seg > 0.0 {
            // Area over [x_j, x_j + t h] with μ linear: μ_j t + d t²/2 = r (units of h).
            let r = (half - acc).max(0.0);
            let (m0, d) = (mu[j], mu[j + 1] - mu[j]);
            let den = m0 + (m0 * m0 + 2.0 * d * r).max(0.0).sqrt();
            let t = if den > 0.0 {
                (2.0 * r / den).clamp(0.0, 1.0)
            } else {
                0.0
            };
            return Some(x[j] + t * (x[j + 1] - x[j]));
        }
        acc += seg;
    }
    Some(x[n - 1])
}

/// MOM / SOM / LOM in closed form. The aggregated set's maximum H is the largest
/// min(levelₜ, sup μₜ); the set where it is reached is the union, over the terms that
/// reach it, of their superlevel sets {μₜ ≥ H} within the universe. MOM is the mean of
/// that set (each interval weighted by its length; the mean of the points when it is a
/// set of isolated points).
fn of_maximum(
    method: Defuzzification,
    var: &Variable,
    sup: &[f64],
    levels: &[f64],
    spans: &mut Vec<(f64, f64)>,
) -> Option<f64> {
    let (lo, hi) = var.universe;
    let mut h = 0.0_f64;
    for (t, &l) in levels.iter().enumerate() {
        if l > 0.0 {
            h = h.max(l.min(sup[t]));
        }
    }
    if h <= 0.0 {
        return None;
    }
    spans.clear();
    for (t, &l) in levels.iter().enumerate() {
        if l > 0.0 && l.min(sup[t]) >= h {
            let (a, b) = var.terms[t].mf.superlevel(h);
            let (a2, b2) = (a.max(lo), b.min(hi));
            spans.push(if a2 <= b2 {
                (a2, b2)
            } else if b < lo {
                (lo, lo)
            } else {
                (hi, hi)
            });
        }
    }
    match method {
        Defuzzification::Som => spans.iter().map(|s| s.0).reduce(f64::min),
        Defuzzification::Lom => spans.iter().map(|s| s.1).reduce(f64::max),
        _ => {
            spans.sort_unstable_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
            let tiny = 1e-12 * (hi - lo);
            // Union of the intervals (merged in place), then length-weighted mean.
            let (mut len, mut moment) = (0.0, 0.0);
            let (mut pts, mut pt_sum, mut last_pt) = (0usize, 0.0, f64::NAN);
            let mut cur: Option<(f64, f64)> = None;
            let mut close = |c: (f64, f64)| {
                if c.1 - c.0 > tiny {
                    len += c.1 - c.0;
                    moment += 0.5 * (c.0 + c.1) * (c.1 - c.0);
                } else {
                    let p = 0.5 * (c.0 + c.1);
                    if p != last_pt {
                        pts += 1;
                        pt_sum += p;
                        last_pt = p;
                    }
                }
            };
            for &s in spans.iter() {
                cur = match cur {
                    Some(c) if s.0 <= c.1 => Some((c.0, c.1.max(s.1))),
                    Some(c) => {
                        close(c);
                        Some(s)
                    }
                    None => Some(s),
                };
            }
            if let Some(c) = cur {
                close(c);
            }
            if len > 0.0 {
                Some(moment / len)
            } else if pts > 0 {
                Some(pt_sum / pts as f64)
            } else {
                None
            }
        }
    }
}
