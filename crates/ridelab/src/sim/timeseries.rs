//! Time-series files written while a run runs (`timeseries.csv`, `timeseries.parquet`
//! of docs/outputs.md): each is a [`SampleSink`] that keeps at most one chunk of rows, so
//! an hour at 1 kHz costs the same memory as a second.

use super::selection::OutputSelection;
use super::{Channel, SampleSink};
use crate::error::{Error, Result};
use std::io::Write;
use std::sync::Arc;

/// Rows per Parquet row group (and per chunk held in memory): fixed, so the file's bytes
/// do not depend on anything but the samples. 16 384 rows of 60 channels are 8 MB.
pub const PARQUET_ROW_GROUP_ROWS: usize = 16_384;

/// `timeseries.csv`: a header `t,<channel>,…` then one row per kept sample; numbers as
/// every ridelab CSV writes them ([`crate::number`]).
pub struct TimeseriesCsv<W: Write> {
    out: W,
    selection: OutputSelection,
    k: u64,
    line: String,
    label: String,
}

fn io_error(label: &str, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: label.to_string(),
        message: e.to_string(),
    }
}

use crate::number::push as push_number;

impl<W: Write> TimeseriesCsv<W> {
    /// Writes the header to `out` (buffer it: rows are written one by one). `label`
    /// names the file in errors.
    pub fn new(
        mut out: W,
        channels: &[Channel],
        selection: &OutputSelection,
        label: &str,
    ) -> Result<Self> {
        let mut header = String::from("t");
        for &j in &selection.columns {
            header.push(',');
            header.push_str(&channels[j].name);
        }
        header.push('\n');
        out.write_all(header.as_bytes())
            .map_err(|e| io_error(label, e))?;
        Ok(TimeseriesCsv {
            out,
            selection: selection.clone(),
            k: 0,
            line: String::new(),
            label: label.to_string(),
        })
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> Result<W> {
        self.out.flush().map_err(|e| io_error(&self.label, e))?;
        Ok(self.out)
    }
}

impl<W: Write> SampleSink for TimeseriesCsv<W> {
    fn sample(&mut self, t: f64, y: &[f64]) -> Result<()> {
        let keep = self.selection.keeps(self.k);
        self.k += 1;
        if !keep {
            return Ok(());
        }
        self.line.clear();
        push_number(&mut self.line, t);
        for &j in &self.selection.columns {
            self.line.push(',');
            push_number(&mut self.line, y[j]);
        }
        self.line.push('\n');
        self.out
            .write_all(self.line.as_bytes())
            .map_err(|e| io_error(&self.label, e))
    }
    fn reads(&self) -> Option<Vec<usize>> {
        Some(self.selection.columns.clone())
    }
}

/// `timeseries.parquet`: column `t` then the selected channels, Float64, each field's
/// SI unit and description in its metadata (`unit`, `description`), snappy compression
/// (pure Rust), row groups of [`PARQUET_ROW_GROUP_ROWS`] rows.
pub struct TimeseriesParquet<W: Write + Send> {
    writer: parquet::arrow::ArrowWriter<W>,
    schema: Arc<arrow_schema::Schema>,
    selection: OutputSelection,
    k: u64,
    t: Vec<f64>,
    values: Vec<Vec<f64>>,
    label: String,
}

impl<W: Write + Send> TimeseriesParquet<W> {
    /// A writer onto `out`; `metadata` goes into the file's key-value metadata (the
    /// scenario, the ridelab version). `label` names the file in errors.
    pub fn new(
        out: W,
        channels: &[Channel],
        selection: &OutputSelection,
        metadata: &[(String, String)],
        label: &str,
    ) -> Result<Self> {
        use arrow_schema::{DataType, Field, Schema};
        use std::collections::HashMap;

        let field = |name: &str, unit: &str, description: &str| {
            Field::new(name, DataType::Float64, false).with_metadata(HashMap::from([
                ("unit".to_string(), unit.to_string()),
                ("description".to_string(), description.to_string()),
            ]))
        };
        let mut fields = vec![field("t", "s", "time")];
        fields.extend(selection.columns.iter().map(|&j| {
            let c = &channels[j];
            field(&c.name, &c.unit, &c.description)
        }));
        let schema = Arc::new(Schema::new(fields));
        // Doubles rarely repeat: a dictionary would only cost memory.
        let props = crate::study::batch::table::writer_properties(PARQUET_ROW_GROUP_ROWS, metadata)
            .set_dictionary_enabled(false)
            .build();
        let writer = parquet::arrow::ArrowWriter::try_new(out, schema.clone(), Some(props))
            .map_err(|e| io_error(label, e))?;
        Ok(TimeseriesParquet {
            writer,
            schema,
            selection: selection.clone(),
            k: 0,
            t: Vec::with_capacity(PARQUET_ROW_GROUP_ROWS),
            values: selection
                .columns
                .iter()
                .map(|_| Vec::with_capacity(PARQUET_ROW_GROUP_ROWS))
                .collect(),
            label: label.to_string(),
        })
    }

    /// Writes the rows held as one record batch (a row group once full).
    fn write_chunk(&mut self) -> Result<()> {
        use arrow_array::{ArrayRef, Float64Array, RecordBatch};
        if self.t.is_empty() {
            return Ok(());
        }
        let mut cols: Vec<ArrayRef> = Vec::with_capacity(self.values.len() + 1);
        cols.push(Arc::new(Float64Array::from(std::mem::take(&mut self.t))));
        for v in &mut self.values {
            cols.push(Arc::new(Float64Array::from(std::mem::take(v))));
        }
        let batch = RecordBatch::try_new(self.schema.clone(), cols)
            .map_err(|e| io_error(&self.label, e))?;
        self.writer
            .write(&batch)
            .map_err(|e| io_error(&self.label, e))?;
        self.t.reserve(PARQUET_ROW_GROUP_ROWS);
        for v in &mut self.values {
            v.reserve(PARQUET_ROW_GROUP_ROWS);
        }
        Ok(())
    }

    /// Writes the last rows and the footer, and returns the writer.
    pub fn finish(mut self) -> Result<W> {
        self.write_chunk()?;
        self.writer
            .into_inner()
            .map_err(|e| io_error(&self.label, e))
    }
}

impl<W: Write + Send> SampleSink for TimeseriesParquet<W> {
    fn sample(&mut self, t: f64, y: &[f64]) -> Result<()> {
        let keep = self.selection.keeps(self.k);
        self.k += 1;
        if !keep {
            return Ok(());
        }
        self.t.push(t);
        for (v, &j) in self.values.iter_mut().zip(&self.selection.columns) {
            v.push(y[j]);
        }
        if self.t.len() == PARQUET_ROW_GROUP_ROWS {
            self.write_chunk()?;
        }
        Ok(())
    }
    fn reads(&self) -> Option<Vec<usize>> {
        Some(self.selection.columns.clone())
    }
}

/// Bytes per value used to estimate a CSV file's size before a run: the longest text
/// [`crate::number`] writes (`-1.2345678901234567e-308`, 24 characters) and its
/// separator. An upper bound, so that an accepted run fits.
pub const CSV_BYTES_PER_VALUE: f64 = 25.0;

/// Bytes per value of the Parquet file: 8-byte doubles (no dictionary), plus 1 for page
/// headers, column statistics, the footer and snappy's worst-case growth on data it
/// cannot compress (n/6 + 32 bytes per block).
pub const PARQUET_BYTES_PER_VALUE: f64 = 9.5;

#[cfg(test)]
mod tests {
    use super::*;

    fn channels() -> Vec<Channel> {
        ["body.heave", "fl.tire_force", "fl.travel"]
            .iter()
            .map(|n| Channel::new(*n, "m", "d"))
            .collect()
    }

    #[test]
    fn csv_rows_are_the_kept_samples_of_the_selected_columns() {
        let sel = OutputSelection {
            columns: vec![0, 2],
            decimation: 2,
        };
        let mut w = TimeseriesCsv::new(Vec::new(), &channels(), &sel, "x.csv").expect("csv");
        for k in 0..5 {
            let v = k as f64;
            w.sample(v * 0.5, &[v, -v, 0.25 * v - 0.5]).expect("row");
        }
        let text = String::from_utf8(w.finish().expect("bytes")).expect("utf8");
        assert_eq!(text, "t,body.heave,fl.travel\n0,0,-0.5\n1,2,0\n2,4,0.5\n");
    }

    #[test]
    fn parquet_holds_every_kept_sample_across_row_groups() {
        use parquet::file::reader::{FileReader, SerializedFileReader};
        let sel = OutputSelection {
            columns: vec![1],
            decimation: 1,
        };
        let meta = vec![("scenario".to_string(), "t".to_string())];
        let path = std::env::temp_dir().join(format!("ridelab-ts-{}.parquet", std::process::id()));
        let file = std::fs::File::create(&path).expect("file");
        let mut w =
            TimeseriesParquet::new(file, &channels(), &sel, &meta, "x.parquet").expect("pq");
        let n = PARQUET_ROW_GROUP_ROWS + 5;
        for k in 0..n {
            w.sample(k as f64, &[0.0, k as f64 * 2.0, 0.0])
                .expect("row");
        }
        w.finish().expect("footer");
        let r =
            SerializedFileReader::new(std::fs::File::open(&path).expect("open")).expect("reader");
        let _ = std::fs::remove_file(&path);
        let md = r.metadata();
        assert_eq!(md.file_metadata().num_rows() as usize, n);
        assert_eq!(md.num_row_groups(), 2);
        let schema = md.file_metadata().schema_descr();
        assert_eq!(schema.column(1).name(), "fl.tire_force");
    }
}
