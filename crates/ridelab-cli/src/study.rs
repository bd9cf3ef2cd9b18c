//! Many runs of one trip: loading study files, running configurations in parallel with a
//! progress bar, collecting metric tables.

use crate::commands::run::{execute, RunResult};
use crate::error::{CliError, CliResult};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use ridelab::scenario::{read_tree, Scenario};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Deserialises a study file with located errors.
pub fn load<T: serde::de::DeserializeOwned>(file: &Path) -> CliResult<T> {
    let f = file.display().to_string();
    let tree = read_tree(file).map_err(|e| CliError::new(&f, e))?;
    serde_path_to_error::deserialize::<_, T>(tree).map_err(|e| {
        let path = e.path().to_string();
        let msg = e.into_inner().to_string();
        CliError::new(
            &f,
            ridelab::Error::invalid(path, msg.replace(", expected one of", "; allowed:")),
        )
    })
}

/// One run of a study: a label, the scenario file and its overrides.
#[derive(Debug, Clone)]
pub struct RunPlan {
    pub label: String,
    pub scenario: PathBuf,
    pub overrides: Vec<(String, toml::Value)>,
}

/// Builds every scenario first (so bad input fails before any simulation), then runs
/// them in parallel. Every run uses random stream 0 of its scenario's seed, so that all
/// configurations drive over the same random road (common random numbers).
pub fn run_all(plans: &[RunPlan]) -> CliResult<Vec<(Scenario, RunResult)>> {
    let mut scenarios = Vec::new();
    for p in plans {
        let f = p.scenario.display().to_string();
        let tree = read_tree(&p.scenario).map_err(|e| CliError::new(&f, e))?;
        let base = p
            .scenario
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let stem = p
            .scenario
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let s = Scenario::from_tree(tree, &base, &stem, &p.overrides, 0)
            .map_err(|e| CliError::new(format!("{f} (run `{}`)", p.label), e))?;
        scenarios.push(s);
    }
    let pb = ProgressBar::new(plans.len() as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed_precise} (eta {eta})")
    {
        pb.set_style(style);
    }
    let results: Vec<CliResult<RunResult>> = scenarios
        .par_iter()
        .zip(plans.par_iter())
        .map(|(s, p)| {
            let r = execute(s, &format!("{} (run `{}`)", p.scenario.display(), p.label));
            pb.inc(1);
            r
        })
        .collect();
    pb.finish_and_clear();
    let mut out = Vec::new();
    for (s, r) in scenarios.into_iter().zip(results) {
        out.push((s, r?));
    }
    Ok(out)
}

/// Union of metric names over runs, sorted.
pub fn metric_names(results: &[(Scenario, RunResult)]) -> Vec<String> {
    let set: BTreeSet<&String> = results.iter().flat_map(|(_, r)| r.metrics.keys()).collect();
    set.into_iter().cloned().collect()
}

/// Resolves `rel` against the directory of `file`.
pub fn beside(file: &Path, rel: &str) -> PathBuf {
    file.parent().unwrap_or(Path::new(".")).join(rel)
}

/// Real-time factor summary of a set of runs.
pub fn timing_line(results: &[(Scenario, RunResult)], wall: f64) -> String {
    let sim: f64 = results.iter().map(|(_, r)| r.recording.duration).sum();
    format!(
        "{} runs, {:.1} s simulated in {:.3} s wall (aggregate real-time factor {:.0} on {} threads)",
        results.len(),
        sim,
        wall,
        sim / wall.max(1e-12),
        rayon::current_num_threads()
    )
}
