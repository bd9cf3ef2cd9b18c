//! Running a batch: every run not yet in the journal, in parallel on rayon's pool, each
//! finished run appended to the journal at once; at the end the rows sorted by run index,
//! so that the result does not depend on thread count, finishing order or interruptions.

use super::journal::{Journal, Record, RunRecord};
use super::plan::BatchPlan;
use crate::error::{Error, Result};
use crate::study::run::execute;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// A finished (or interrupted) batch.
#[derive(Debug, Clone)]
pub struct BatchResult {
    /// Parameter paths, the order of each row's `params`.
    pub parameters: Vec<String>,
    /// Kept metrics (name, SI unit), the order of each row's `metrics`.
    pub metrics: Vec<(String, String)>,
    /// One row per finished run, sorted by run index; with `complete`, runs 0..runs.
    pub rows: Vec<RunRecord>,
    /// Every run has a row (false when stopped early).
    pub complete: bool,
    /// Rows read back from the journal rather than run now.
    pub resumed: u64,
    /// Runs done by this call, their simulated time, and this call's wall time.
    pub ran: u64,
    pub simulated_s: f64,
    pub wall_time_s: f64,
}

impl BatchResult {
    /// Runs that failed (a row with an error).
    pub fn failed(&self) -> usize {
        self.rows.iter().filter(|r| r.error.is_some()).count()
    }

    /// Column `k` of the metrics over the successful runs that have it.
    pub fn metric_values(&self, k: usize) -> Vec<f64> {
        self.rows
            .iter()
            .filter_map(|r| r.metrics.as_ref().and_then(|m| m[k]))
            .collect()
    }

    /// Simulated over wall time of the runs done by this call (aggregate over threads).
    pub fn real_time_factor(&self) -> f64 {
        self.simulated_s / self.wall_time_s.max(1e-12)
    }
}

/// How a batch runs.
pub struct BatchOptions<'a> {
    /// The journal file (created, or resumed if it exists); `None` keeps rows in memory
    /// only.
    pub journal: Option<&'a Path>,
    /// Set from another thread (a signal) to stop starting runs; runs under way finish
    /// and are journaled.
    pub stop: &'a AtomicBool,
    /// Called after each finished run with (finished, total), resumed runs included.
    pub on_done: &'a (dyn Fn(u64, u64) + Sync),
}

/// A successful run's kept metrics: (name, unit, value), in the order the model reports
/// them.
pub type Kept = Vec<(String, String, f64)>;

/// What one run left, before it is placed in a batch: its record, and its kept metrics
/// if it succeeded. Runs anywhere (this process, a Ray worker) and is placed by
/// [`Session::add`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    pub record: RunRecord,
    pub kept: Option<Kept>,
}

/// Runs run `run` of the plan: its parameters drawn, its scenario built and simulated.
/// A failure is an outcome with an error, never an `Err`.
pub fn run_one(plan: &BatchPlan, run: u64) -> RunOutcome {
    run_with(plan, run, plan.draw(run))
}

/// Runs the plan's scenario on stream `run` (or 0 with `road = "common"`) with the given
/// parameter values (an optimiser's point rather than a draw).
pub fn run_with(plan: &BatchPlan, run: u64, params: Vec<f64>) -> RunOutcome {
    let mut record = RunRecord {
        run,
        params: params.clone(),
        metrics: None,
        steps: 0,
        rejected_steps: 0,
        error: None,
        simulated_s: 0.0,
        wall_s: 0.0,
    };
    let outcome = plan.scenario_with(run, &params).and_then(|s| execute(&s));
    match outcome {
        Ok(r) => {
            record.steps = r.recording.stats.steps;
            record.rejected_steps = r.recording.stats.rejected_steps;
            record.simulated_s = r.recording.duration;
            record.wall_s = r.wall_time_s;
            let kept = r
                .metrics
                .iter()
                .filter(|m| plan.keeps(&m.name))
                .map(|m| (m.name, m.unit, m.value))
                .collect();
            RunOutcome {
                record,
                kept: Some(kept),
            }
        }
        Err(e) => {
            record.error = Some(e.to_string());
            RunOutcome { record, kept: None }
        }
    }
}

/// A batch being collected: the journal, the columns, the rows (resumed ones included)
/// and what has been run since it opened. [`run`] drives one on this machine's threads;
/// a distributed driver (the Python package's Ray backend) opens one, runs
/// [`Session::pending`] elsewhere and places each outcome with [`Session::add`], so both
/// journal, align and sort the rows the same way.
#[derive(Debug)]
pub struct Session {
    journal: Option<Journal>,
    parameters: Vec<String>,
    columns: Option<Vec<(String, String)>>,
    rows: Vec<RunRecord>,
    done: Vec<bool>,
    resumed: u64,
    ran: u64,
    simulated_s: f64,
    started: Instant,
}

impl Session {
    /// Opens the batch: with a journal, creates it or reads back what it holds (refusing
    /// a journal of another batch); rows of runs beyond a lowered `runs` stay in the
    /// journal but not in the result.
    pub fn open(plan: &BatchPlan, journal: Option<&Path>) -> Result<Self> {
        Self::open_as(plan, journal, &plan.fingerprint())
    }

    /// As [`Session::open`], with the journal identified by `fingerprint` rather than the
    /// plan's own (an optimisation adds its settings to it).
    pub fn open_as(plan: &BatchPlan, journal: Option<&Path>, fingerprint: &str) -> Result<Self> {
        let parameters: Vec<String> = plan.parameters.iter().map(|p| p.path.clone()).collect();
        let total = plan.runs();
        let (journal, contents) = match journal {
            Some(p) => {
                let (j, c) = Journal::open(p, fingerprint, &parameters)?;
                (Some(j), c)
            }
            None => (None, Default::default()),
        };
        let mut done = vec![false; total as usize];
        let mut rows = Vec::with_capacity(contents.runs.len());
        for r in contents.runs {
            if r.run < total && !done[r.run as usize] {
                done[r.run as usize] = true;
                rows.push(r);
            }
        }
        Ok(Self {
            journal,
            parameters,
            columns: contents.columns,
            resumed: rows.len() as u64,
            rows,
            done,
            ran: 0,
            simulated_s: 0.0,
            started: Instant::now(),
        })
    }

    /// The batch's run count.
    pub fn total(&self) -> u64 {
        self.done.len() as u64
    }

    /// Runs placed so far, resumed ones included.
    pub fn finished(&self) -> u64 {
        self.rows.len() as u64
    }

    /// Rows read back from the journal when the session opened.
    pub fn resumed(&self) -> u64 {
        self.resumed
    }

    /// The rows placed so far, in the order they were placed (resumed ones first).
    pub fn rows(&self) -> &[RunRecord] {
        &self.rows
    }

    /// The kept metrics (name, unit), fixed by the first successful run.
    pub fn columns(&self) -> Option<&[(String, String)]> {
        self.columns.as_deref()
    }

    /// Whether run `run` has a row.
    pub fn is_done(&self, run: u64) -> bool {
        self.done.get(run as usize).copied().unwrap_or(false)
    }

    /// The runs without a row, in index order.
    pub fn pending(&self) -> impl Iterator<Item = u64> + '_ {
        (0..self.total()).filter(|&i| !self.done[i as usize])
    }

    /// Places a finished run: fixes the columns at the first success (checking that every
    /// metric pattern matched), aligns its metrics to them, journals and keeps the row.
    /// Returns `false`, and changes nothing, for a run that already has a row (a task
    /// that a scheduler ran twice); a run outside the batch is an error.
    pub fn add(&mut self, plan: &BatchPlan, outcome: RunOutcome) -> Result<bool> {
        let RunOutcome { mut record, kept } = outcome;
        if record.run >= self.total() || record.params.len() != self.parameters.len() {
            return Err(Error::invalid(
                "run",
                format!(
                    "a row for run {} with {} parameters does not belong to this batch of {} runs with {}",
                    record.run,
                    record.params.len(),
                    self.total(),
                    self.parameters.len()
                ),
            )
            .in_file(&plan.file.display().to_string()));
        }
        if self.done[record.run as usize] {
            return Ok(false);
        }
        if let Some(m) = kept {
            if self.columns.is_none() {
                if let Some(patterns) = &plan.spec.metrics {
                    for p in patterns {
                        if !m.iter().any(|(n, _, _)| super::plan::glob_match(p, n)) {
                            return Err(Error::invalid(
                                "metrics",
                                format!("`{p}` matches no metric of this scenario (docs/outputs.md lists them; metrics.json of a `ridelab run` shows them all)"),
                            )
                            .in_file(&plan.file.display().to_string()));
                        }
                    }
                }
                let cols: Vec<(String, String)> =
                    m.iter().map(|(n, u, _)| (n.clone(), u.clone())).collect();
                if let Some(j) = &mut self.journal {
                    j.append(&Record::Columns {
                        metrics: cols.clone(),
                    })?;
                }
                self.columns = Some(cols);
            }
            let cols = self.columns.as_ref().map_or(&[][..], Vec::as_slice);
            let aligned: Vec<Option<f64>> = cols
                .iter()
                .map(|(name, _)| {
                    m.iter()
                        .find(|(n, _, _)| n == name)
                        .map(|(_, _, v)| *v)
                        .filter(|v| v.is_finite())
                })
                .collect();
            if let Some((extra, _, _)) =
                m.iter().find(|(n, _, _)| !cols.iter().any(|(c, _)| c == n))
            {
                record.error = Some(format!(
                    "this run has metric `{extra}`, which the batch's other runs do not; a parameter changed the model's channels"
                ));
            } else {
                record.metrics = Some(aligned);
            }
        }
        if let Some(j) = &mut self.journal {
            j.append(&Record::Run(record.clone()))?;
        }
        self.done[record.run as usize] = true;
        self.ran += 1;
        self.simulated_s += record.simulated_s;
        self.rows.push(record);
        Ok(true)
    }

    /// Flushes the journal to disk (also done by [`Session::finish`]).
    pub fn sync(&mut self) -> Result<()> {
        match &mut self.journal {
            Some(j) => j.sync(),
            None => Ok(()),
        }
    }

    /// The result: the rows sorted by run index, complete when every run has one.
    pub fn finish(mut self) -> Result<BatchResult> {
        self.sync()?;
        self.rows.sort_by_key(|r| r.run);
        let complete = self.rows.len() as u64 == self.total();
        Ok(BatchResult {
            parameters: self.parameters,
            metrics: self.columns.unwrap_or_default(),
            rows: self.rows,
            complete,
            resumed: self.resumed,
            ran: self.ran,
            simulated_s: self.simulated_s,
            wall_time_s: self.started.elapsed().as_secs_f64(),
        })
    }
}

/// Runs the batch (see the module doc). Returns an error only for what stops the whole
/// batch (the journal cannot be written, it belongs to another batch, a metric pattern
/// matches nothing); a failed run is a row with its error.
pub fn run(plan: &BatchPlan, options: &BatchOptions) -> Result<BatchResult> {
    use rayon::prelude::*;
    let session = Session::open(plan, options.journal)?;
    let total = session.total();
    (options.on_done)(session.finished(), total);
    // The pending runs, fixed now: the session's own flags change as runs finish.
    let done = session.done.clone();
    let session = Mutex::new(session);
    let fatal: Mutex<Option<Error>> = Mutex::new(None);
    let abort = AtomicBool::new(false);
    (0..total)
        .into_par_iter()
        .filter(|&i| !done[i as usize])
        .for_each(|i| {
            if options.stop.load(Ordering::Relaxed) || abort.load(Ordering::Relaxed) {
                return;
            }
            let outcome = run_one(plan, i);
            let mut s = session.lock().unwrap_or_else(|e| e.into_inner());
            if abort.load(Ordering::Relaxed) {
                return;
            }
            if let Err(e) = s.add(plan, outcome) {
                abort.store(true, Ordering::Relaxed);
                *fatal.lock().unwrap_or_else(|e| e.into_inner()) = Some(e);
                return;
            }
            let finished = s.finished();
            drop(s);
            (options.on_done)(finished, total);
        });
    if let Some(e) = fatal.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(e);
    }
    session
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .finish()
}
