//! Running an optimisation: the method asks for points, the driver evaluates each as a
//! run of the batch plan (in parallel within a generation), journals every evaluation
//! and tells the method their fitness.
//!
//! Resuming is replay: the methods are deterministic given their seed, so a restarted
//! optimisation asks for the same points in the same order, and every evaluation the
//! journal holds (same index, same parameter values to the bit) is taken from it instead
//! of run again. A killed optimisation therefore continues where it stopped and ends
//! exactly as an uninterrupted one, and with a larger `max_evaluations` goes on past
//! where the journal ends (the baseline is run 0 and evaluation k is run k + 1, so no
//! index depends on the budget).

use super::cmaes::{CmaEs, CmaEsSettings};
use super::fitness::{pareto_front, Fitness};
use super::nelder_mead::{NelderMead, NelderMeadSettings};
use super::nsga2::Nsga2;
use super::plan::{MethodName, OptimizePlan};
use super::Method;
use crate::error::{Error, Result};
use crate::study::batch::journal::RunRecord;
use crate::study::batch::{run_with, BatchPlan, BatchResult, RunOutcome, Session};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// Evaluates runs (index, parameter values) of a plan somewhere (a Ray cluster, say);
/// the outcomes in any order.
pub type Evaluator<'a> =
    dyn Fn(&BatchPlan, &[(u64, Vec<f64>)]) -> Result<Vec<RunOutcome>> + Sync + 'a;

/// How an optimisation runs.
pub struct OptimizeOptions<'a> {
    /// Journal of evaluations (created or replayed); `None` keeps them in memory.
    pub journal: Option<&'a Path>,
    /// Set from another thread to stop after the generation under way.
    pub stop: &'a AtomicBool,
    /// Called after each generation with (evaluations so far, budget, best objective so
    /// far (the first objective), generation).
    pub on_progress: &'a (dyn Fn(u64, u64, Option<f64>, u64) + Sync),
    /// Evaluates a generation elsewhere; `None` runs it on this machine's threads.
    pub evaluate: Option<&'a Evaluator<'a>>,
}

/// A finished optimisation.
#[derive(Debug, Clone)]
pub struct OptimizeResult {
    /// Every evaluation as a batch row, in run order: run 0 is the baseline (when there is
    /// one), run k + 1 the method's evaluation k.
    pub evaluations: BatchResult,
    /// The fitness of each row.
    pub fitness: Vec<Fitness>,
    /// Row of the best evaluation by Deb's rules on the first objective (None if every
    /// evaluation failed).
    pub best: Option<usize>,
    /// Rows of the feasible evaluations no other evaluation dominates (multi-objective:
    /// the Pareto front, sorted by the first objective; single: the best).
    pub front: Vec<usize>,
    /// Row of the base scenario's own design, when its values lie within the bounds.
    pub baseline: Option<usize>,
    /// Generations told to the method.
    pub generations: u64,
    /// Why it ended.
    pub termination: String,
    /// Whether a stop request ended it early.
    pub stopped: bool,
}

impl OptimizeResult {
    /// The metrics of row `row` by name.
    pub fn metrics_of(&self, row: usize) -> BTreeMap<String, f64> {
        metric_map(&self.evaluations.metrics, &self.evaluations.rows[row])
    }
}

fn metric_map(columns: &[(String, String)], r: &RunRecord) -> BTreeMap<String, f64> {
    match &r.metrics {
        Some(m) => columns
            .iter()
            .zip(m)
            .filter_map(|((n, _), v)| v.map(|v| (n.clone(), v)))
            .collect(),
        None => BTreeMap::new(),
    }
}

impl OptimizePlan {
    /// The fitness of a row: objectives evaluated on its metrics, and the sum of the
    /// constraints' violations, each relative to its bound's magnitude
    /// ([`Constraint::violation`](super::expr::Constraint::violation)); a NaN anywhere
    /// makes it a failed evaluation.
    pub fn fitness(&self, columns: &[(String, String)], r: &RunRecord) -> Fitness {
        let k = self.objectives.len();
        if r.error.is_some() {
            return Fitness::failed(k);
        }
        let m = metric_map(columns, r);
        let objectives: Option<Vec<f64>> =
            self.objectives.iter().map(|(_, e)| e.eval(&m)).collect();
        let mut violation = 0.0;
        for c in &self.constraints {
            let Some(v) = c.violation(&m) else {
                return Fitness::failed(k);
            };
            violation += v;
        }
        match objectives {
            Some(o) => Fitness::new(o, violation),
            None => Fitness::failed(k),
        }
    }

    /// Checks, once the metric names are known, that every expression reads metrics
    /// the runs report.
    fn check_names(&self, columns: &[(String, String)]) -> Result<()> {
        let known = |n: &str| columns.iter().any(|(c, _)| c == n);
        let named = self
            .objectives
            .iter()
            .enumerate()
            .map(|(k, (_, e))| {
                let at = if self.objectives.len() == 1 {
                    "optimize.objective".to_string()
                } else {
                    format!("optimize.objectives[{k}]")
                };
                (at, e.metrics())
            })
            .chain(
                self.constraints
                    .iter()
                    .enumerate()
                    .map(|(k, c)| (format!("optimize.constraints[{k}]"), c.metrics())),
            );
        for (at, names) in named {
            if let Some(n) = names.iter().find(|n| !known(n)) {
                return Err(Error::invalid(
                    at,
                    format!("`{n}` is not a metric of this scenario (docs/outputs.md lists them; metrics.json of a `ridelab run` shows them all)"),
                )
                .in_file(&self.batch.file.display().to_string()));
            }
        }
        Ok(())
    }

    fn method(&self) -> Box<dyn Method> {
        let o = &self.spec.optimize;
        let rng = crate::scenario::build::rng(self.batch.seed ^ OPTIMIZER_SALT, 0);
        match o.method {
            MethodName::CmaEs => Box::new(CmaEs::new(
                CmaEsSettings {
                    start: self.start(),
                    sigma0: o.step.unwrap_or(0.3),
                    population: o.population,
                    restarts: o.restarts.unwrap_or(4),
                    tol_x: o.tol_x.unwrap_or(1e-4),
                    tol_fun: o.tol_fun.unwrap_or(1e-9),
                },
                rng,
            )),
            MethodName::NelderMead => Box::new(NelderMead::new(NelderMeadSettings {
                start: self.start(),
                step: o.step.unwrap_or(0.1),
                tol_x: o.tol_x.unwrap_or(1e-4),
                tol_fun: o.tol_fun.unwrap_or(1e-9),
            })),
            MethodName::Nsga2 => Box::new(Nsga2::new(
                self.spec.parameter.len(),
                if o.population == 0 { 40 } else { o.population },
                rng,
            )),
        }
    }
}

/// Seeds the optimiser's generator apart from the roads' ("ridelab/o" in ASCII).
const OPTIMIZER_SALT: u64 = 0x7269_6465_6c61_622f ^ 0x1f00;

/// Runs the optimisation (see the module doc). The baseline design, when the base
/// scenario holds one within the bounds, is evaluated too, as run 0; the method's
/// evaluation k is run k + 1, so that neither moves when the budget changes.
pub fn optimize(plan: &OptimizePlan, options: &OptimizeOptions) -> Result<OptimizeResult> {
    use rayon::prelude::*;
    let budget = plan.spec.optimize.max_evaluations;
    let baseline = plan.baseline();
    let mut batch = plan.batch.clone();
    // Run 0 is the baseline's (kept free when there is none), evaluation k is run k + 1.
    batch.spec.runs = budget + 1;
    let mut session = Session::open_as(&batch, options.journal, &plan.fingerprint())?;
    let mut cache: HashMap<u64, RunRecord> =
        session.rows().iter().map(|r| (r.run, r.clone())).collect();
    let from_journal: std::collections::HashSet<u64> = cache.keys().copied().collect();
    let evaluate = |asks: &[(u64, Vec<f64>)]| -> Result<Vec<RunOutcome>> {
        match options.evaluate {
            Some(f) => f(&batch, asks),
            None => Ok(asks
                .par_iter()
                .map(|(i, v)| run_with(&batch, *i, v.clone()))
                .collect()),
        }
    };
    // Evaluates `asks`, taking what the journal holds; their rows in the order asked.
    let mut place = |session: &mut Session, asks: Vec<(u64, Vec<f64>)>| -> Result<Vec<RunRecord>> {
        let mut todo = Vec::new();
        for (i, v) in &asks {
            match cache.get(i) {
                Some(r) if r.params == *v => {}
                Some(_) => {
                    return Err(Error::invalid(
                        "journal",
                        format!("evaluation {i} in the journal has other parameter values than this optimisation asks for; delete the journal to start afresh"),
                    ))
                }
                None => todo.push((*i, v.clone())),
            }
        }
        if !todo.is_empty() {
            for o in evaluate(&todo)? {
                let run = o.record.run;
                if !todo.iter().any(|(i, _)| *i == run) {
                    continue;
                }
                if session.add(&batch, o)? {
                    if let Some(r) = session.rows().last() {
                        cache.insert(run, r.clone());
                    }
                }
            }
        }
        asks.iter()
            .map(|(i, _)| {
                cache.get(i).cloned().ok_or_else(|| {
                    Error::invalid(
                        "evaluate",
                        format!("the evaluator returned no row for evaluation {i}"),
                    )
                })
            })
            .collect()
    };
    if let Some(b) = &baseline {
        place(&mut session, vec![(0, b.clone())])?;
    }
    let mut method = plan.method();
    let mut used = 0u64;
    let mut generations = 0u64;
    let mut best: Option<Fitness> = None;
    let mut checked = false;
    let mut stopped = false;
    let termination = loop {
        if options.stop.load(Ordering::Relaxed) {
            stopped = true;
            break "stopped on request".to_string();
        }
        let xs = method.ask();
        if xs.is_empty() {
            break method.finished().unwrap_or("finished").to_string();
        }
        if used + xs.len() as u64 > budget {
            break format!("the evaluation budget ({budget}) ran out");
        }
        let asks: Vec<(u64, Vec<f64>)> = xs
            .iter()
            .enumerate()
            .map(|(k, x)| (used + k as u64 + 1, plan.to_values(x)))
            .collect();
        used += asks.len() as u64;
        let rows = place(&mut session, asks)?;
        if !checked {
            if let Some(cols) = session.columns() {
                plan.check_names(cols)?;
                checked = true;
            }
        }
        let cols = session.columns().unwrap_or(&[]).to_vec();
        let fitness: Vec<Fitness> = rows.iter().map(|r| plan.fitness(&cols, r)).collect();
        for f in &fitness {
            if best.as_ref().is_none_or(|b| f.cmp_single(b).is_lt()) {
                best = Some(f.clone());
            }
        }
        method.tell(&fitness);
        generations += 1;
        (options.on_progress)(
            used,
            budget,
            best.as_ref()
                .filter(|b| b.feasible())
                .map(|b| b.objectives[0]),
            generations,
        );
    };
    // Rows beyond what this replay asked for (a journal of a longer run) stay in the
    // journal but not in the result.
    let mut evaluations = session.finish()?;
    evaluations
        .rows
        .retain(|r| r.run <= used && (r.run > 0 || baseline.is_some()));
    evaluations.resumed = evaluations
        .rows
        .iter()
        .filter(|r| from_journal.contains(&r.run))
        .count() as u64;
    evaluations.complete = !stopped;
    let fitness: Vec<Fitness> = evaluations
        .rows
        .iter()
        .map(|r| plan.fitness(&evaluations.metrics, r))
        .collect();
    let baseline_row = baseline
        .as_ref()
        .and_then(|_| evaluations.rows.iter().position(|r| r.run == 0));
    let candidates: Vec<usize> = (0..evaluations.rows.len())
        .filter(|&k| Some(k) != baseline_row)
        .collect();
    let best = candidates
        .iter()
        .copied()
        .min_by(|&a, &b| fitness[a].cmp_single(&fitness[b]).then(a.cmp(&b)))
        .filter(|&k| fitness[k].violation.is_finite());
    let feasible: Vec<usize> = candidates
        .iter()
        .copied()
        .filter(|&k| fitness[k].feasible())
        .collect();
    let points: Vec<&[f64]> = feasible
        .iter()
        .map(|&k| fitness[k].objectives.as_slice())
        .collect();
    let mut front: Vec<usize> = pareto_front(&points)
        .into_iter()
        .map(|j| feasible[j])
        .collect();
    // Equal points (the same design evaluated twice) appear once.
    front.sort_by(|&a, &b| {
        fitness[a].objectives[0]
            .total_cmp(&fitness[b].objectives[0])
            .then(a.cmp(&b))
    });
    front.dedup_by(|a, b| fitness[*a].objectives == fitness[*b].objectives);
    Ok(OptimizeResult {
        evaluations,
        fitness,
        best,
        front,
        baseline: baseline_row,
        generations,
        termination,
        stopped,
    })
}
