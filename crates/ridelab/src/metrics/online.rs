//! The metrics of a run computed while it runs: every statistic of
//! [`super::summary::summarize`] kept as running sums, so memory does not grow with the
//! duration (an hour at 1 kHz is 3.6 million samples per channel).
//!
//! Each sum takes the same terms in the same order as the in-memory formulas (r.m.s. as
//! sqrt(Σ x²/N); the trapezoidal rules of ISO 2631-1 a_w and VDV with the end samples
//! halved; the actuator energy by the trapezoidal rule), so a streamed run's metrics are
//! the same bits as those computed from a whole recording (tested against the
//! [`super::iso2631`] functions and on every shipped study).

use super::iso2631::{FilterState, Weighting, WeightingFilter};
use super::metric::Metrics;
use super::summary::WEIGHTED_CHANNELS;
use crate::error::{Error, Result};
use crate::sim::{Channel, SampleSink};

/// Trapezoidal sums of a²  and a⁴ over a stream a_0, a_1, …: the interior terms
/// (a_1 … a_{n−2}) are added when the next sample shows they are interior.
#[derive(Debug, Clone, Default)]
struct Trapezoid {
    n: u64,
    first: f64,
    latest: f64,
    inner2: f64,
    inner4: f64,
}

/// a⁴ as (a²)², the order `iso2631::try_vdv` uses.
fn p4(v: f64) -> f64 {
    let q = v * v;
    q * q
}

impl Trapezoid {
    fn push(&mut self, a: f64) {
        if self.n == 0 {
            self.first = a;
        } else if self.n >= 2 {
            // `latest` (a_{n−1}) is interior now that a_n follows it.
            self.inner2 += self.latest * self.latest;
            self.inner4 += p4(self.latest);
        }
        self.latest = a;
        self.n += 1;
    }

    /// r.m.s. by the trapezoidal rule (`iso2631::trapezoid_rms`).
    fn rms(&self) -> f64 {
        match self.n {
            0 => 0.0,
            1 => self.first.abs(),
            n => {
                let ends = 0.5 * (self.first * self.first + self.latest * self.latest);
                ((self.inner2 + ends) / (n - 1) as f64).sqrt()
            }
        }
    }

    /// VDV (m/s^1.75 for a in m/s²) by the trapezoidal rule (`iso2631::try_vdv`).
    fn vdv(&self, dt: f64) -> f64 {
        if self.n < 2 {
            return 0.0;
        }
        let ends = 0.5 * (p4(self.first) + p4(self.latest));
        ((self.inner4 + ends) * dt).powf(0.25)
    }
}

/// Running sums of one channel.
#[derive(Debug, Clone)]
struct ChannelSums {
    n: u64,
    /// Σ x², summed in sample order as `summary::rms` sums it.
    sum2: f64,
    peak: f64,
    /// `<c>.actuator_power`: the previous sample and the trapezoidal energy (J).
    energy: Option<(f64, f64)>,
    /// Wk-weighted channels: the filter state and the sums of the weighted signal.
    weighted: Option<(FilterState, Trapezoid)>,
    /// `<c>.tire_force` of a corner: its static load (N) and the samples with contact
    /// force static + dynamic ≤ 0.
    lift_off: Option<(f64, u64)>,
}

impl ChannelSums {
    fn push(&mut self, x: f64, wk: Option<&WeightingFilter>, dt: f64) {
        self.sum2 += x * x;
        self.peak = self.peak.max(x.abs());
        if let Some((prev, e)) = &mut self.energy {
            if self.n > 0 {
                *e += 0.5 * (*prev + x) * dt;
            }
            *prev = x;
        }
        if let (Some((state, trap)), Some(f)) = (&mut self.weighted, wk) {
            trap.push(state.push(f, x));
        }
        if let Some((w, off)) = &mut self.lift_off {
            if *w + x <= 0.0 {
                *off += 1;
            }
        }
        self.n += 1;
    }
}

/// Every metric of docs/outputs.md, accumulated sample by sample (or channel by channel:
/// the sums of one channel do not depend on the others).
#[derive(Debug, Clone)]
pub struct OnlineMetrics {
    /// Samples seen (by `push_sample`; `push_column` counts the longest column).
    samples: u64,
    /// The channels with metrics, and their positions in an output sample.
    channels: Vec<Channel>,
    columns: Vec<usize>,
    sums: Vec<ChannelSums>,
    wk: Option<WeightingFilter>,
    dt: f64,
    duration: f64,
    static_loads: Vec<(String, f64)>,
}

impl OnlineMetrics {
    /// Sums for `channels` sampled every `dt` s over `duration` s; `static_loads` pairs
    /// corner ids with static tyre loads (N), in corner order (as for `summarize`).
    pub fn new(
        channels: &[Channel],
        static_loads: &[(String, f64)],
        dt: f64,
        duration: f64,
    ) -> Result<Self> {
        let all: Vec<usize> = (0..channels.len()).collect();
        Self::over(channels, &all, static_loads, dt, duration)
    }

    /// Sums for the channels at `columns` (indices into `channels`, each an output
    /// sample's position) only: `output.metrics = "selected"`. The metrics of a channel
    /// do not depend on the others, so each is the same bits as with every channel.
    pub fn over(
        all_channels: &[Channel],
        columns: &[usize],
        static_loads: &[(String, f64)],
        dt: f64,
        duration: f64,
    ) -> Result<Self> {
        let channels: Vec<Channel> = columns
            .iter()
            .filter_map(|&k| all_channels.get(k).cloned())
            .collect();
        if channels.len() != columns.len() {
            return Err(Error::invalid(
                "output.channels",
                format!(
                    "a metric column is beyond the model's {} channels",
                    all_channels.len()
                ),
            ));
        }
        let weighted = |c: &Channel| is_wk_weighted(&c.name);
        let wk = if channels.iter().any(weighted) {
            Some(WeightingFilter::new(Weighting::Wk, dt)?)
        } else {
            None
        };
        let sums = channels
            .iter()
            .map(|c| ChannelSums {
                n: 0,
                sum2: 0.0,
                peak: 0.0,
                energy: c.name.ends_with(".actuator_power").then_some((0.0, 0.0)),
                weighted: match (&wk, weighted(c)) {
                    (Some(f), true) => Some((FilterState::new(f), Trapezoid::default())),
                    _ => None,
                },
                lift_off: static_loads
                    .iter()
                    .find(|(id, _)| c.name == format!("{id}.tire_force"))
                    .map(|(_, w)| (*w, 0)),
            })
            .collect();
        Ok(OnlineMetrics {
            samples: 0,
            channels,
            columns: columns.to_vec(),
            sums,
            wk,
            dt,
            duration,
            static_loads: static_loads.to_vec(),
        })
    }

    /// Adds one output sample: a value per channel of the model, in channel order (only
    /// the columns with metrics are read).
    pub fn push_sample(&mut self, y: &[f64]) {
        self.samples += 1;
        for (s, &k) in self.sums.iter_mut().zip(&self.columns) {
            if let Some(&x) = y.get(k) {
                s.push(x, self.wk.as_ref(), self.dt);
            }
        }
    }

    /// Adds a run of samples of the `j`-th channel with metrics (the same sums as sample
    /// by sample).
    pub fn push_column(&mut self, j: usize, xs: &[f64]) {
        if let Some(s) = self.sums.get_mut(j) {
            for &x in xs {
                s.push(x, self.wk.as_ref(), self.dt);
            }
            self.samples = self.samples.max(s.n);
        }
    }

    /// The metrics (names, units and definitions as [`super::summary::summarize`]).
    /// Errors: fewer than 2 samples (path `simulation`), a non-finite metric
    /// ([`Error::Diverged`]).
    pub fn finish(&self) -> Result<Metrics> {
        let mut m = Metrics::default();
        if self.samples < 2 {
            return Err(Error::invalid(
                "simulation",
                "a run needs at least 2 output samples for metrics",
            ));
        }
        for (ch, s) in self.channels.iter().zip(&self.sums) {
            let unit = ch.unit.as_str();
            let r = (s.sum2 / s.n as f64).sqrt();
            m.insert(format!("{}.rms", ch.name), unit, r);
            m.insert(format!("{}.peak", ch.name), unit, s.peak);
            if r > 0.0 {
                m.insert(format!("{}.crest", ch.name), "1", s.peak / r);
            }
            if let Some((_, e)) = s.energy {
                m.insert(format!("{}.energy", ch.name), "J", e);
                m.insert(format!("{}.mean", ch.name), "W", e / self.duration);
            }
            if let Some((_, trap)) = &s.weighted {
                m.insert(format!("{}.wk_rms", ch.name), unit, trap.rms());
                m.insert(format!("{}.vdv", ch.name), "m/s^1.75", trap.vdv(self.dt));
            }
            if let Some((w, off)) = s.lift_off {
                let id = ch.name.strip_suffix(".tire_force").unwrap_or(&ch.name);
                m.insert(format!("{id}.tire_force.rel_rms"), "1", r / w);
                m.insert(
                    format!("{id}.lift_off_fraction"),
                    "1",
                    off as f64 / s.n as f64,
                );
            }
        }
        corner_means(&mut m, &self.static_loads);
        if let Some(k) = m.iter().find(|k| !k.value.is_finite()) {
            return Err(Error::Diverged {
                t: self.duration,
                state: format!("metric {}", k.name),
                value: k.value,
            });
        }
        Ok(m)
    }
}

/// Whether a channel gets the Wk-weighted metrics (`wk_rms`, `vdv`): `body.heave_acc`,
/// `seat.heave_acc` and every `<c>.body_acc`.
pub fn is_wk_weighted(name: &str) -> bool {
    WEIGHTED_CHANNELS.contains(&name) || name.ends_with(".body_acc")
}

/// `corner_mean.<stat>`: the mean over the corners of `<c>.<stat>`, for models with more
/// than one corner, present only where every corner has the statistic.
pub(crate) fn corner_means(m: &mut Metrics, static_loads: &[(String, f64)]) {
    if static_loads.len() < 2 {
        return;
    }
    let first = &static_loads[0].0;
    let rests: Vec<(String, String)> = m
        .iter()
        .filter_map(|k| {
            k.name
                .strip_prefix(&format!("{first}."))
                .map(|r| (r.to_string(), k.unit.clone()))
        })
        .collect();
    for (rest, unit) in rests {
        let vals: Vec<f64> = static_loads
            .iter()
            .filter_map(|(id, _)| m.get(&format!("{id}.{rest}")))
            .collect();
        if vals.len() == static_loads.len() {
            m.insert(
                format!("corner_mean.{rest}"),
                unit,
                vals.iter().sum::<f64>() / vals.len() as f64,
            );
        }
    }
}

impl SampleSink for OnlineMetrics {
    fn sample(&mut self, _t: f64, y: &[f64]) -> Result<()> {
        self.push_sample(y);
        Ok(())
    }
    fn reads(&self) -> Option<Vec<usize>> {
        Some(self.columns.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::iso2631::{trapezoid_rms, vdv};
    use crate::metrics::summary::{peak, rms};

    /// An irregular signal: a chirp with an offset and a spike, 2 001 samples at 500 Hz.
    fn signal(scale: f64) -> Vec<f64> {
        (0..2001)
            .map(|k| {
                let t = k as f64 / 500.0;
                scale * ((3.0 + 4.0 * t) * t).sin() + 0.1 * scale + if k == 777 { 5.0 } else { 0.0 }
            })
            .collect()
    }

    /// The streamed sums give the same bits as the whole-record formulas of
    /// `summary`/`iso2631` (independent code: one pass per statistic over the slice).
    #[test]
    fn streamed_metrics_are_the_bits_of_the_whole_record_formulas() {
        let dt = 1.0 / 500.0;
        let names = [
            ("body.heave_acc", "m/s^2"),
            ("fl.tire_force", "N"),
            ("fl.actuator_power", "W"),
            ("fr.tire_force", "N"),
            ("fl.travel", "m"),
        ];
        let channels: Vec<Channel> = names
            .iter()
            .map(|(n, u)| Channel::new(*n, u, "test"))
            .collect();
        let data: Vec<Vec<f64>> = (0..names.len())
            .map(|j| signal(1.0 + 900.0 * (j % 2) as f64))
            .collect();
        let loads = vec![("fl".to_string(), 700.0), ("fr".to_string(), 650.0)];
        let mut online = OnlineMetrics::new(&channels, &loads, dt, 4.0).expect("sums");
        for k in 0..data[0].len() {
            let y: Vec<f64> = data.iter().map(|c| c[k]).collect();
            online.sample(k as f64 * dt, &y).expect("sample");
        }
        let m = online.finish().expect("metrics");
        let acc = &data[0];
        let w = WeightingFilter::new(Weighting::Wk, dt)
            .and_then(|f| f.apply(acc))
            .expect("Wk");
        assert_eq!(m["body.heave_acc.rms"].to_bits(), rms(acc).to_bits());
        assert_eq!(m["body.heave_acc.peak"].to_bits(), peak(acc).to_bits());
        assert_eq!(
            m["body.heave_acc.wk_rms"].to_bits(),
            trapezoid_rms(&w).to_bits()
        );
        assert_eq!(m["body.heave_acc.vdv"].to_bits(), vdv(&w, dt).to_bits());
        let p = &data[2];
        let e: f64 = p.windows(2).map(|s| 0.5 * (s[0] + s[1]) * dt).sum();
        assert_eq!(m["fl.actuator_power.energy"].to_bits(), e.to_bits());
        assert_eq!(m["fl.actuator_power.mean"].to_bits(), (e / 4.0).to_bits());
        let f = &data[1];
        assert_eq!(
            m["fl.tire_force.rel_rms"].to_bits(),
            (rms(f) / 700.0).to_bits()
        );
        let off = f.iter().filter(|v| 700.0 + **v <= 0.0).count();
        assert!(off > 0, "the test signal lifts off");
        assert_eq!(m["fl.lift_off_fraction"], off as f64 / f.len() as f64);
        let mean = 0.5 * (m["fl.tire_force.rel_rms"] + m["fr.tire_force.rel_rms"]);
        assert_eq!(m["corner_mean.tire_force.rel_rms"], mean);
        // Only corners that both have a statistic are averaged.
        assert!(!m.contains("corner_mean.travel.rms"));
        // Channel by channel gives the same as sample by sample.
        let mut by_column = OnlineMetrics::new(&channels, &loads, dt, 4.0).expect("sums");
        for (j, c) in data.iter().enumerate() {
            by_column.push_column(j, c);
        }
        assert_eq!(by_column.finish().expect("metrics"), m);
    }

    #[test]
    fn too_few_samples_and_non_finite_metrics_are_errors() {
        let ch = vec![Channel::new("body.heave_acc", "m/s^2", "a")];
        let mut one = OnlineMetrics::new(&ch, &[], 0.01, 1.0).expect("sums");
        one.push_sample(&[1.0]);
        assert!(matches!(one.finish(), Err(Error::Invalid { .. })));
        let mut huge = OnlineMetrics::new(&ch, &[], 0.01, 1.0).expect("sums");
        huge.push_column(0, &[1e300, -1e300, 1e300]);
        assert!(matches!(huge.finish(), Err(Error::Diverged { .. })));
    }
}
