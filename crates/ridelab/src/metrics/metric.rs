//! Metrics as data: each carries its name, its SI unit and its value, so that tables,
//! plots and bindings (Python) know what a number is without a hand-kept list.

use std::collections::BTreeMap;

/// One metric of a run, e.g. `body.heave_acc.wk_rms` in m/s^2.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    /// `<channel>.<stat>` (docs/outputs.md, metrics.json).
    pub name: String,
    /// SI unit, as channels.json writes units (`1` for a ratio).
    pub unit: String,
    pub value: f64,
}

/// The metrics of a run, ordered by name (the order of metrics.json).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Metrics {
    by_name: BTreeMap<String, (String, f64)>,
}

impl Metrics {
    /// Adds or replaces a metric.
    pub fn insert(&mut self, name: impl Into<String>, unit: impl Into<String>, value: f64) {
        self.by_name.insert(name.into(), (unit.into(), value));
    }
    /// The value of a metric.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.by_name.get(name).map(|(_, v)| *v)
    }
    /// The unit of a metric.
    pub fn unit(&self, name: &str) -> Option<&str> {
        self.by_name.get(name).map(|(u, _)| u.as_str())
    }
    pub fn contains(&self, name: &str) -> bool {
        self.by_name.contains_key(name)
    }
    pub fn len(&self) -> usize {
        self.by_name.len()
    }
    pub fn is_empty(&self) -> bool {
        self.by_name.is_empty()
    }
    /// Names in order.
    pub fn names(&self) -> impl Iterator<Item = &String> {
        self.by_name.keys()
    }
    /// Every metric, in name order.
    pub fn iter(&self) -> impl Iterator<Item = Metric> + '_ {
        self.by_name.iter().map(|(n, (u, v))| Metric {
            name: n.clone(),
            unit: u.clone(),
            value: *v,
        })
    }
    /// Name → value, the `metrics` object of metrics.json.
    pub fn values(&self) -> BTreeMap<String, f64> {
        self.by_name
            .iter()
            .map(|(n, (_, v))| (n.clone(), *v))
            .collect()
    }
}

/// `metrics["body.heave_acc.rms"]`, like a map; panics on a missing name (use `get`).
impl std::ops::Index<&str> for Metrics {
    type Output = f64;
    fn index(&self, name: &str) -> &f64 {
        match self.by_name.get(name) {
            Some((_, v)) => v,
            None => panic!("no metric `{name}`"),
        }
    }
}
