//! A numerical failure traced back to the input value that most likely caused it.
//!
//! A run that cannot step (step-size underflow), runs out of steps or diverges fails
//! inside the integrator, where no key is known. Every range check of the input has
//! passed by then, so the usual cause is a value that is allowed but extreme for double
//! precision: a damper coefficient of 1e300 N·s/m (time constant 1e-298 s), a matrix
//! entry of 1e300, a sector margin of 1e300. [`likely_cause`] looks for such values in
//! the trees the run was built from and names the most extreme one as the error's key,
//! keeping the integrator's own message. It is a diagnosis, not a rule: values are only
//! examined after a run failed, and a run with extreme values that succeeds is untouched.

use crate::error::Error;
use crate::scenario::path::{format, Segment};
use toml::Value;

/// Magnitudes beyond which a value in SI units is treated as extreme: 15 decades either
/// side of 1, past which sums with ordinary quantities lose every digit in double
/// precision (machine epsilon 2.2e-16).
pub const EXTREME_ABOVE: f64 = 1e15;
/// See [`EXTREME_ABOVE`].
pub const EXTREME_BELOW: f64 = 1e-15;

/// The floating-point leaves of `tree` with 0 < |v| < [`EXTREME_BELOW`] or
/// |v| > [`EXTREME_ABOVE`], most extreme (in decades from 1) first, as (path, value).
/// Integers are not examined (seeds are legitimately large).
pub fn extreme_values(tree: &Value) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    let mut path = Vec::new();
    walk(tree, &mut path, &mut out);
    out.sort_by(|a, b| decades(b.1).total_cmp(&decades(a.1)));
    out
}

fn decades(v: f64) -> f64 {
    v.abs().log10().abs()
}

fn walk(v: &Value, path: &mut Vec<Segment>, out: &mut Vec<(String, f64)>) {
    match v {
        Value::Float(x) => {
            let a = x.abs();
            if a.is_finite() && a > 0.0 && !(EXTREME_BELOW..=EXTREME_ABOVE).contains(&a) {
                out.push((format(path), *x));
            }
        }
        Value::Table(t) => {
            for (k, x) in t {
                path.push(Segment::Key(k.clone()));
                walk(x, path, out);
                path.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(Segment::Index(i));
                walk(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

/// `e` itself unless it is a numerical failure of a run (integrator or divergence) and
/// one of `trees` holds an extreme value ([`extreme_values`]): then
/// [`Error::LikelyCause`] at the most extreme value's key, which keeps the failure and
/// lists any other extreme values. It stays a failure of the run (Python's
/// `SimulationError`), now located at a key.
pub fn likely_cause(e: Error, trees: &[&Value]) -> Error {
    if !matches!(e, Error::Integrator(_) | Error::Diverged { .. }) {
        return e;
    }
    let mut all: Vec<(String, f64)> = trees.iter().flat_map(|t| extreme_values(t)).collect();
    all.sort_by(|a, b| decades(b.1).total_cmp(&decades(a.1)));
    let Some((key, value)) = all.first().cloned() else {
        return e;
    };
    let others: Vec<String> = all
        .iter()
        .skip(1)
        .take(3)
        .map(|(k, v)| format!("{k} = {}", crate::number::format(*v)))
        .collect();
    let also = if others.is_empty() {
        String::new()
    } else {
        format!(" (also extreme: {})", others.join(", "))
    };
    Error::LikelyCause {
        path: key,
        value,
        inner: Box::new(e),
        also,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn tree(s: &str) -> Value {
        Value::Table(s.parse::<toml::Table>().unwrap())
    }

    #[test]
    fn extreme_values_are_found_by_path_most_extreme_first() {
        let t = tree(
            "seed = 12345678901234567\n[a]\nb = 1e300\nc = [1.0, 1e-20]\n[a.\"x.y\"]\nz = -1e16\nok = 1e15\n",
        );
        let v = extreme_values(&t);
        let keys: Vec<&str> = v.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["a.b", "a.c[1]", "a.\"x.y\".z"]);
    }

    #[test]
    fn only_numerical_failures_are_traced_and_only_to_extreme_values() {
        let t = tree("[vehicle]\ncoefficient = 1e300\nmass = 1e-300\n");
        let e = likely_cause(
            Error::Integrator("step size underflow (h = 1e-15 s) at t = 0 s".into()),
            &[&t],
        );
        let message = e.to_string();
        let Error::LikelyCause { path, inner, .. } = e else {
            panic!("not traced: {message}")
        };
        assert!(
            path == "vehicle.coefficient" || path == "vehicle.mass",
            "{path}"
        );
        assert!(matches!(*inner, Error::Integrator(_)));
        assert!(message.contains("step size underflow"), "{message}");
        assert!(message.contains("also extreme"), "{message}");
        // Not a numerical failure: untouched.
        let other = Error::invalid("x", "bad");
        assert_eq!(likely_cause(other.clone(), &[&t]), other);
        // No extreme value: untouched.
        let plain = tree("[vehicle]\nmass = 300.0\n");
        let e = Error::Integrator("too many steps".into());
        assert_eq!(likely_cause(e.clone(), &[&plain]), e);
    }
}
