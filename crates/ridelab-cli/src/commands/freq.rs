//! `ridelab freq SCENARIO.toml --out DIR`: frequency response to each road input.

use crate::error::{CliError, CliResult};
use crate::figures::write_figure;
use crate::output::{csv, OutDir, Staging};
use crate::report::{render_html, Axis, Block, Figure, PlotSpec, Series};
use ridelab::analysis::linearize;
use ridelab::scenario::Scenario;
use ridelab::sim::Plant;
use std::path::Path;

/// Phase in degrees wrapped to (−180, 180].
/// The highest frequency `freq` evaluates (Hz).
pub const MAX_FREQUENCY_HZ: f64 = 1e9;

pub fn wrap_deg(p: f64) -> f64 {
    let mut d = p.to_degrees() % 360.0;
    if d > 180.0 {
        d -= 360.0;
    } else if d <= -180.0 {
        d += 360.0;
    }
    d
}

pub fn cmd(
    file: &Path,
    out: &OutDir,
    from: f64,
    to: f64,
    points: usize,
    overrides: &[(String, toml::Value)],
) -> CliResult<()> {
    let f = file.display().to_string();
    if !(from.is_finite() && from > 0.0 && to.is_finite() && to > from) {
        return Err(CliError::plain(format!(
            "--from/--to: need 0 < from < to (Hz), got {from} and {to}"
        )));
    }
    // Above 1 GHz a suspension's response is numerically zero and (jω I − A) overflows
    // long before f64 does: refuse it instead of reporting a non-finite response.
    if to > MAX_FREQUENCY_HZ {
        return Err(CliError::plain(format!(
            "--to: {to:e} Hz; allowed: at most {MAX_FREQUENCY_HZ:e} Hz"
        )));
    }
    if points < 2 {
        return Err(CliError::plain(format!(
            "--points: need at least 2, got {points}"
        )));
    }
    let s = Scenario::from_file(file, overrides).map_err(|e| CliError::new(&f, e))?;
    let lin = linearize(&s.model).map_err(|e| CliError::new(&f, e))?;
    let freqs: Vec<f64> = (0..points)
        .map(|k| from * (to / from).powf(k as f64 / (points - 1) as f64))
        .collect();
    let mut wanted: Vec<String> = ["body.heave_acc", "body.pitch_acc", "body.roll_acc"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for c in &s.model.vehicle.corners {
        wanted.push(format!("{}.travel", c.id));
    }
    for c in &s.model.vehicle.corners {
        wanted.push(format!("{}.tire_force", c.id));
    }
    let outs: Vec<(String, usize)> = wanted
        .into_iter()
        .filter_map(|o| lin.outputs.iter().position(|n| *n == o).map(|k| (o, k)))
        .collect();
    // resp[corner][freq][output]
    let mut resp = Vec::new();
    for corner in 0..lin.road_columns.len() {
        let mut per_f = Vec::new();
        for &fr in &freqs {
            per_f.push(
                lin.road_response(corner, fr)
                    .map_err(|e| CliError::new(&f, e))?,
            );
        }
        resp.push(per_f);
    }
    let mut header = vec!["f_hz".to_string()];
    let mut cols: Vec<Vec<Option<f64>>> = vec![freqs.iter().map(|v| Some(*v)).collect()];
    for (o, k) in &outs {
        for (ci, (id, _, _)) in lin.road_columns.iter().enumerate() {
            header.push(format!("{o}/{id}.road.mag"));
            cols.push(resp[ci].iter().map(|h| Some(h[*k].norm())).collect());
            header.push(format!("{o}/{id}.road.phase_deg"));
            cols.push(
                resp[ci]
                    .iter()
                    .map(|h| Some(wrap_deg(h[*k].arg())))
                    .collect(),
            );
        }
    }
    if cols.iter().flatten().flatten().any(|v| !v.is_finite()) {
        return Err(CliError::plain(format!(
            "{f}: the frequency response is not finite (is the model stable?)"
        )));
    }
    let stage = Staging::new(out)?;
    stage.write("frequency_response.csv", csv(&header, &cols))?;
    let mut blocks = vec![Block::Paragraph(format!(
        "Frequency response of {} about static equilibrium, {} log-spaced points from {} to {} Hz. Magnitudes in output units per metre of road height under the named wheel (its rate taken as jω times it).",
        s.name, points, from, to
    ))];
    for (o, k) in &outs {
        let unit = s
            .model
            .channels()
            .iter()
            .find(|c| c.name == *o)
            .map_or("", |c| c.unit.as_str());
        let mut mag = PlotSpec::new(
            format!("|{o} / road|"),
            "frequency [Hz]",
            format!("magnitude [dB re 1 {unit}/m]"),
        )
        .with_x_axis(Axis::Log10);
        let mut ph = PlotSpec::new(
            format!("phase of {o} / road"),
            "frequency [Hz]",
            "phase [deg]",
        )
        .with_x_axis(Axis::Log10);
        for (ci, (id, _, _)) in lin.road_columns.iter().enumerate() {
            let db: Vec<f64> = resp[ci]
                .iter()
                .map(|h| 20.0 * h[*k].norm().max(1e-300).log10())
                .collect();
            let p: Vec<f64> = resp[ci].iter().map(|h| wrap_deg(h[*k].arg())).collect();
            mag = mag.with_series(Series::new(format!("{id}.road"), freqs.clone(), db));
            ph = ph.with_series(Series::new(format!("{id}.road"), freqs.clone(), p));
        }
        let fig = Figure {
            title: format!("Bode: {o}"),
            panels: vec![mag, ph],
        };
        let svg = write_figure(&stage, &format!("bode_{}", o.replace('.', "_")), &fig)?;
        blocks.push(Block::Heading(format!("{o} per road input")));
        blocks.push(Block::Svg(svg));
    }
    stage.write(
        "report.html",
        render_html(&format!("ridelab freq: {}", s.name), &blocks),
    )?;
    let dir = stage.commit()?;
    eprintln!("wrote {}", dir.display());
    Ok(())
}
