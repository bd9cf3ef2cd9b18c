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

/// A successful run's kept metrics: (name, unit, value) in name order.
type Kept = Vec<(String, String, f64)>;

/// What one run left: its record, and its kept metrics if it succeeded.
fn run_one(plan: &BatchPlan, run: u64) -> (RunRecord, Option<Kept>) {
    let params = plan.draw(run);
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
            (record, Some(kept))
        }
        Err(e) => {
            record.error = Some(e.to_string());
            (record, None)
        }
    }
}

/// The shared state of a running batch: the journal, the columns, the rows (resumed
/// ones included), and what this call ran.
struct Collector {
    journal: Option<Journal>,
    columns: Option<Vec<(String, String)>>,
    rows: Vec<RunRecord>,
    fatal: Option<Error>,
    ran: u64,
    simulated_s: f64,
}

impl Collector {
    /// Places a finished run: fixes the columns at the first success (checking that every
    /// metric pattern matched), aligns its metrics to them, journals and keeps the row.
    fn add(
        &mut self,
        plan: &BatchPlan,
        mut record: RunRecord,
        metrics: Option<Kept>,
    ) -> Result<()> {
        if let Some(m) = metrics {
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
        self.ran += 1;
        self.simulated_s += record.simulated_s;
        self.rows.push(record);
        Ok(())
    }
}

/// Runs the batch (see the module doc). Returns an error only for what stops the whole
/// batch (the journal cannot be written, it belongs to another batch, a metric pattern
/// matches nothing); a failed run is a row with its error.
pub fn run(plan: &BatchPlan, options: &BatchOptions) -> Result<BatchResult> {
    use rayon::prelude::*;
    let t0 = Instant::now();
    let parameters: Vec<String> = plan.parameters.iter().map(|p| p.path.clone()).collect();
    let total = plan.runs();
    let (journal, contents) = match options.journal {
        Some(p) => {
            let (j, c) = Journal::open(p, &plan.fingerprint(), &parameters)?;
            (Some(j), c)
        }
        None => (None, Default::default()),
    };
    // Rows of runs beyond a lowered `runs` stay in the journal but not in the result.
    let resumed_rows: Vec<RunRecord> = contents
        .runs
        .into_iter()
        .filter(|r| r.run < total)
        .collect();
    let mut done_set = vec![false; total as usize];
    for r in &resumed_rows {
        done_set[r.run as usize] = true;
    }
    let resumed = resumed_rows.len() as u64;
    let collector = Mutex::new(Collector {
        journal,
        columns: contents.columns,
        rows: resumed_rows,
        fatal: None,
        ran: 0,
        simulated_s: 0.0,
    });
    (options.on_done)(resumed, total);
    let abort = AtomicBool::new(false);
    // The pending runs are the indices the journal lacks, in index order.
    (0..total)
        .into_par_iter()
        .filter(|&i| !done_set[i as usize])
        .for_each(|i| {
            if options.stop.load(Ordering::Relaxed) || abort.load(Ordering::Relaxed) {
                return;
            }
            let (record, metrics) = run_one(plan, i);
            let mut c = collector.lock().unwrap_or_else(|e| e.into_inner());
            if c.fatal.is_some() {
                return;
            }
            if let Err(e) = c.add(plan, record, metrics) {
                c.fatal = Some(e);
                abort.store(true, Ordering::Relaxed);
                return;
            }
            let finished = c.rows.len() as u64;
            drop(c);
            (options.on_done)(finished, total);
        });
    let mut c = collector.into_inner().unwrap_or_else(|e| e.into_inner());
    if let Some(e) = c.fatal.take() {
        return Err(e);
    }
    if let Some(j) = &mut c.journal {
        j.sync()?;
    }
    c.rows.sort_by_key(|r| r.run);
    let complete = c.rows.len() as u64 == total;
    Ok(BatchResult {
        parameters,
        metrics: c.columns.unwrap_or_default(),
        rows: c.rows,
        complete,
        resumed,
        ran: c.ran,
        simulated_s: c.simulated_s,
        wall_time_s: t0.elapsed().as_secs_f64(),
    })
}
