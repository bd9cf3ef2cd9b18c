//! `ridelab run SCENARIO.toml --out DIR`: one run, its time series, metrics, plots, report.

use crate::error::{CliError, CliResult};
use crate::figures;
use crate::output::{csv, json, num, OutDir, Staging};
use crate::report::{render_html, Block};
use ridelab::metrics::Metrics;
use ridelab::scenario::Scenario;
use ridelab::sim::Recording;
use serde_json::json;
use std::path::Path;

pub use ridelab::study::RunResult;

/// Runs a loaded scenario and computes its metrics; errors name the scenario file.
pub fn execute(s: &Scenario, file: &str) -> CliResult<RunResult> {
    ridelab::study::execute(s).map_err(|e| CliError::new(file, e))
}

/// The metrics.json document (docs/outputs.md).
pub fn metrics_json(s: &Scenario, r: &RunResult) -> serde_json::Value {
    let st = r.recording.stats;
    json!({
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
    })
}

/// One line for the terminal: what ran, how fast.
pub fn summary_line(name: &str, r: &RunResult) -> String {
    format!(
        "{name}: {} s simulated in {:.3} ms (real-time factor {:.0}), {} steps, {} rejected, {} rhs evaluations",
        num(r.recording.duration),
        r.wall_time_s * 1e3,
        r.real_time_factor(),
        r.recording.stats.steps,
        r.recording.stats.rejected_steps,
        r.recording.stats.rhs_evals
    )
}

/// timeseries.csv: `t` then every channel.
pub fn timeseries_csv(rec: &Recording) -> String {
    let mut header = vec!["t".to_string()];
    header.extend(rec.channels.iter().map(|c| c.name.clone()));
    let mut cols: Vec<Vec<Option<f64>>> = vec![rec.t.iter().map(|v| Some(*v)).collect()];
    cols.extend(
        rec.data
            .iter()
            .map(|c| c.iter().map(|v| Some(*v)).collect()),
    );
    csv(&header, &cols)
}

pub fn channels_json(rec: &Recording) -> serde_json::Value {
    let mut v = vec![json!({"name": "t", "unit": "s", "description": "time"})];
    v.extend(
        rec.channels
            .iter()
            .map(|c| json!({"name": c.name, "unit": c.unit, "description": c.description})),
    );
    serde_json::Value::Array(v)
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

pub fn cmd(file: &Path, out: &OutDir, overrides: &[(String, toml::Value)]) -> CliResult<()> {
    let f = file.display().to_string();
    let s = Scenario::from_file(file, overrides).map_err(|e| CliError::new(&f, e))?;
    let stage = Staging::new(out)?;
    let r = execute(&s, &f)?;
    stage.write("timeseries.csv", timeseries_csv(&r.recording))?;
    stage.write("channels.json", json(&channels_json(&r.recording)))?;
    stage.write("metrics.json", json(&metrics_json(&s, &r)))?;
    stage.write("scenario.toml", s.as_run_toml())?;
    let plots = figures::standard_plots(&stage, &[(s.name.clone(), &r.recording)])?;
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
            (
                "simulated time".into(),
                format!("{} s", num(r.recording.duration)),
            ),
            ("wall time".into(), format!("{:.3} ms", r.wall_time_s * 1e3)),
            (
                "real-time factor".into(),
                format!("{:.0}", r.real_time_factor()),
            ),
            (
                "solver".into(),
                format!(
                    "{} steps, {} rejected, {} rhs evaluations, {} events",
                    r.recording.stats.steps,
                    r.recording.stats.rejected_steps,
                    r.recording.stats.rhs_evals,
                    r.recording.stats.events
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
        rows: metric_rows(&r.recording, &r.metrics),
    });
    blocks.push(Block::Heading("Scenario as run".into()));
    blocks.push(Block::Pre(s.as_run_toml()));
    stage.write(
        "report.html",
        render_html(&format!("ridelab run: {}", s.name), &blocks),
    )?;
    let dir = stage.commit()?;
    eprintln!("{}", summary_line(&s.name, &r));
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
