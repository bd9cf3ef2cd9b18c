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
    let mut series: Vec<Series> = Vec::new();
    let mut unit_label = None;
    for (r, (run, rec)) in runs.iter().enumerate() {
        for ch in channels {
            if let Some(y) = rec.channel(ch) {
                unit_label.get_or_insert_with(|| label(ch, rec));
                let l = match (runs.len(), channels.len()) {
                    (1, _) => ch.clone(),
                    (_, 1) => run.clone(),
                    _ => format!("{run}: {ch}"),
                };
                let mut s = Series::new(l, rec.t.clone(), y.to_vec());
                if runs.len() > 1 && channels.len() == 1 {
                    // One colour per run across every plot of a comparison, also where
                    // some run lacks the channel.
                    s = s.with_color(r);
                }
                // A curve drawn over an earlier one would be hidden: say so.
                if let Some(first) = series.iter().find(|p| coincide(p, &s)) {
                    s.label = format!("{} (coincides with {})", s.label, first.label);
                }
                series.push(s);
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

/// Whether `b` would be drawn over `a`: the same abscissae and ordinates within 10⁻⁴ of
/// `a`'s range (well under a pixel of any plot; adaptive steps make two runs of the same
/// dynamics agree to about 10⁻⁶ rather than bit for bit).
fn coincide(a: &Series, b: &Series) -> bool {
    if a.x != b.x || a.y.len() != b.y.len() {
        return false;
    }
    let (lo, hi) =
        a.y.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(*v), h.max(*v))
            });
    let tol = 1e-4 * (hi - lo);
    a.y.iter().zip(&b.y).all(|(p, q)| (p - q).abs() <= tol)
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

#[cfg(test)]
mod tests {
    use super::*;
    use ridelab::sim::Channel;

    fn rec(channels: &[&str], y: &[f64]) -> Recording {
        Recording {
            channels: channels
                .iter()
                .map(|c| Channel::new(*c, "m", "x"))
                .collect(),
            t: (0..y.len()).map(|k| k as f64).collect(),
            data: channels.iter().map(|_| y.to_vec()).collect(),
            stats: Default::default(),
            duration: (y.len() - 1) as f64,
        }
    }

    /// A run keeps its colour when an earlier run lacks the channel, and a curve drawn
    /// exactly over another says so.
    #[test]
    fn runs_keep_their_colour_and_coinciding_curves_are_named() {
        let quarter = rec(&["body.heave"], &[0.0, 1.0, 0.5]);
        let half = rec(&["body.heave", "body.pitch"], &[0.0, 2.0, 1.0]);
        let full = rec(&["body.heave", "body.pitch"], &[0.0, 2.0, 1.0]);
        let runs = vec![
            ("quarter".to_string(), &quarter),
            ("half".to_string(), &half),
            ("full".to_string(), &full),
        ];
        let pitch = overlay("pitch", &["body.pitch".to_string()], &runs).expect("plot");
        let colours: Vec<Option<usize>> = pitch.series.iter().map(|s| s.color).collect();
        assert_eq!(
            colours,
            vec![Some(1), Some(2)],
            "half and full keep indices 1 and 2"
        );
        assert_eq!(pitch.series[1].label, "full (coincides with half)");
        let heave = overlay("heave", &["body.heave".to_string()], &runs).expect("plot");
        assert_eq!(heave.series[0].label, "quarter");
        assert_eq!(heave.series[1].label, "half");
        assert_eq!(heave.series[2].color, Some(2));
        // Within 1e-4 of the range coincides (adaptive steps); 1e-3 of it does not.
        let near = rec(&["body.pitch"], &[0.0, 2.0 + 1e-5, 1.0]);
        let apart = rec(&["body.pitch"], &[0.0, 2.0 + 2e-3, 1.0]);
        let runs = vec![
            ("half".to_string(), &half),
            ("near".to_string(), &near),
            ("apart".to_string(), &apart),
        ];
        let p = overlay("pitch", &["body.pitch".to_string()], &runs).expect("plot");
        assert_eq!(p.series[1].label, "near (coincides with half)");
        assert_eq!(p.series[2].label, "apart");
    }
}
