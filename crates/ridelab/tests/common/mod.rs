//! Shared helpers for the integration tests.
#![allow(dead_code)]

use ridelab::scenario::Scenario;
use std::path::{Path, PathBuf};

pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// Reads a CSV with a header into (names, columns).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("fixture readable");
    let mut lines = text.lines();
    let names: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols = vec![Vec::new(); names.len()];
    for l in lines {
        for (k, v) in l.split(',').enumerate() {
            cols[k].push(v.parse::<f64>().expect("number"));
        }
    }
    (names, cols)
}

/// A scenario from TOML text (relative files resolve against the repository root).
pub fn scenario(text: &str) -> Scenario {
    let tree = ridelab::scenario::parse_text(text).expect("valid TOML");
    Scenario::from_tree(tree, &repo_root(), "test", &[], 0)
        .unwrap_or_else(|e| panic!("scenario: {e}"))
}

pub fn scenario_err(text: &str) -> ridelab::Error {
    let tree = match ridelab::scenario::parse_text(text) {
        Ok(t) => t,
        Err(e) => return e,
    };
    match Scenario::from_tree(tree, &repo_root(), "test", &[], 0) {
        Ok(_) => panic!("scenario was accepted but should have been rejected"),
        Err(e) => e,
    }
}

/// The standard test road "bump-hole-A" starting at `start` m.
pub fn bump_hole_a(start: f64) -> String {
    format!("{{ type = \"bump-hole\", start = {start:?}, edge = 1.5, height = 0.1, bump_length = 3.0, gap = 6.0, depth = 0.1, hole_length = 3.0 }}")
}

pub fn max_abs_diff_rel_peak(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let d = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if peak > 0.0 {
        d / peak
    } else {
        d
    }
}

/// Every `.toml` under `dir`, recursively, in name order (the shipped studies).
pub fn tomls(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("studies/")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            tomls(&p, out);
        } else if p.extension().is_some_and(|e| e == "toml") {
            out.push(p);
        }
    }
}

/// Scenario overrides from `(key, value)` pairs, each value in TOML syntax (`"20.0"`,
/// `r#""rk4""#`, `"{ type = \"flat\" }"`), as `--set key=value` reads them.
pub fn overrides<'a>(
    set: impl IntoIterator<Item = (&'a str, &'a str)>,
) -> Vec<(String, toml::Value)> {
    set.into_iter()
        .map(|(k, v)| {
            let t: toml::Table = toml::from_str(&format!("v = {v}")).expect("TOML value");
            (k.to_string(), t["v"].clone())
        })
        .collect()
}

/// [`overrides`] from `key=value` strings.
pub fn overrides_kv(set: &[&str]) -> Vec<(String, toml::Value)> {
    overrides(set.iter().map(|kv| kv.split_once('=').expect("key=value")))
}
