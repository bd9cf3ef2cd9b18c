//! Plots built from recordings: the channel lists come from the recording, never from
//! hand-kept column lists.

use crate::error::CliResult;
use crate::output::Staging;
use crate::report::{
    figure_svg_string, svg_string, write_figure_png, write_figure_svg, write_png, write_svg,
    Figure, PlotSpec, Series,
};
use ridelab::sim::Recording;

/// Axis label "name [unit]".
pub fn label(name: &str, rec: &Recording) -> String {
    let unit = rec
        .channels
        .iter()
        .find(|c| c.name == name)
        .map_or("", |c| c.unit.as_str());
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

/// One plot of `channels` from several labelled runs (each series "run: channel", or just
/// the run label when there is one channel, or the channel when there is one run).
pub fn overlay(
    title: &str,
    channels: &[String],
    runs: &[(String, &Recording)],
) -> Option<PlotSpec> {
    let mut series = Vec::new();
    let mut unit_label = None;
    for (run, rec) in runs {
        for ch in channels {
            if let Some(y) = rec.channel(ch) {
                unit_label.get_or_insert_with(|| label(ch, rec));
                let l = match (runs.len(), channels.len()) {
                    (1, _) => ch.clone(),
                    (_, 1) => run.clone(),
                    _ => format!("{run}: {ch}"),
                };
                series.push(Series::new(l, rec.t.clone(), y.to_vec()));
            }
        }
    }
    if series.is_empty() {
        return None;
    }
    let units: std::collections::BTreeSet<&str> = runs
        .iter()
        .flat_map(|(_, rec)| {
            rec.channels
                .iter()
                .filter(|c| channels.contains(&c.name))
                .map(|c| c.unit.as_str())
        })
        .collect();
    let y = match (channels.len(), units.len()) {
        (1, _) => unit_label.unwrap_or_default(),
        (_, 1) => format!("{title} [{}]", units.iter().next().copied().unwrap_or("")),
        _ => title.to_string(),
    };
    let mut spec = PlotSpec::new(title, "time [s]", y);
    spec.series = series;
    Some(spec)
}

/// Channels of a recording whose names end with `.{suffix}` (e.g. every corner's travel).
pub fn per_corner(rec: &Recording, suffix: &str) -> Vec<String> {
    rec.channels
        .iter()
        .filter(|c| {
            c.name.ends_with(&format!(".{suffix}"))
                && !c.name.starts_with("body.")
                && !c.name.starts_with("seat.")
        })
        .map(|c| c.name.clone())
        .collect()
}

/// Writes `plots/NAME.svg` and `plots/NAME.png`; returns the inline SVG for the report.
pub fn write_plot(stage: &Staging, name: &str, spec: &PlotSpec) -> CliResult<String> {
    write_svg(spec, &stage.path(&format!("plots/{name}.svg"))?)?;
    write_png(spec, &stage.path(&format!("plots/{name}.png"))?)?;
    Ok(svg_string(spec)?)
}

/// Same for a stacked figure.
pub fn write_figure(stage: &Staging, name: &str, fig: &Figure) -> CliResult<String> {
    write_figure_svg(fig, &stage.path(&format!("plots/{name}.svg"))?)?;
    write_figure_png(fig, &stage.path(&format!("plots/{name}.png"))?)?;
    Ok(figure_svg_string(fig)?)
}

/// A figure with one panel per channel that exists (e.g. heave, pitch, roll).
pub fn panels(title: &str, channels: &[&str], runs: &[(String, &Recording)]) -> Option<Figure> {
    let panels: Vec<PlotSpec> = channels
        .iter()
        .filter_map(|c| overlay(c, &[c.to_string()], runs))
        .collect();
    (!panels.is_empty()).then(|| Figure {
        title: title.to_string(),
        panels,
    })
}

/// The standard plots of one or several runs: road, body motion and acceleration, seat,
/// suspension travel, tyre force, actuator force. Returns (title, inline SVG) pairs.
pub fn standard_plots(
    stage: &Staging,
    runs: &[(String, &Recording)],
) -> CliResult<Vec<(String, String)>> {
    let mut out = Vec::new();
    let Some((_, first)) = runs.first() else {
        return Ok(out);
    };
    if runs.len() == 1 {
        if let Some(spec) = overlay(
            "Road height under each wheel",
            &per_corner(first, "road"),
            runs,
        ) {
            out.push(("Road".to_string(), write_plot(stage, "road", &spec)?));
        }
    }
    if let Some(f) = panels(
        "Body motion",
        &["body.heave", "body.pitch", "body.roll"],
        runs,
    ) {
        out.push((
            "Body motion".to_string(),
            write_figure(stage, "body_motion", &f)?,
        ));
    }
    if let Some(f) = panels(
        "Body acceleration",
        &["body.heave_acc", "body.pitch_acc", "body.roll_acc"],
        runs,
    ) {
        out.push((
            "Body acceleration".to_string(),
            write_figure(stage, "body_acceleration", &f)?,
        ));
    }
    if let Some(f) = panels("Seat", &["seat.heave", "seat.heave_acc"], runs) {
        out.push(("Seat".to_string(), write_figure(stage, "seat", &f)?));
    }
    for (suffix, title, file) in [
        ("travel", "Suspension travel", "travel"),
        ("tire_force", "Dynamic tyre force", "tire_force"),
        ("actuator_force", "Actuator force", "actuator_force"),
    ] {
        let chans = per_corner(first, suffix);
        if chans.is_empty() {
            continue;
        }
        if runs.len() == 1 {
            if let Some(spec) = overlay(title, &chans, runs) {
                out.push((title.to_string(), write_plot(stage, file, &spec)?));
            }
        } else {
            let refs: Vec<&str> = chans.iter().map(String::as_str).collect();
            if let Some(f) = panels(title, &refs, runs) {
                out.push((title.to_string(), write_figure(stage, file, &f)?));
            }
        }
    }
    Ok(out)
}
