//! A chunk of a batch: some of its runs, run together (on a Ray worker, say) and returned
//! as one Arrow table in the Arrow IPC stream format, which the driver places into its
//! [`Session`](super::engine::Session) exactly as if they had run locally.
//!
//! The table has one row per run, in the order the runs were given: `run` (u64), one
//! `f64` column per parameter (named by its path, in plan order), `steps`,
//! `rejected_steps` (u64), `simulated_s`, `wall_s` (f64, s), `error` (nullable string),
//! then one nullable `f64` column per metric the chunk's runs reported (unit in the
//! field metadata under `unit`), in the order the model reports them; null where a run
//! did not report that metric. Decoding gives back each run's [`RunOutcome`] bit for bit
//! (Arrow holds the `f64` bits, NaN and infinities included).

use super::engine::{Kept, RunOutcome};
use super::journal::RunRecord;
use super::plan::BatchPlan;
use crate::error::{Error, Result};
use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use std::collections::HashMap;
use std::sync::Arc;

/// The fixed columns before the metrics.
const FIXED: [&str; 6] = [
    "run",
    "steps",
    "rejected_steps",
    "simulated_s",
    "wall_s",
    "error",
];

fn bad(message: impl Into<String>) -> Error {
    Error::invalid("chunk", message)
}

/// Runs `runs` of the plan (each with its own drawn parameters) in parallel on the
/// current rayon pool; the outcomes in the order given.
pub fn run_chunk(plan: &BatchPlan, runs: &[u64]) -> Result<Vec<RunOutcome>> {
    let asks: Vec<(u64, Vec<f64>)> = runs.iter().map(|&r| (r, plan.draw(r))).collect();
    run_chunk_with(plan, &asks)
}

/// Runs the given (run, parameter values) pairs of the plan, as an optimiser asks for
/// them, in parallel on the current rayon pool; the outcomes in the order given.
pub fn run_chunk_with(plan: &BatchPlan, asks: &[(u64, Vec<f64>)]) -> Result<Vec<RunOutcome>> {
    use rayon::prelude::*;
    for (r, v) in asks {
        if *r >= plan.runs() {
            return Err(bad(format!(
                "run {r} is outside the batch; allowed: 0 to {}",
                plan.runs() - 1
            )));
        }
        if v.len() != plan.parameters.len() || v.iter().any(|x| !x.is_finite()) {
            return Err(bad(format!(
                "run {r}: {} parameter values {v:?}; this batch takes {} finite values",
                v.len(),
                plan.parameters.len()
            )));
        }
    }
    Ok(asks
        .par_iter()
        .map(|(r, v)| super::engine::run_with(plan, *r, v.clone()))
        .collect())
}

/// The outcomes as an Arrow IPC stream (see the module doc).
pub fn encode(plan: &BatchPlan, outcomes: &[RunOutcome]) -> Result<Vec<u8>> {
    let err = |e: arrow_schema::ArrowError| bad(e.to_string());
    let rec = |f: fn(&RunRecord) -> u64| -> ArrayRef {
        Arc::new(UInt64Array::from_iter_values(
            outcomes.iter().map(|o| f(&o.record)),
        ))
    };
    let mut fields = vec![Field::new("run", DataType::UInt64, false)];
    let mut columns: Vec<ArrayRef> = vec![rec(|r| r.run)];
    for (k, p) in plan.parameters.iter().enumerate() {
        fields.push(Field::new(&p.path, DataType::Float64, false));
        columns.push(Arc::new(Float64Array::from_iter_values(
            outcomes
                .iter()
                .map(|o| o.record.params.get(k).copied().unwrap_or(f64::NAN)),
        )));
    }
    fields.push(Field::new("steps", DataType::UInt64, false));
    columns.push(rec(|r| r.steps));
    fields.push(Field::new("rejected_steps", DataType::UInt64, false));
    columns.push(rec(|r| r.rejected_steps));
    for (name, get) in [
        (
            "simulated_s",
            (|r: &RunRecord| r.simulated_s) as fn(&RunRecord) -> f64,
        ),
        ("wall_s", |r| r.wall_s),
    ] {
        fields.push(Field::new(name, DataType::Float64, false));
        columns.push(Arc::new(Float64Array::from_iter_values(
            outcomes.iter().map(|o| get(&o.record)),
        )));
    }
    fields.push(Field::new("error", DataType::Utf8, true));
    columns.push(Arc::new(StringArray::from_iter(
        outcomes.iter().map(|o| o.record.error.as_deref()),
    )));
    // Metric columns in order of first appearance: the model's own order when every
    // run reports the same metrics.
    let mut metrics: Vec<(&str, &str)> = Vec::new();
    for kept in outcomes.iter().filter_map(|o| o.kept.as_ref()) {
        for (n, u, _) in kept {
            if !metrics.iter().any(|(m, _)| m == n) {
                metrics.push((n, u));
            }
        }
    }
    for (name, unit) in &metrics {
        fields.push(
            Field::new(*name, DataType::Float64, true)
                .with_metadata(HashMap::from([("unit".to_string(), unit.to_string())])),
        );
        columns.push(Arc::new(Float64Array::from_iter(outcomes.iter().map(
            |o| {
                o.kept
                    .as_ref()
                    .and_then(|k| k.iter().find(|(n, _, _)| n == name).map(|(_, _, v)| *v))
            },
        ))));
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), columns).map_err(err)?;
    let mut out = Vec::new();
    let mut w = arrow_ipc::writer::StreamWriter::try_new(&mut out, &schema).map_err(err)?;
    w.write(&batch).map_err(err)?;
    w.finish().map_err(err)?;
    drop(w);
    Ok(out)
}

/// A column of the chunk by name and type.
fn column<'a, T: 'static>(b: &'a RecordBatch, name: &str) -> Result<&'a T> {
    b.column_by_name(name)
        .and_then(|c| c.as_any().downcast_ref::<T>())
        .ok_or_else(|| bad(format!("column `{name}` is missing or of the wrong type")))
}

/// The outcomes of an Arrow IPC stream written by [`encode`] for this plan. A stream of
/// another batch (other parameters) is refused.
pub fn decode(plan: &BatchPlan, bytes: &[u8]) -> Result<Vec<RunOutcome>> {
    let reader = arrow_ipc::reader::StreamReader::try_new(bytes, None)
        .map_err(|e| bad(format!("not an Arrow IPC stream ({e})")))?;
    let mut outcomes = Vec::new();
    for batch in reader {
        let b = batch.map_err(|e| bad(e.to_string()))?;
        let names: Vec<String> = b
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        let n_par = plan.parameters.len();
        let expected: Vec<&str> = std::iter::once("run")
            .chain(plan.parameters.iter().map(|p| p.path.as_str()))
            .chain(FIXED[1..].iter().copied())
            .collect();
        if names.len() < expected.len() || names[..expected.len()] != expected[..] {
            return Err(bad(format!(
                "columns {names:?} are not this batch's (expected {expected:?} then the metrics)"
            )));
        }
        let run = column::<UInt64Array>(&b, "run")?;
        let params: Vec<&Float64Array> = plan
            .parameters
            .iter()
            .map(|p| column::<Float64Array>(&b, &p.path))
            .collect::<Result<_>>()?;
        let steps = column::<UInt64Array>(&b, "steps")?;
        let rejected = column::<UInt64Array>(&b, "rejected_steps")?;
        let simulated = column::<Float64Array>(&b, "simulated_s")?;
        let wall = column::<Float64Array>(&b, "wall_s")?;
        let error = column::<StringArray>(&b, "error")?;
        let schema = b.schema();
        let metric_fields = &schema.fields()[expected.len()..];
        let metric_cols: Vec<(&str, &str, &Float64Array)> = metric_fields
            .iter()
            .zip(&b.columns()[n_par + FIXED.len()..])
            .map(|(f, c)| {
                let values = c
                    .as_any()
                    .downcast_ref::<Float64Array>()
                    .ok_or_else(|| bad(format!("metric `{}` is not f64", f.name())))?;
                let unit = f.metadata().get("unit").map_or("", String::as_str);
                Ok((f.name().as_str(), unit, values))
            })
            .collect::<Result<_>>()?;
        for i in 0..b.num_rows() {
            let failed = error.is_valid(i);
            let kept: Option<Kept> = (!failed).then(|| {
                metric_cols
                    .iter()
                    .filter(|(_, _, c)| c.is_valid(i))
                    .map(|(n, u, c)| (n.to_string(), u.to_string(), c.value(i)))
                    .collect()
            });
            outcomes.push(RunOutcome {
                record: RunRecord {
                    run: run.value(i),
                    params: params.iter().map(|c| c.value(i)).collect(),
                    metrics: None,
                    steps: steps.value(i),
                    rejected_steps: rejected.value(i),
                    error: failed.then(|| error.value(i).to_string()),
                    simulated_s: simulated.value(i),
                    wall_s: wall.value(i),
                },
                kept,
            });
        }
    }
    Ok(outcomes)
}
