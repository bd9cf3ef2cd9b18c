//! Metric expressions of an optimisation: objectives such as
//! `body.heave_acc.wk_rms + 0.5 * corner_mean.tire_force.rel_rms` and constraints such as
//! `wheel.travel.peak <= 0.08`, over the metric names of docs/outputs.md.
//!
//! Grammar: `expr := term (("+" | "-") term)*`, `term := unary (("*" | "/") unary)*`,
//! `unary := "-" unary | atom`, `atom := number | metric | func "(" expr ("," expr)* ")" |
//! "(" expr ")"`, with `func` one of `abs`, `sqrt`, `min`, `max`; a metric name is letters,
//! digits, `_` and `.`, starting with a letter. A constraint is `expr <= expr` or
//! `expr >= expr`.

use crate::error::{Error, Result};
use std::collections::BTreeMap;

/// A parsed expression.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    Number(f64),
    Metric(String),
    Neg(Box<Expr>),
    Binary(char, Box<Expr>, Box<Expr>),
    Call(String, Vec<Expr>),
}

/// `lhs <= rhs` or `lhs >= rhs`, as written: violated by how far the expression side
/// is past the bound, divided by the magnitude of the side that is a constant (the
/// bound), so that constraints in different units add up.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    pub text: String,
    pub lhs: Expr,
    pub rhs: Expr,
    /// `>=` rather than `<=`.
    pub at_least: bool,
}

const FUNCTIONS: [&str; 4] = ["abs", "sqrt", "min", "max"];

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
    at: &'a str,
    text: &'a str,
}

impl<'a> Parser<'a> {
    fn err(&self, what: &str) -> Error {
        Error::invalid(
            self.at,
            format!(
                "`{}`: {what} at character {} (expressions take metric names, numbers, + - * /, parentheses and {})",
                self.text,
                self.i + 1,
                FUNCTIONS.join(", ")
            ),
        )
    }
    fn skip(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }
    fn peek(&mut self) -> Option<u8> {
        self.skip();
        self.s.get(self.i).copied()
    }
    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    fn expr(&mut self) -> Result<Expr> {
        let mut e = self.term()?;
        while let Some(op @ (b'+' | b'-')) = self.peek() {
            self.i += 1;
            e = Expr::Binary(op as char, Box::new(e), Box::new(self.term()?));
        }
        Ok(e)
    }
    fn term(&mut self) -> Result<Expr> {
        let mut e = self.unary()?;
        while let Some(op @ (b'*' | b'/')) = self.peek() {
            self.i += 1;
            e = Expr::Binary(op as char, Box::new(e), Box::new(self.unary()?));
        }
        Ok(e)
    }
    fn unary(&mut self) -> Result<Expr> {
        if self.eat(b'-') {
            return Ok(Expr::Neg(Box::new(self.unary()?)));
        }
        self.atom()
    }
    fn atom(&mut self) -> Result<Expr> {
        match self.peek() {
            Some(b'(') => {
                self.i += 1;
                let e = self.expr()?;
                if !self.eat(b')') {
                    return Err(self.err("expected `)`"));
                }
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => {
                let start = self.i;
                while self.i < self.s.len()
                    && (self.s[self.i].is_ascii_digit() || self.s[self.i] == b'.')
                {
                    self.i += 1;
                }
                if self.i < self.s.len() && matches!(self.s[self.i], b'e' | b'E') {
                    self.i += 1;
                    if self.i < self.s.len() && matches!(self.s[self.i], b'+' | b'-') {
                        self.i += 1;
                    }
                    while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                        self.i += 1;
                    }
                }
                let t = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
                t.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .map(Expr::Number)
                    .ok_or_else(|| self.err(&format!("`{t}` is not a number")))
            }
            Some(c) if c.is_ascii_alphabetic() => {
                let start = self.i;
                while self.i < self.s.len()
                    && (self.s[self.i].is_ascii_alphanumeric()
                        || matches!(self.s[self.i], b'_' | b'.'))
                {
                    self.i += 1;
                }
                let name = String::from_utf8_lossy(&self.s[start..self.i]).to_string();
                if self.peek() == Some(b'(') {
                    if !FUNCTIONS.contains(&name.as_str()) {
                        return Err(self.err(&format!("`{name}` is not a function")));
                    }
                    self.i += 1;
                    let mut args = vec![self.expr()?];
                    while self.eat(b',') {
                        args.push(self.expr()?);
                    }
                    if !self.eat(b')') {
                        return Err(self.err("expected `)` or `,`"));
                    }
                    let want = if matches!(name.as_str(), "abs" | "sqrt") {
                        1
                    } else {
                        2
                    };
                    if (want == 1 && args.len() != 1) || (want == 2 && args.len() < 2) {
                        return Err(self.err(&format!(
                            "`{name}` takes {}",
                            if want == 1 {
                                "one argument"
                            } else {
                                "two or more arguments"
                            }
                        )));
                    }
                    return Ok(Expr::Call(name, args));
                }
                if name.ends_with('.') {
                    return Err(self.err(&format!("`{name}` ends with a dot")));
                }
                Ok(Expr::Metric(name))
            }
            Some(_) => Err(self.err("unexpected character")),
            None => Err(self.err("unexpected end")),
        }
    }
}

fn parser<'a>(text: &'a str, at: &'a str) -> Parser<'a> {
    Parser {
        s: text.as_bytes(),
        i: 0,
        at,
        text,
    }
}

impl Expr {
    /// Parses `text`; errors name the key `at`.
    pub fn parse(text: &str, at: &str) -> Result<Self> {
        let mut p = parser(text, at);
        let e = p.expr()?;
        if p.peek().is_some() {
            return Err(p.err("unexpected text"));
        }
        Ok(e)
    }

    /// The metric names it reads, in order of appearance.
    pub fn metrics(&self) -> Vec<String> {
        let mut out = Vec::new();
        self.collect(&mut out);
        out
    }

    fn collect(&self, out: &mut Vec<String>) {
        match self {
            Expr::Number(_) => {}
            Expr::Metric(m) => {
                if !out.contains(m) {
                    out.push(m.clone());
                }
            }
            Expr::Neg(e) => e.collect(out),
            Expr::Binary(_, a, b) => {
                a.collect(out);
                b.collect(out);
            }
            Expr::Call(_, args) => args.iter().for_each(|a| a.collect(out)),
        }
    }

    /// The value on one run's metrics; `None` when a metric is missing (a failed run).
    pub fn eval(&self, m: &BTreeMap<String, f64>) -> Option<f64> {
        Some(match self {
            Expr::Number(v) => *v,
            Expr::Metric(n) => *m.get(n)?,
            Expr::Neg(e) => -e.eval(m)?,
            Expr::Binary(op, a, b) => {
                let (a, b) = (a.eval(m)?, b.eval(m)?);
                match op {
                    '+' => a + b,
                    '-' => a - b,
                    '*' => a * b,
                    _ => a / b,
                }
            }
            Expr::Call(f, args) => {
                let v: Vec<f64> = args.iter().map(|a| a.eval(m)).collect::<Option<_>>()?;
                match f.as_str() {
                    "abs" => v[0].abs(),
                    "sqrt" => v[0].sqrt(),
                    "min" => v.iter().copied().fold(f64::INFINITY, f64::min),
                    _ => v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                }
            }
        })
    }
}

impl Constraint {
    /// Parses `lhs <= rhs` or `lhs >= rhs`.
    pub fn parse(text: &str, at: &str) -> Result<Self> {
        let (l, r, at_least) = if let Some((l, r)) = text.split_once("<=") {
            (l, r, false)
        } else if let Some((l, r)) = text.split_once(">=") {
            (l, r, true)
        } else {
            return Err(Error::invalid(
                at,
                format!("`{text}` is not a constraint; write `expression <= value` or `expression >= value`"),
            ));
        };
        Ok(Self {
            text: text.trim().to_string(),
            lhs: Expr::parse(l, at)?,
            rhs: Expr::parse(r, at)?,
            at_least,
        })
    }

    /// How far it is violated, relative to the constant side's magnitude (absolute when
    /// neither side is a nonzero constant); 0 when satisfied, NaN when a side is NaN (a
    /// failed evaluation), `None` when a metric is missing.
    pub fn violation(&self, m: &BTreeMap<String, f64>) -> Option<f64> {
        let (l, r) = (self.lhs.eval(m)?, self.rhs.eval(m)?);
        let past = if self.at_least { r - l } else { l - r };
        let scale = match (&self.rhs, &self.lhs) {
            (Expr::Number(b), _) | (_, Expr::Number(b)) if *b != 0.0 => b.abs(),
            _ => 1.0,
        };
        Some(if past.is_nan() {
            f64::NAN
        } else {
            past.max(0.0) / scale
        })
    }

    /// The metric names it reads.
    pub fn metrics(&self) -> Vec<String> {
        let mut v = self.lhs.metrics();
        for m in self.rhs.metrics() {
            if !v.contains(&m) {
                v.push(m);
            }
        }
        v
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn m() -> BTreeMap<String, f64> {
        BTreeMap::from([
            ("body.heave_acc.wk_rms".to_string(), 1.5),
            ("corner_mean.tire_force.rel_rms".to_string(), 0.2),
            ("wheel.travel.peak".to_string(), 0.09),
        ])
    }

    #[test]
    fn expressions_follow_precedence_and_name_metrics() {
        let e = Expr::parse(
            "body.heave_acc.wk_rms + 0.5 * corner_mean.tire_force.rel_rms",
            "o",
        )
        .unwrap();
        assert_eq!(e.eval(&m()), Some(1.5 + 0.5 * 0.2));
        assert_eq!(
            e.metrics(),
            ["body.heave_acc.wk_rms", "corner_mean.tire_force.rel_rms"]
        );
        let e = Expr::parse("-(1 - 2) * 3 / 2e0 + max(abs(-4), sqrt(9), 1)", "o").unwrap();
        assert_eq!(e.eval(&m()), Some(1.5 + 4.0));
        assert_eq!(Expr::parse("nope.metric", "o").unwrap().eval(&m()), None);
        for bad in ["1 +", "foo(1)", "(1", "a..", "1 2", "abs(1, 2)", "", "3 $"] {
            let e = Expr::parse(bad, "optimize.objective")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("optimize.objective: `"), "{bad}: {e}");
        }
    }

    #[test]
    fn constraints_measure_their_violation() {
        let c = Constraint::parse("wheel.travel.peak <= 0.08", "c").unwrap();
        assert!((c.violation(&m()).unwrap() - 0.01 / 0.08).abs() < 1e-14);
        let c = Constraint::parse("wheel.travel.peak >= 0.08", "c").unwrap();
        assert_eq!(c.violation(&m()), Some(0.0));
        // Measured from the bound, relative to the bound, whichever way round.
        let c = Constraint::parse("wheel.travel.peak >= 0.1", "c").unwrap();
        assert!((c.violation(&m()).unwrap() - 0.1).abs() < 1e-14);
        let c = Constraint::parse("0.1 <= wheel.travel.peak", "c").unwrap();
        assert!((c.violation(&m()).unwrap() - 0.1).abs() < 1e-14);
        let c = Constraint::parse("wheel.travel.peak - 0.2 >= 0", "c").unwrap();
        assert!((c.violation(&m()).unwrap() - 0.11).abs() < 1e-14);
        // A NaN is not a satisfied constraint.
        let c = Constraint::parse("sqrt(wheel.travel.peak - 1) <= 0.5", "c").unwrap();
        assert!(c.violation(&m()).unwrap().is_nan());
        assert!(Constraint::parse("wheel.travel.peak < 0.08", "c").is_err());
    }
}
