//! The PSDs a random-road run writes (`psd.csv`, `plots/psd.{svg,png}`): Welch estimates
//! of the road under each wheel, body heave acceleration, suspension travel and tyre
//! force, accumulated while the run streams (`metrics::welch_online`), with the ISO 8608
//! road PSD the road was drawn from for reference.

use crate::error::CliResult;
use crate::figures::write_figure;
use crate::output::{csv, Staging};
use crate::report::{Axis, Figure, PlotSpec, Series};
use ridelab::metrics::welch_online::OnlineWelch;
use ridelab::road::iso8608::Iso8608Settings;
use ridelab::scenario::Scenario;
use ridelab::sim::{Channel, Plant};

/// Shortest and longest Welch segment (samples, powers of two).
const MIN_SEGMENT: usize = 256;
const MAX_SEGMENT: usize = 1 << 16;

/// The Welch segment length for a run of `samples` output samples: the largest power of
/// two with at least 7 half-overlapping segments in the run (L ≤ samples/4), within
/// 256 … 65 536; `None` when the run is too short for 256.
pub fn segment_length(samples: usize) -> Option<usize> {
    let cap = (samples / 4).min(MAX_SEGMENT);
    if cap < MIN_SEGMENT {
        return None;
    }
    Some(1 << (usize::BITS - 1 - cap.leading_zeros()))
}

/// A density as plotted: 10·log10 of every bin but f = 0 (the log frequency axis has no
/// place for it), floored at 1e-300 so that an empty bin is finite.
pub fn plotted_db(density: &[f64]) -> Vec<f64> {
    density[1..]
        .iter()
        .map(|v| 10.0 * v.max(1e-300).log10())
        .collect()
}

/// The PSD sink of a random-road run, and what to plot.
pub struct RunPsd {
    pub welch: OnlineWelch,
    names: Vec<(String, String)>,
    /// The ISO 8608 settings and speed of a constant-speed single-part random road.
    reference: Option<(Iso8608Settings, f64)>,
}

impl RunPsd {
    /// For a run on a random road (`uses_random`) long enough for 256-sample segments;
    /// `None` otherwise.
    pub fn for_scenario(s: &Scenario, samples: usize) -> Option<RunPsd> {
        if !s.uses_random {
            return None;
        }
        let len = segment_length(samples)?;
        let channels: &[Channel] = s.model.channels();
        let corners: Vec<&str> = s
            .model
            .vehicle
            .corners
            .iter()
            .map(|c| c.id.as_str())
            .collect();
        let mut wanted: Vec<String> = corners.iter().map(|c| format!("{c}.road")).collect();
        wanted.push("body.heave_acc".into());
        wanted.extend(corners.iter().map(|c| format!("{c}.travel")));
        wanted.extend(corners.iter().map(|c| format!("{c}.tire_force")));
        let mut idx = Vec::new();
        let mut names = Vec::new();
        // With `output.metrics = "selected"`, the PSDs of the selected channels only.
        let covered = |j: &usize| s.metric_channels().is_none_or(|c| c.contains(j));
        for w in wanted {
            if let Some(j) = channels.iter().position(|c| c.name == w).filter(covered) {
                idx.push(j);
                names.push((w, channels[j].unit.clone()));
            }
        }
        if idx.is_empty() {
            return None;
        }
        let d = 1.0 / s.settings.output_rate;
        let welch = OnlineWelch::new(idx, d, len, 0.5).ok()?;
        let reference = ridelab::study::covariance::random_road(s)
            .ok()
            .map(|r| (r.left, r.speed));
        Some(RunPsd {
            welch,
            names,
            reference,
        })
    }

    /// The reference G_t(f) = G_d(f/V)/V (m²/Hz) at f Hz, inside the synthesis band.
    fn reference_at(&self, f: f64) -> Option<f64> {
        let (set, v) = self.reference?;
        let n = f / v;
        let (lo, hi) = set.synthesis_band();
        (n >= lo.max(1e-12) && n <= hi).then(|| set.displacement_psd(n) / v)
    }

    /// Writes `psd.csv` and the PSD figure; returns the figure's (title, SVG), or `None`
    /// when no whole segment was seen.
    pub fn write(&self, stage: &Staging) -> CliResult<Option<(String, String)>> {
        let Some(psds) = self.welch.finish() else {
            return Ok(None);
        };
        let f = psds[0].frequency.clone();
        let mut header = vec!["f_hz".to_string()];
        let mut cols: Vec<Vec<Option<f64>>> = vec![f.iter().map(|v| Some(*v)).collect()];
        for ((name, _), p) in self.names.iter().zip(&psds) {
            header.push(name.clone());
            cols.push(p.density.iter().map(|v| Some(*v)).collect());
        }
        if self.reference.is_some() {
            header.push("iso8608_road".into());
            cols.push(f.iter().map(|&x| self.reference_at(x)).collect());
        }
        stage.write("psd.csv", csv(&header, &cols))?;
        let x: Vec<f64> = f[1..].to_vec();
        let panel = |title: &str, suffix: &str, unit: &str| -> Option<PlotSpec> {
            let mut spec = PlotSpec::new(
                title,
                "frequency [Hz]",
                format!("PSD [dB re 1 ({unit})²/Hz]"),
            )
            .with_x_axis(Axis::Log10);
            let mut any = false;
            for (k, ((name, _), p)) in self.names.iter().zip(&psds).enumerate() {
                if name.ends_with(suffix) {
                    spec = spec.with_series(
                        Series::new(name.clone(), x.clone(), plotted_db(&p.density)).with_color(k),
                    );
                    any = true;
                }
            }
            any.then_some(spec)
        };
        let mut panels = Vec::new();
        if let Some(mut road) = panel("Road height under each wheel", ".road", "m") {
            if self.reference.is_some() {
                let (rx, ry): (Vec<f64>, Vec<f64>) = x
                    .iter()
                    .filter_map(|&fx| self.reference_at(fx).map(|g| (fx, 10.0 * g.log10())))
                    .unzip();
                if !rx.is_empty() {
                    road = road.with_series(
                        Series::new("ISO 8608 G_d(f/V)/V (drawn from)", rx, ry)
                            .with_color(self.names.len()),
                    );
                }
            }
            panels.push(road);
        }
        for (title, suffix, unit) in [
            ("Body heave acceleration", "body.heave_acc", "m/s^2"),
            ("Suspension travel", ".travel", "m"),
            ("Dynamic tyre force", ".tire_force", "N"),
        ] {
            if let Some(p) = panel(title, suffix, unit) {
                panels.push(p);
            }
        }
        let fig = Figure {
            title: format!(
                "Power spectral densities (Welch, {} segments of {} samples, Hann, 50 % overlap)",
                self.welch.segments(),
                f.len() * 2 - 2
            ),
            panels,
        };
        let svg = write_figure(stage, "psd", &fig)?;
        Ok(Some(("Power spectral densities".into(), svg)))
    }
}

#[cfg(test)]
mod tests {
    use super::segment_length;

    #[test]
    fn segment_lengths() {
        assert_eq!(segment_length(1023), None);
        assert_eq!(segment_length(1024), Some(256));
        assert_eq!(segment_length(10_001), Some(2048));
        assert_eq!(segment_length(3_600_001), Some(65_536));
    }
}
