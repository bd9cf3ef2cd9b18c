//! The metrics of one run (docs/outputs.md, `metrics.json`).

use super::metric::Metrics;
use super::online::OnlineMetrics;
use crate::error::{Error, Result};
use crate::sim::Recording;

/// r.m.s. over the samples: sqrt(Σ x_k² / N).
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Peak: max |x_k|.
pub fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Channels that get ISO 2631-1 Wk-weighted r.m.s. and VDV.
pub const WEIGHTED_CHANNELS: [&str; 2] = ["body.heave_acc", "seat.heave_acc"];

/// Computes every metric of a run, keyed `<channel>.<stat>`:
/// - `rms`, `peak` (max |x|) and `crest` (peak / rms; omitted when rms = 0) of every
///   channel (for `<c>.tire_force` these are of the dynamic part, as recorded);
/// - `wk_rms` (m/s², ISO 2631-1 Wk, the analog filter applied exactly to the
///   linearly interpolated samples, including its start-up transient) and `vdv`
///   (m/s^1.75) for `body.heave_acc`, `seat.heave_acc` and every corner's `<c>.body_acc`
///   (the vertical acceleration of the body above that wheel);
/// - `<c>.tire_force.rel_rms` = r.m.s. dynamic tyre force / static load, and
///   `<c>.lift_off_fraction` = fraction of samples whose contact force
///   (static + dynamic) is ≤ 0: zero contact with lift-off enabled, or a tyre that
///   would have to pull on the road without it.
///
/// - `corner_mean.<stat>`: the mean over the corners of `<c>.<stat>` (models with more
///   than one corner), e.g. `corner_mean.body_vel.rms`.
///
/// Units: `rms`, `peak` and `wk_rms` in the channel's unit, `crest`, `rel_rms` and
/// `lift_off_fraction` are ratios (`1`), `vdv` in m/s^1.75, `energy` in J, `mean` power
/// in W; a `corner_mean` has its corners' unit.
///
/// `static_loads` pairs corner ids with static tyre loads (N), in corner order.
pub fn summarize(rec: &Recording, static_loads: &[(String, f64)]) -> Result<Metrics> {
    summarize_columns(rec, None, static_loads)
}

/// [`summarize`] of the channels at `columns` only (`None`: every channel), as a run with
/// `output.metrics = "selected"` reports them.
pub fn summarize_columns(
    rec: &Recording,
    columns: Option<&[usize]>,
    static_loads: &[(String, f64)],
) -> Result<Metrics> {
    if rec.t.len() < 2 {
        return Err(Error::invalid(
            "simulation",
            "a run needs at least 2 output samples for metrics",
        ));
    }
    if rec.channels.is_empty() {
        return Ok(Metrics::default());
    }
    let dt = rec.t[1] - rec.t[0];
    // The streaming sums fed a channel at a time: one definition of every metric, for
    // recordings in memory and for runs that never hold their samples.
    let all: Vec<usize> = (0..rec.channels.len()).collect();
    let columns = columns.unwrap_or(&all);
    let mut online = OnlineMetrics::over(&rec.channels, columns, static_loads, dt, rec.duration)?;
    for (j, &k) in columns.iter().enumerate() {
        if let Some(x) = rec.data.get(k) {
            online.push_column(j, x);
        }
    }
    online.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Channel;

    /// A 1 Hz sine of amplitude 2 on `body.heave_acc` and a constant tyre force, 10 s.
    fn recording() -> Recording {
        let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
        let acc = t
            .iter()
            .map(|s| 2.0 * (2.0 * std::f64::consts::PI * s).sin())
            .collect();
        Recording {
            channels: vec![
                Channel::new("body.heave_acc", "m/s^2", "body acceleration"),
                Channel::new("wheel.tire_force", "N", "dynamic tyre force"),
            ],
            data: vec![acc, vec![-500.0; t.len()]],
            t,
            stats: Default::default(),
            duration: 10.0,
        }
    }

    #[test]
    fn metrics_carry_their_units_and_closed_form_values() {
        let m = summarize(&recording(), &[("wheel".into(), 2000.0)]).expect("metrics");
        // r.m.s. of A sin over whole periods is A/√2 (sampled: one extra sample at 0).
        let rms = m.get("body.heave_acc.rms").expect("rms");
        assert!((rms - 2.0 / 2f64.sqrt()).abs() < 2e-3, "{rms}");
        assert_eq!(m.unit("body.heave_acc.rms"), Some("m/s^2"));
        assert_eq!(m.unit("body.heave_acc.wk_rms"), Some("m/s^2"));
        assert_eq!(m.unit("body.heave_acc.vdv"), Some("m/s^1.75"));
        assert_eq!(m.unit("body.heave_acc.crest"), Some("1"));
        assert_eq!(m.unit("wheel.tire_force.peak"), Some("N"));
        assert_eq!(m.unit("wheel.tire_force.rel_rms"), Some("1"));
        assert_eq!(m.get("wheel.tire_force.rel_rms"), Some(0.25));
        assert_eq!(m.get("wheel.lift_off_fraction"), Some(0.0));
        assert!(
            m.iter().all(|k| !k.unit.is_empty()),
            "a metric without unit"
        );
    }
}
