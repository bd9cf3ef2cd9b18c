//! A list of runs, built first and then executed in parallel.

use super::run::{execute, RunResult};
use crate::error::Result;
use crate::scenario::{read_tree, Scenario};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// One run of a study: a label, the scenario file and its overrides by parameter path.
#[derive(Debug, Clone)]
pub struct RunPlan {
    pub label: String,
    pub scenario: PathBuf,
    pub overrides: Vec<(String, toml::Value)>,
    /// Where the study file asks for this run: the study file and its keys (e.g.
    /// `parameter[0].factors[3]`, `config[2]`), so that a run the scenario refuses is
    /// traced back to the line the user wrote. `None` for a plan made in code.
    pub origin: Option<(PathBuf, String)>,
}

impl RunPlan {
    /// Where errors of this run are located: `SCENARIO (run `label`)`, preceded by the
    /// study file and its keys when the run comes from one
    /// (`STUDY: parameter[0].factors[3] (run `label`): SCENARIO`).
    fn place(&self) -> String {
        match &self.origin {
            Some((study, keys)) => format!(
                "{}: {keys} (run `{}`): {}",
                study.display(),
                self.label,
                self.scenario.display()
            ),
            None => format!("{} (run `{}`)", self.scenario.display(), self.label),
        }
    }

    /// Reads, expands and validates the run's scenario. Every run uses random stream 0
    /// of its scenario's seed, so that all runs drive over the same random road (common
    /// random numbers).
    pub fn build(&self) -> Result<Scenario> {
        let f = self.scenario.display().to_string();
        let tree = read_tree(&self.scenario).map_err(|e| e.in_file(&f))?;
        let base = self
            .scenario
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let stem = self
            .scenario
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        // Every study run is held in memory: refuse one too long to hold before any runs.
        Scenario::from_tree(tree, &base, &stem, &self.overrides, 0)
            .and_then(|s| s.recorded_samples().map(|_| s))
            .map_err(|e| e.in_file(&self.place()))
    }
}

/// Builds every scenario first (so bad input fails before any simulation), then runs
/// them in parallel; `on_done` is called after each run (a progress bar). Results are in
/// plan order whatever the thread count.
pub fn run_all(
    plans: &[RunPlan],
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<(Scenario, RunResult)>> {
    use rayon::prelude::*;
    let scenarios = plans
        .iter()
        .map(RunPlan::build)
        .collect::<Result<Vec<_>>>()?;
    let results: Vec<Result<RunResult>> = scenarios
        .par_iter()
        .zip(plans.par_iter())
        .map(|(s, p)| {
            let r = execute(s).map_err(|e| e.in_file(&p.place()));
            on_done();
            r
        })
        .collect();
    scenarios
        .into_iter()
        .zip(results)
        .map(|(s, r)| r.map(|r| (s, r)))
        .collect()
}

/// Union of metric names over runs, sorted.
pub fn metric_names(results: &[(Scenario, RunResult)]) -> Vec<String> {
    let set: BTreeSet<&String> = results
        .iter()
        .flat_map(|(_, r)| r.metrics.names())
        .collect();
    set.into_iter().cloned().collect()
}
