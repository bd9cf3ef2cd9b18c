//! The Welch PSD of [`super::psd::welch`], accumulated sample by sample: a run streams its
//! samples through it (a [`SampleSink`]) and memory holds one segment per channel, not the
//! record.
//!
//! Segment m covers samples [m·H, m·H + L) with hop H = L − ⌊overlap·L⌋; it is processed
//! (mean removed, periodic Hann window, DFT, |X_k|² summed) when its last sample arrives,
//! so the segments, their order and every sum are those of `welch` on the whole record:
//! the density equals `welch`'s to rounding (bit for bit when the hop divides the ring, as
//! for 50 % overlap).

use super::psd::{Psd, WelchPlan};
use crate::error::Result;
use crate::sim::SampleSink;

/// Streaming Welch estimate of several channels of a sample stream.
pub struct OnlineWelch {
    /// Indices of the channels (into each sample) to estimate.
    channels: Vec<usize>,
    /// Segment length, hop, window and FFT, shared with `welch`.
    plan: WelchPlan,
    /// The last L samples of each channel, oldest first once full (a ring).
    rings: Vec<Vec<f64>>,
    /// Samples seen.
    seen: usize,
    /// Σ |X_k|² per channel, k = 0 … ⌊L/2⌋.
    sums: Vec<Vec<f64>>,
    segments: usize,
}

impl std::fmt::Debug for OnlineWelch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnlineWelch")
            .field("channels", &self.channels)
            .field("len", &self.plan.len)
            .field("hop", &self.plan.hop)
            .field("segments", &self.segments)
            .finish()
    }
}

impl OnlineWelch {
    /// An estimate of `channels` (indices into each sample) with segment length
    /// `segment_len` (≥ 8) and `overlap` in [0, 1), for samples every `d` s (> 0). Errors
    /// name `segment_len`, `overlap` or `d`.
    pub fn new(channels: Vec<usize>, d: f64, segment_len: usize, overlap: f64) -> Result<Self> {
        let plan = WelchPlan::new(d, segment_len, overlap)?;
        let n = channels.len();
        Ok(OnlineWelch {
            channels,
            rings: vec![vec![0.0; segment_len]; n],
            seen: 0,
            sums: vec![vec![0.0; plan.bins()]; n],
            segments: 0,
            plan,
        })
    }

    /// Adds one sample (all channels of the stream; only the selected ones are read).
    pub fn push(&mut self, y: &[f64]) {
        let len = self.plan.len;
        let slot = self.seen % len;
        for (ring, &j) in self.rings.iter_mut().zip(&self.channels) {
            ring[slot] = y[j];
        }
        self.seen += 1;
        // Segment m ends at sample m·H + L − 1.
        if self.seen >= len && (self.seen - len).is_multiple_of(self.plan.hop) {
            self.process();
        }
    }

    /// The DFT of the segment that ends at the newest sample, added to the sums.
    fn process(&mut self) {
        let len = self.plan.len;
        let start = self.seen % len; // ring index of the segment's first sample
        for (ring, sum) in self.rings.iter().zip(self.sums.iter_mut()) {
            self.plan.add_segment(|n| ring[(start + n) % len], sum);
        }
        self.segments += 1;
    }

    /// Whole segments processed so far.
    pub fn segments(&self) -> usize {
        self.segments
    }

    /// The PSD of each selected channel, in the order given to [`OnlineWelch::new`];
    /// `None` before the first whole segment.
    pub fn finish(&self) -> Option<Vec<Psd>> {
        if self.segments == 0 {
            return None;
        }
        Some(
            self.sums
                .iter()
                .map(|sum| self.plan.density(sum, self.segments))
                .collect(),
        )
    }
}

impl SampleSink for OnlineWelch {
    fn sample(&mut self, _t: f64, y: &[f64]) -> Result<()> {
        self.push(y);
        Ok(())
    }
    fn reads(&self) -> Option<Vec<usize>> {
        Some(self.channels.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::psd::welch;
    use std::f64::consts::PI;

    /// Against `welch` on the whole record, for 50 % overlap, no overlap and an odd
    /// segment length, on a sine plus a deterministic pseudo-random signal.
    #[test]
    fn equals_welch_on_the_whole_record() {
        let n = 5000;
        let d = 1e-3;
        let a: Vec<f64> = (0..n)
            .map(|k| {
                (2.0 * PI * 37.0 * k as f64 * d).sin() + 0.3 * ((k * 7919) % 101) as f64 / 101.0
            })
            .collect();
        let b: Vec<f64> = (0..n)
            .map(|k| ((k * 104_729) % 997) as f64 / 997.0 - 0.5)
            .collect();
        for (len, overlap) in [(512usize, 0.5), (256, 0.0), (333, 0.25)] {
            let mut w = OnlineWelch::new(vec![1, 0], d, len, overlap).expect("valid");
            for k in 0..n {
                w.push(&[a[k], b[k], 99.0]);
            }
            let got = w.finish().expect("segments");
            for (psd, x) in got.iter().zip([&b, &a]) {
                let want = welch(x, d, len, overlap).expect("valid");
                assert_eq!(psd.frequency, want.frequency);
                for (g, e) in psd.density.iter().zip(&want.density) {
                    assert!(
                        (g - e).abs() <= 1e-12 * e.abs().max(1e-300) + 1e-18,
                        "{len}: {g} vs {e}"
                    );
                }
            }
        }
        let w = OnlineWelch::new(vec![0], d, 64, 0.5).expect("valid");
        assert!(w.finish().is_none());
        assert!(OnlineWelch::new(vec![0], d, 4, 0.5).is_err());
        assert!(OnlineWelch::new(vec![0], d, 64, 1.0).is_err());
        assert!(OnlineWelch::new(vec![0], 0.0, 64, 0.5).is_err());
    }
}
