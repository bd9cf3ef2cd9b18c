//! The PSDs a comparison on a random road writes (`psd.csv`, `plots/psd.{svg,png}`): the
//! Welch estimate (`metrics::psd::welch`, the estimate `ridelab run` writes) of body heave
//! acceleration and of the first corner's suspension travel and dynamic tyre force, one
//! curve per configuration in its own colour (the overlays' colour).

use super::run_psd::{plotted_db, segment_length};
use crate::error::CliResult;
use crate::figures::write_figure;
use crate::output::{csv, Staging};
use crate::report::{Axis, Figure, PlotSpec, Series};
use ridelab::metrics::psd::welch;
use ridelab::scenario::Scenario;
use ridelab::sim::Recording;

/// Writes the PSDs of the configurations that run on a random road (`configs`: name,
/// scenario, recording, in the comparison's order) and returns the figure's (title, SVG);
/// `None` when none does, or when the shortest such run is too short for 256-sample
/// segments. Every random-road run shares the segment length of the shortest one; a run
/// at another output rate than the first is left out (its frequencies differ).
pub fn write(
    stage: &Staging,
    configs: &[(String, &Scenario, &Recording)],
) -> CliResult<Option<(String, String)>> {
    let random: Vec<(usize, &String, &Scenario, &Recording)> = configs
        .iter()
        .enumerate()
        .filter(|(_, (_, s, _))| s.uses_random)
        .map(|(k, (n, s, r))| (k, n, *s, *r))
        .collect();
    let Some(&(_, _, first, _)) = random.first() else {
        return Ok(None);
    };
    let rate = first.settings.output_rate;
    let random: Vec<_> = random
        .into_iter()
        .filter(|(_, _, s, _)| s.settings.output_rate == rate)
        .collect();
    let samples = random
        .iter()
        .map(|(_, _, _, r)| r.t.len())
        .min()
        .unwrap_or(0);
    let Some(len) = segment_length(samples) else {
        return Ok(None);
    };
    let d = 1.0 / rate;
    let corner = first
        .model
        .vehicle
        .corners
        .first()
        .map_or("wheel".to_string(), |c| c.id.clone());
    let channels = [
        (
            "Body heave acceleration",
            "body.heave_acc".to_string(),
            "m/s^2",
        ),
        ("Suspension travel", format!("{corner}.travel"), "m"),
        ("Dynamic tyre force", format!("{corner}.tire_force"), "N"),
    ];
    let mut header = vec!["f_hz".to_string()];
    let mut cols: Vec<Vec<Option<f64>>> = Vec::new();
    let mut panels = Vec::new();
    let mut frequency: Vec<f64> = Vec::new();
    for (title, ch, unit) in &channels {
        let mut spec = PlotSpec::new(
            format!("{title} ({ch})"),
            "frequency [Hz]",
            format!("PSD [dB re 1 ({unit})²/Hz]"),
        )
        .with_x_axis(Axis::Log10);
        let mut any = false;
        for (k, name, _, rec) in &random {
            let Some(y) = rec.channel(ch) else { continue };
            let Ok(p) = welch(&y[..samples], d, len, 0.5) else {
                continue;
            };
            if frequency.is_empty() {
                frequency = p.frequency.clone();
            }
            header.push(format!("{name}:{ch}"));
            cols.push(p.density.iter().map(|v| Some(*v)).collect());
            let db = plotted_db(&p.density);
            spec = spec.with_series(
                Series::new(name.to_string(), p.frequency[1..].to_vec(), db).with_color(*k),
            );
            any = true;
        }
        if any {
            panels.push(spec);
        }
    }
    if panels.is_empty() {
        return Ok(None);
    }
    cols.insert(0, frequency.iter().map(|v| Some(*v)).collect());
    stage.write("psd.csv", csv(&header, &cols))?;
    let fig = Figure {
        title: format!(
            "Power spectral densities (Welch, segments of {len} samples, Hann, 50 % overlap)"
        ),
        panels,
    };
    let svg = write_figure(stage, "psd", &fig)?;
    Ok(Some(("Power spectral densities".into(), svg)))
}
