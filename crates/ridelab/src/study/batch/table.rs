//! The batch table, one row per run in run order: `run`, one column per parameter (its
//! path), `status` (`ok` or `failed`), one column per kept metric (named as in
//! metrics.json), `steps`, `rejected_steps` and `error`. Written as CSV and as Parquet
//! (Apache `parquet` with an Arrow schema: every column's SI unit in its field metadata
//! under `unit`, snappy compression, row groups of [`ROW_GROUP_ROWS`] rows), both
//! functions of the sorted rows alone, so equal batches give equal bytes.

use super::engine::BatchResult;
use crate::error::{Error, Result};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::sync::Arc;

/// Rows per Parquet row group: fixed, so the file does not depend on how the rows were
/// produced.
pub const ROW_GROUP_ROWS: usize = 65_536;

/// A number as the CSV writes it ([`crate::number::format`]).
fn num(v: f64) -> String {
    crate::number::format(v)
}

/// A CSV field, quoted where it holds a comma, a quote or a line break (RFC 4180): the
/// one quoting rule of every CSV ridelab writes (a parameter path with a quoted key,
/// `design.lqr.outputs."wheel.travel"`, is such a field).
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The table's column names, in order.
pub fn header(b: &BatchResult) -> Vec<String> {
    let mut h = vec!["run".to_string()];
    h.extend(b.parameters.iter().cloned());
    h.push("status".into());
    h.extend(b.metrics.iter().map(|(n, _)| n.clone()));
    h.extend(["steps", "rejected_steps", "error"].map(String::from));
    h
}

/// `batch.csv`.
pub fn to_csv(b: &BatchResult) -> String {
    let mut s = header(b)
        .iter()
        .map(|h| csv_field(h))
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    for r in &b.rows {
        let _ = write!(s, "{}", r.run);
        for p in &r.params {
            let _ = write!(s, ",{}", num(*p));
        }
        s.push_str(if r.error.is_some() { ",failed" } else { ",ok" });
        for k in 0..b.metrics.len() {
            s.push(',');
            if let Some(v) = r.metrics.as_ref().and_then(|m| m[k]) {
                s.push_str(&num(v));
            }
        }
        match &r.error {
            Some(e) => {
                let _ = write!(s, ",,,{}", csv_field(e));
            }
            None => {
                let _ = write!(s, ",{},{},", r.steps, r.rejected_steps);
            }
        }
        s.push('\n');
    }
    s
}

/// The unit of every column, for the Parquet metadata: parameters take the unit the
/// caller knows (docs/scenarios.md gives each path's), `1` for counts.
fn field_with_unit(
    name: &str,
    kind: arrow_schema::DataType,
    nullable: bool,
    unit: Option<&str>,
) -> arrow_schema::Field {
    let f = arrow_schema::Field::new(name, kind, nullable);
    match unit {
        Some(u) => f.with_metadata(HashMap::from([("unit".to_string(), u.to_string())])),
        None => f,
    }
}

/// The key-value metadata of `batch.parquet`: the ridelab version, the batch's name,
/// master seed and fingerprint.
pub fn parquet_metadata(plan: &super::BatchPlan) -> Vec<(String, String)> {
    vec![
        (
            "ridelab_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        (
            "batch".to_string(),
            plan.spec.name.clone().unwrap_or_default(),
        ),
        ("seed".to_string(), plan.seed.to_string()),
        ("fingerprint".to_string(), plan.fingerprint()),
    ]
}

/// The Parquet settings of every file ridelab writes (`batch.parquet`,
/// `timeseries.parquet`): snappy compression (pure Rust), row groups of a fixed
/// `row_group_rows`, column-chunk statistics, and `metadata` as the file's key-value
/// metadata. Fixed settings, so that equal data give equal bytes.
pub(crate) fn writer_properties(
    row_group_rows: usize,
    metadata: &[(String, String)],
) -> parquet::file::properties::WriterPropertiesBuilder {
    use parquet::basic::Compression;
    use parquet::file::metadata::KeyValue;
    use parquet::file::properties::{EnabledStatistics, WriterProperties};
    WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(row_group_rows))
        .set_statistics_enabled(EnabledStatistics::Chunk)
        .set_key_value_metadata(Some(
            metadata
                .iter()
                .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                .collect(),
        ))
}

/// `batch.parquet`; `metadata` goes into the file's key-value metadata (e.g. the batch
/// name, seed and ridelab version).
pub fn to_parquet(b: &BatchResult, metadata: &[(String, String)]) -> Result<Vec<u8>> {
    use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
    use arrow_schema::{DataType, Schema};
    use parquet::arrow::ArrowWriter;

    let err = |e: String| Error::invalid("batch.parquet", e);
    let mut fields = vec![field_with_unit("run", DataType::UInt64, false, Some("1"))];
    let mut columns: Vec<ArrayRef> = vec![Arc::new(UInt64Array::from_iter_values(
        b.rows.iter().map(|r| r.run),
    ))];
    for (k, p) in b.parameters.iter().enumerate() {
        fields.push(field_with_unit(p, DataType::Float64, false, None));
        columns.push(Arc::new(Float64Array::from_iter_values(
            b.rows.iter().map(|r| r.params[k]),
        )));
    }
    fields.push(field_with_unit("status", DataType::Utf8, false, None));
    columns.push(Arc::new(StringArray::from_iter_values(
        b.rows
            .iter()
            .map(|r| if r.error.is_some() { "failed" } else { "ok" }),
    )));
    for (k, (name, unit)) in b.metrics.iter().enumerate() {
        fields.push(field_with_unit(name, DataType::Float64, true, Some(unit)));
        columns.push(Arc::new(Float64Array::from_iter(
            b.rows.iter().map(|r| r.metrics.as_ref().and_then(|m| m[k])),
        )));
    }
    for (name, get) in [
        (
            "steps",
            (|r: &super::journal::RunRecord| r.steps) as fn(&_) -> u64,
        ),
        ("rejected_steps", |r| r.rejected_steps),
    ] {
        fields.push(field_with_unit(name, DataType::UInt64, true, Some("1")));
        columns.push(Arc::new(UInt64Array::from_iter(b.rows.iter().map(|r| {
            if r.error.is_some() {
                None
            } else {
                Some(get(r))
            }
        }))));
    }
    fields.push(field_with_unit("error", DataType::Utf8, true, None));
    columns.push(Arc::new(StringArray::from_iter(
        b.rows.iter().map(|r| r.error.as_deref()),
    )));
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), columns).map_err(|e| err(e.to_string()))?;
    let props = writer_properties(ROW_GROUP_ROWS, metadata).build();
    let mut out = Vec::new();
    let mut w =
        ArrowWriter::try_new(&mut out, schema, Some(props)).map_err(|e| err(e.to_string()))?;
    w.write(&batch).map_err(|e| err(e.to_string()))?;
    w.close().map_err(|e| err(e.to_string()))?;
    Ok(out)
}
