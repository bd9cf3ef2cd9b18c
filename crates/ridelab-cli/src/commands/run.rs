//! `ridelab run SCENARIO.toml --out DIR`: one run, its time series, metrics, plots, report.
//!
//! The run streams: every output sample goes to the online metrics, to the time-series
//! files (`[output]` selects channels and decimation) and to a bounded plot buffer as it
//! is produced, so memory does not grow with the duration.

use crate::error::{CliError, CliResult};
use crate::figures;
use crate::output::space::{available_bytes, human_bytes};
use crate::output::{json, num, OutDir, Staging};
use crate::plot_buffer::PlotBuffer;
use crate::report::{render_html, Block};
use ridelab::metrics::Metrics;
use ridelab::scenario::Scenario;
use ridelab::sim::timeseries::{
    TimeseriesCsv, TimeseriesParquet, CSV_BYTES_PER_VALUE, PARQUET_BYTES_PER_VALUE,
};
use ridelab::sim::{Channel, Fanout, OutputSelection, Recording, SampleSink, SolverStats};
use ridelab::study::StreamedRun;
use serde_json::json;
use std::io::BufWriter;
use std::path::Path;

/// Which time-series files a run writes (`--format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum TimeseriesFormat {
    /// timeseries.csv
    #[default]
    Csv,
    /// timeseries.parquet
    Parquet,
    /// Both files.
    Both,
}

impl TimeseriesFormat {
    fn csv(self) -> bool {
        matches!(self, Self::Csv | Self::Both)
    }
    fn parquet(self) -> bool {
        matches!(self, Self::Parquet | Self::Both)
    }
}

/// The metrics.json document (docs/outputs.md).
pub fn metrics_json(s: &Scenario, r: &StreamedRun) -> serde_json::Value {
    let st = r.stats;
    let mut v = json!({
        "ridelab_version": env!("CARGO_PKG_VERSION"),
        "scenario": s.name,
        "seed": if s.uses_random || s.seed_given { json!(s.seed) } else { serde_json::Value::Null },
        "metrics": r.metrics.values(),
        "controller": r.controller.iter().map(|(k, v)| (k.clone(), json!(v))).collect::<serde_json::Map<String, serde_json::Value>>(),
        "run": {
            "wall_time_s": r.wall_time_s,
            "real_time_factor": r.real_time_factor(),
            "steps": st.steps,
            "rejected_steps": st.rejected_steps,
            "rhs_evals": st.rhs_evals,
            "events": st.events,
        }
    });
    // Only with `output.metrics = "selected"`: the metrics cover the selected channels.
    if s.metric_channels().is_some() {
        v["metrics_scope"] = json!("selected");
    }
    v
}

/// One line for the terminal: what ran, how fast (`wall_time_s` of the simulation).
pub fn summary_line(name: &str, duration: f64, wall_time_s: f64, st: &SolverStats) -> String {
    format!(
        "{name}: {} s simulated in {:.3} ms (real-time factor {:.0}), {} steps, {} rejected, {} rhs evaluations",
        num(duration),
        wall_time_s * 1e3,
        duration / wall_time_s.max(1e-12),
        st.steps,
        st.rejected_steps,
        st.rhs_evals
    )
}

/// channels.json: `t`, then the channels the time-series files hold, in their order.
pub fn channels_json(channels: &[Channel], selection: &OutputSelection) -> serde_json::Value {
    let mut v = vec![json!({"name": "t", "unit": "s", "description": "time"})];
    v.extend(selection.columns.iter().map(|&j| {
        let c = &channels[j];
        json!({"name": c.name, "unit": c.unit, "description": c.description})
    }));
    serde_json::Value::Array(v)
}

/// The size of the time-series files of `format` holding `written` samples (an upper
/// estimate, bytes).
fn timeseries_bytes(s: &Scenario, written: usize, format: TimeseriesFormat) -> f64 {
    let values = written as f64 * (s.output.columns.len() + 1) as f64;
    let mut per_value = 0.0;
    if format.csv() {
        per_value += CSV_BYTES_PER_VALUE;
    }
    if format.parquet() {
        per_value += PARQUET_BYTES_PER_VALUE;
    }
    values * per_value
}

/// Refuses, before anything is written, files larger than `output.max_bytes` or than
/// the free space of the disk that will hold `out`; `samples` is the run's number of
/// output samples.
fn check_size(
    s: &Scenario,
    file: &str,
    format: TimeseriesFormat,
    samples: usize,
    out: &Path,
) -> CliResult<()> {
    let written = s.output.written_samples(samples);
    let bytes = timeseries_bytes(s, written, format);
    let what = format!(
        "{} s at {} Hz writes {written} samples of {} columns (decimation {}), about {} of time series (an upper estimate)",
        num(s.settings.duration),
        num(s.settings.output_rate),
        s.output.columns.len() + 1,
        s.output.decimation,
        human_bytes(bytes)
    );
    let advice = "lower simulation.duration or simulation.output_rate, write fewer channels or fewer samples ([output] channels, decimation), or write Parquet only (--format parquet)";
    if let Some(limit) = s.spec.output.max_bytes {
        if bytes > limit {
            return Err(CliError::new(
                file,
                ridelab::Error::invalid(
                    "output.max_bytes",
                    format!(
                        "{what}; allowed: at most {} (output.max_bytes): {advice}",
                        human_bytes(limit)
                    ),
                ),
            ));
        }
    }
    // The output is staged beside `out` and renamed into place: the disk of its parent,
    // or of the nearest ancestor that exists (the parents are created with the output).
    let mut dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    while !dir.exists() {
        dir = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
    }
    if let Some(free) = available_bytes(dir) {
        if bytes > free as f64 {
            return Err(CliError::new(
                file,
                ridelab::Error::invalid(
                    "simulation.duration",
                    format!(
                        "{what}; the disk holding {} has {} free: {advice}",
                        out.display(),
                        human_bytes(free as f64)
                    ),
                ),
            ));
        }
    }
    Ok(())
}

/// The time-series writers of one run, streaming into the staging directory.
struct Writers {
    csv: Option<TimeseriesCsv<BufWriter<std::fs::File>>>,
    parquet: Option<TimeseriesParquet<BufWriter<std::fs::File>>>,
}

impl Writers {
    fn open(s: &Scenario, stage: &Staging, format: TimeseriesFormat) -> CliResult<Self> {
        let channels = ridelab::sim::Plant::channels(&s.model);
        let create = |name: &str| -> CliResult<BufWriter<std::fs::File>> {
            let p = stage.path(name)?;
            std::fs::File::create(&p)
                .map(|f| BufWriter::with_capacity(1 << 20, f))
                .map_err(|e| CliError::io(&p, e))
        };
        let csv = if format.csv() {
            Some(
                TimeseriesCsv::new(
                    create("timeseries.csv")?,
                    channels,
                    &s.output,
                    "timeseries.csv",
                )
                .map_err(CliError::from)?,
            )
        } else {
            None
        };
        let parquet = if format.parquet() {
            let meta = vec![
                (
                    "ridelab_version".to_string(),
                    env!("CARGO_PKG_VERSION").to_string(),
                ),
                ("scenario".to_string(), s.name.clone()),
                ("output_rate_hz".to_string(), num(s.settings.output_rate)),
                ("decimation".to_string(), s.output.decimation.to_string()),
            ];
            Some(
                TimeseriesParquet::new(
                    create("timeseries.parquet")?,
                    channels,
                    &s.output,
                    &meta,
                    "timeseries.parquet",
                )
                .map_err(CliError::from)?,
            )
        } else {
            None
        };
        Ok(Writers { csv, parquet })
    }

    fn sinks(&mut self) -> Vec<&mut dyn SampleSink> {
        let mut v: Vec<&mut dyn SampleSink> = Vec::new();
        if let Some(c) = &mut self.csv {
            v.push(c);
        }
        if let Some(p) = &mut self.parquet {
            v.push(p);
        }
        v
    }

    /// Flushes both files (the Parquet footer too).
    fn finish(self) -> CliResult<()> {
        fn flush(w: BufWriter<std::fs::File>, name: &str) -> ridelab::Result<()> {
            w.into_inner().map(drop).map_err(|e| ridelab::Error::Io {
                path: name.into(),
                message: e.error().to_string(),
            })
        }
        if let Some(c) = self.csv {
            c.finish().and_then(|w| flush(w, "timeseries.csv"))?;
        }
        if let Some(p) = self.parquet {
            p.finish().and_then(|w| flush(w, "timeseries.parquet"))?;
        }
        Ok(())
    }
}

/// Metrics as report table rows: channel, rms, peak, crest.
pub fn metric_rows(rec: &Recording, m: &Metrics) -> Vec<Vec<String>> {
    rec.channels
        .iter()
        .map(|c| {
            let g = |s: &str| {
                m.get(&format!("{}.{s}", c.name))
                    .map_or(String::new(), |v| format!("{v:.6}"))
            };
            vec![
                format!("{} [{}]", c.name, c.unit),
                g("rms"),
                g("peak"),
                g("crest"),
            ]
        })
        .collect()
}

/// Key ride metrics (weighted acceleration, VDV, tyre load) as key-value pairs, each
/// with its unit.
pub fn key_metrics(m: &Metrics) -> Vec<(String, String)> {
    m.iter()
        .filter(|k| {
            let n = &k.name;
            n.ends_with(".wk_rms")
                || n.ends_with(".vdv")
                || n.ends_with(".rel_rms")
                || n.ends_with(".lift_off_fraction")
        })
        .map(|k| {
            (
                format!("{} [{}]", k.name, k.unit),
                format!("{:.6}", k.value),
            )
        })
        .collect()
}

/// Timestamp for the report (the only non-deterministic text besides timings), UTC,
/// ISO 8601.
pub fn timestamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    iso8601(secs)
}

/// Seconds since the Unix epoch as `YYYY-MM-DDTHH:MM:SSZ` (proleptic Gregorian calendar;
/// days-to-civil algorithm of H. Hinnant, "chrono-Compatible Low-Level Date Algorithms").
pub fn iso8601(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

pub fn cmd(
    file: &Path,
    out: &OutDir,
    overrides: &[(String, toml::Value)],
    format: TimeseriesFormat,
) -> CliResult<()> {
    let f = file.display().to_string();
    let s = Scenario::from_file(file, overrides).map_err(|e| CliError::new(&f, e))?;
    let samples = ridelab::sim::runner::output_samples(&s.settings)
        .map_err(|e| CliError::new(&f, e.within("simulation")))?;
    check_size(&s, &f, format, samples, &out.path)?;
    let stage = Staging::new(out)?;
    let channels = ridelab::sim::Plant::channels(&s.model);
    let mut plots = match s.metric_channels() {
        Some(columns) => PlotBuffer::over(channels, columns, samples),
        None => PlotBuffer::new(channels, samples),
    };
    let mut writers = Writers::open(&s, &stage, format)?;
    // Random roads: the PSDs, from every output sample as the run streams.
    let mut psd = super::run_psd::RunPsd::for_scenario(&s, samples);
    let r = {
        let mut sinks = writers.sinks();
        sinks.push(&mut plots);
        if let Some(p) = psd.as_mut() {
            sinks.push(&mut p.welch);
        }
        ridelab::study::execute_into(&s, &mut Fanout(sinks)).map_err(|e| CliError::new(&f, e))?
    };
    writers.finish()?;
    let recording = plots.into_recording(r.duration);
    stage.write("channels.json", json(&channels_json(channels, &s.output)))?;
    stage.write("metrics.json", json(&metrics_json(&s, &r)))?;
    stage.write("scenario.toml", s.as_run_toml())?;
    let mut plots = figures::standard_plots(&stage, &[(s.name.clone(), &recording)])?;
    if let Some(p) = &psd {
        plots.extend(p.write(&stage)?);
    }
    let mut blocks = vec![
        Block::Paragraph(s.spec.description.clone().unwrap_or_default()),
        Block::KeyValues(vec![
            ("scenario".into(), s.name.clone()),
            ("file".into(), f.clone()),
            ("ridelab version".into(), env!("CARGO_PKG_VERSION").into()),
            (
                "seed".into(),
                if s.uses_random {
                    s.seed.to_string()
                } else {
                    "none (no random input)".into()
                },
            ),
            ("simulated time".into(), format!("{} s", num(r.duration))),
            ("wall time".into(), format!("{:.3} ms", r.wall_time_s * 1e3)),
            (
                "real-time factor".into(),
                format!("{:.0}", r.real_time_factor()),
            ),
            (
                "solver".into(),
                format!(
                    "{} steps, {} rejected, {} rhs evaluations, {} events",
                    r.stats.steps, r.stats.rejected_steps, r.stats.rhs_evals, r.stats.events
                ),
            ),
            ("generated".into(), timestamp()),
        ]),
    ];
    for (title, svg) in plots {
        blocks.push(Block::Heading(title));
        blocks.push(Block::Svg(svg));
    }
    blocks.push(Block::Heading("Ride metrics".into()));
    blocks.push(Block::KeyValues(key_metrics(&r.metrics)));
    blocks.push(Block::Heading("Every channel".into()));
    blocks.push(Block::Table {
        headers: vec![
            "channel".into(),
            "rms".into(),
            "peak".into(),
            "crest".into(),
        ],
        rows: metric_rows(&recording, &r.metrics),
    });
    blocks.push(Block::Heading("Scenario as run".into()));
    blocks.push(Block::Pre(s.as_run_toml()));
    stage.write(
        "report.html",
        render_html(&format!("ridelab run: {}", s.name), &blocks),
    )?;
    let dir = stage.commit()?;
    eprintln!(
        "{}",
        summary_line(&s.name, r.duration, r.wall_time_s, &r.stats)
    );
    eprintln!("wrote {}", dir.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn iso8601_known_instants() {
        assert_eq!(super::iso8601(0), "1970-01-01T00:00:00Z");
        assert_eq!(super::iso8601(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(super::iso8601(1_797_177_468), "2026-12-13T15:57:48Z");
    }
}
