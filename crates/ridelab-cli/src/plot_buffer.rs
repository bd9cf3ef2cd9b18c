//! The samples a streamed run keeps for its report plots: all of them up to
//! [`PLOT_POINTS`] samples, beyond that each channel's min–max envelope over buckets of
//! consecutive samples, so that an hour at 1 kHz plots from 20 000 points per channel
//! and a peak is never lost between two kept samples.

use ridelab::sim::{Channel, Recording, SampleSink};
use ridelab::Result;

/// The most samples per channel a plot is drawn from.
pub const PLOT_POINTS: usize = 20_000;

/// Extremes of one channel over the current bucket: (value, index in bucket).
#[derive(Debug, Clone, Copy)]
struct Extremes {
    min: (f64, usize),
    max: (f64, usize),
}

/// A [`SampleSink`] that keeps the samples to plot.
pub struct PlotBuffer {
    /// The channels kept, and their positions in an output sample.
    channels: Vec<Channel>,
    columns: Vec<usize>,
    /// Samples per bucket (1: every sample kept as it is).
    bucket: usize,
    t: Vec<f64>,
    data: Vec<Vec<f64>>,
    /// The current bucket: its first and latest time, its sample count, each channel's
    /// extremes.
    first_t: f64,
    last_t: f64,
    count: usize,
    extremes: Vec<Extremes>,
}

impl PlotBuffer {
    /// A buffer for a run of `samples` output samples of `channels`.
    pub fn new(channels: &[Channel], samples: usize) -> Self {
        let all: Vec<usize> = (0..channels.len()).collect();
        Self::over(channels, &all, samples)
    }

    /// A buffer of the channels at `columns` (indices into `channels`) only
    /// (`output.metrics = "selected"`).
    pub fn over(channels: &[Channel], columns: &[usize], samples: usize) -> Self {
        let columns: Vec<usize> = columns
            .iter()
            .copied()
            .filter(|&k| k < channels.len())
            .collect();
        let kept: Vec<Channel> = columns.iter().map(|&k| channels[k].clone()).collect();
        // Two points (min and max) per bucket.
        let bucket = if samples <= PLOT_POINTS {
            1
        } else {
            samples.div_ceil(PLOT_POINTS / 2)
        };
        PlotBuffer {
            data: vec![Vec::new(); kept.len()],
            channels: kept,
            columns,
            bucket,
            t: Vec::new(),
            first_t: 0.0,
            last_t: 0.0,
            count: 0,
            extremes: Vec::new(),
        }
    }

    /// Samples per bucket (1 when every sample is kept).
    pub fn bucket(&self) -> usize {
        self.bucket
    }

    /// Emits the current bucket: two rows at its first and latest time, each channel's
    /// extreme that came first in the first row, the other in the second (one row for a
    /// bucket of one sample).
    fn flush(&mut self) {
        if self.count == 0 {
            return;
        }
        if self.count == 1 {
            self.t.push(self.first_t);
            for (d, e) in self.data.iter_mut().zip(&self.extremes) {
                d.push(e.min.0);
            }
        } else {
            self.t.push(self.first_t);
            self.t.push(self.last_t);
            for (d, e) in self.data.iter_mut().zip(&self.extremes) {
                let (a, b) = if e.min.1 <= e.max.1 {
                    (e.min.0, e.max.0)
                } else {
                    (e.max.0, e.min.0)
                };
                d.push(a);
                d.push(b);
            }
        }
        self.count = 0;
    }

    /// The kept samples as a recording (for the plotting code), `duration` in s.
    pub fn into_recording(mut self, duration: f64) -> Recording {
        self.flush();
        Recording {
            channels: self.channels,
            t: self.t,
            data: self.data,
            stats: Default::default(),
            duration,
        }
    }
}

impl SampleSink for PlotBuffer {
    fn sample(&mut self, t: f64, y: &[f64]) -> Result<()> {
        let value = |k: usize| y.get(k).copied().unwrap_or(0.0);
        if self.bucket == 1 {
            self.t.push(t);
            for (d, &k) in self.data.iter_mut().zip(&self.columns) {
                d.push(value(k));
            }
            return Ok(());
        }
        if self.count == 0 {
            self.first_t = t;
            self.extremes.clear();
            self.extremes.extend(self.columns.iter().map(|&k| Extremes {
                min: (value(k), 0),
                max: (value(k), 0),
            }));
        } else {
            for (e, v) in self
                .extremes
                .iter_mut()
                .zip(self.columns.iter().map(|&k| value(k)))
            {
                if v < e.min.0 {
                    e.min = (v, self.count);
                }
                if v > e.max.0 {
                    e.max = (v, self.count);
                }
            }
        }
        self.last_t = t;
        self.count += 1;
        if self.count == self.bucket {
            self.flush();
        }
        Ok(())
    }
    fn reads(&self) -> Option<Vec<usize>> {
        Some(self.columns.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_runs_keep_every_sample_and_long_ones_their_envelope() {
        let ch = vec![Channel::new("x", "m", "x")];
        let mut short = PlotBuffer::new(&ch, 3);
        for k in 0..3 {
            short.sample(k as f64, &[k as f64]).expect("sample");
        }
        let r = short.into_recording(2.0);
        assert_eq!(r.t, vec![0.0, 1.0, 2.0]);
        assert_eq!(r.data[0], vec![0.0, 1.0, 2.0]);

        // A spike in a long run survives; the point count stays bounded.
        let n = 10 * PLOT_POINTS + 3;
        let mut long = PlotBuffer::new(&ch, n);
        for k in 0..n {
            let v = if k == 12_345 {
                9.0
            } else {
                (k as f64 * 0.01).sin()
            };
            long.sample(k as f64 * 1e-3, &[v]).expect("sample");
        }
        let b = long.bucket();
        let r = long.into_recording(n as f64 * 1e-3);
        assert!(r.t.len() <= PLOT_POINTS + 2, "{}", r.t.len());
        assert!(r.data[0].contains(&9.0));
        assert!(r.data[0].iter().all(|v| *v <= 9.0 && *v >= -1.0));
        assert!(r.t.windows(2).all(|w| w[0] <= w[1]), "time order");
        assert_eq!(b, n.div_ceil(PLOT_POINTS / 2));
    }
}
