//! Welch power spectral density estimate (one-sided, density scaling).
//!
//! Source: P. D. Welch, "The use of fast Fourier transform for the estimation of power
//! spectra", IEEE Trans. Audio Electroacoust. 15(2), 1967; the scaling and segmenting
//! conventions are those of `scipy.signal.welch(window='hann', detrend='constant',
//! scaling='density', average='mean')`.

use crate::error::{require_positive, Error, Result};
use num_complex::Complex64;
use rustfft::FftPlanner;
use std::f64::consts::PI;

/// A one-sided power spectral density.
///
/// `frequency[k] = k / (L·d)` for k = 0 … ⌊L/2⌋ (Hz for a time signal sampled every d s,
/// cycles/m for a road profile sampled every d m; L = segment length). `density[k]` is in
/// unit²/Hz (or unit²/(cycles/m)) and is one-sided: ∑ density·Δf ≈ variance of the
/// signal, Δf = 1/(L·d).
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Bin frequencies (Hz or cycles/m), ascending from 0.
    pub frequency: Vec<f64>,
    /// One-sided density at each bin (unit²/Hz or unit²/(cycles/m)).
    pub density: Vec<f64>,
}

impl Psd {
    /// Bin spacing Δf = 1/(L·d) (Hz or cycles/m); 0 for fewer than two bins.
    pub fn resolution(&self) -> f64 {
        match self.frequency.as_slice() {
            [f0, f1, ..] => f1 - f0,
            _ => 0.0,
        }
    }

    /// Total power ∑_k density_k · Δf (unit²), the rectangle-rule integral over all bins.
    /// For the Welch estimate this equals the mean over segments of
    /// ∑_n (x_n − x̄)² w_n² / ∑_n w_n² (a window-weighted variance), see [`welch`].
    pub fn total_power(&self) -> f64 {
        self.density.iter().sum::<f64>() * self.resolution()
    }

    /// Power in the band [lo, hi] (unit²): ∑ density_k·Δf over bins with lo ≤ f_k ≤ hi.
    pub fn band_power(&self, lo: f64, hi: f64) -> f64 {
        let df = self.resolution();
        self.frequency
            .iter()
            .zip(&self.density)
            .filter(|(f, _)| **f >= lo && **f <= hi)
            .map(|(_, p)| p * df)
            .sum()
    }
}

/// Welch PSD of `signal` sampled with spacing `d` (s, or m for a road profile).
///
/// The signal is cut into segments of `segment_len` = L samples starting every
/// L − ⌊overlap·L⌋ samples (only whole segments are used; the tail that does not fill a
/// segment is dropped, as in scipy). For each segment the mean is removed, the periodic
/// Hann window w_n = ½ − ½ cos(2πn/L) applied, and the DFT X_k = ∑ w_n (x_n − x̄) e^{−2πjkn/L}
/// taken. The density is
///
/// P_k = c_k · d · ⟨|X_k|²⟩ / ∑_n w_n²,  k = 0 … ⌊L/2⌋,
///
/// with ⟨·⟩ the mean over segments and c_k = 2 except c_0 = 1 and, for even L,
/// c_{L/2} = 1 (one-sided). Units: unit² per Hz (or per cycle/m). By Parseval,
/// ∑_k P_k·Δf with Δf = 1/(L d) equals the mean over segments of ∑ (x_n − x̄)² w_n² / ∑ w_n²,
/// i.e. ≈ the variance of a stationary signal.
///
/// Errors (path in brackets): non-finite `d` or d ≤ 0 (`d`); `segment_len` < 8 or larger
/// than the signal (`segment_len`); `overlap` outside [0, 1) (`overlap`); a non-finite
/// sample (`signal[i]`).
pub fn welch(signal: &[f64], d: f64, segment_len: usize, overlap: f64) -> Result<Psd> {
    let mut plan = WelchPlan::new(d, segment_len, overlap)?;
    if segment_len > signal.len() {
        return Err(Error::invalid(
            "segment_len",
            format!(
                "must not exceed the signal length {}, got {segment_len}",
                signal.len()
            ),
        ));
    }
    if let Some(i) = signal.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(
            format!("signal[{i}]"),
            format!("must be a finite number, got {}", signal[i]),
        ));
    }
    let (l, step) = (plan.len, plan.hop);
    let n_segments = (signal.len() - l) / step + 1;
    let mut acc = vec![0.0; plan.bins()];
    for seg in 0..n_segments {
        let x = &signal[seg * step..seg * step + l];
        plan.add_segment(|n| x[n], &mut acc);
    }
    Ok(plan.density(&acc, n_segments))
}

/// The parts of a Welch estimate ([`welch`]) that do not depend on the signal: segment
/// length L, hop H = L − ⌊overlap·L⌋, the periodic Hann window and the FFT plan. Shared
/// by [`welch`] (a whole record) and [`super::welch_online::OnlineWelch`] (a stream), so
/// both segment, window and scale alike.
pub(crate) struct WelchPlan {
    /// Segment length L (samples).
    pub len: usize,
    /// Hop H between segment starts (samples, ≥ 1).
    pub hop: usize,
    /// Sample spacing d (s or m).
    pub d: f64,
    window: Vec<f64>,
    fft: std::sync::Arc<dyn rustfft::Fft<f64>>,
    buffer: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl WelchPlan {
    /// The plan for spacing `d` (> 0), `segment_len` (≥ 8) and `overlap` in [0, 1).
    /// Errors name `d`, `segment_len` or `overlap`.
    pub fn new(d: f64, segment_len: usize, overlap: f64) -> Result<Self> {
        require_positive("d", d)?;
        if !(overlap.is_finite() && (0.0..1.0).contains(&overlap)) {
            return Err(Error::invalid(
                "overlap",
                format!("must be a fraction in [0, 1), got {overlap}"),
            ));
        }
        if segment_len < 8 {
            return Err(Error::invalid(
                "segment_len",
                format!("must be at least 8 samples, got {segment_len}"),
            ));
        }
        let l = segment_len;
        // ⌊overlap·L⌋ ≤ L − 1 because overlap < 1, so the hop is at least 1.
        let n_overlap = ((overlap * l as f64).floor() as usize).min(l - 1);
        let window = (0..l)
            .map(|n| 0.5 - 0.5 * (2.0 * PI * n as f64 / l as f64).cos())
            .collect();
        let fft = FftPlanner::<f64>::new().plan_fft_forward(l);
        let scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        Ok(WelchPlan {
            len: l,
            hop: l - n_overlap,
            d,
            window,
            fft,
            buffer: vec![Complex64::new(0.0, 0.0); l],
            scratch,
        })
    }

    /// Number of one-sided bins, ⌊L/2⌋ + 1.
    pub fn bins(&self) -> usize {
        self.len / 2 + 1
    }

    /// Adds |X_k|² of one segment (sample n of it is `x(n)`, n = 0 … L − 1; mean
    /// removed, windowed) to `acc` (length [`WelchPlan::bins`]).
    pub fn add_segment(&mut self, x: impl Fn(usize) -> f64, acc: &mut [f64]) {
        let l = self.len;
        let mean = (0..l).map(&x).sum::<f64>() / l as f64;
        for (n, (b, &w)) in self.buffer.iter_mut().zip(&self.window).enumerate() {
            *b = Complex64::new((x(n) - mean) * w, 0.0);
        }
        self.fft
            .process_with_scratch(&mut self.buffer, &mut self.scratch);
        for (a, b) in acc.iter_mut().zip(&self.buffer) {
            *a += b.norm_sqr();
        }
    }

    /// The density P_k = c_k · d · (acc_k / segments) / ∑ w_n² of [`welch`].
    pub fn density(&self, acc: &[f64], segments: usize) -> Psd {
        let l = self.len;
        let window_power: f64 = self.window.iter().map(|w| w * w).sum();
        let scale = self.d / (window_power * segments as f64);
        let density = acc
            .iter()
            .enumerate()
            .map(|(k, a)| {
                let one_sided = if k == 0 || (l.is_multiple_of(2) && k == l / 2) {
                    1.0
                } else {
                    2.0
                };
                one_sided * scale * a
            })
            .collect();
        let frequency = (0..self.bins())
            .map(|k| k as f64 / (l as f64 * self.d))
            .collect();
        Psd { frequency, density }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::ChaCha8Rng;
    use rand_core::{Rng, SeedableRng};

    fn uniform(rng: &mut ChaCha8Rng) -> f64 {
        (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Deterministic test signal shared with the scipy reference below.
    fn reference_signal() -> Vec<f64> {
        (0..100)
            .map(|n| {
                let n = n as f64;
                (0.37 * n).sin() + 0.3 * (0.011 * n * n).cos() + 0.002 * n
            })
            .collect()
    }

    /// Values from scipy 1.14.1: `scipy.signal.welch(x, fs=1/d, window='hann',
    /// nperseg=L, noverlap=N, detrend='constant', scaling='density')` for
    /// x_n = sin(0.37 n) + 0.3 cos(0.011 n²) + 0.002 n, n = 0 … 99.
    #[test]
    fn matches_scipy_reference() {
        let x = reference_signal();
        let cases: [(usize, f64, f64, &[f64]); 2] = [
            (
                16,
                0.5,
                0.01,
                &[
                    1.700434004347893e-02,
                    5.460131069074652e-02,
                    1.199836005191297e-02,
                    1.51210334773402e-03,
                    1.425106059612284e-03,
                    8.812349071071937e-04,
                    1.036883872711988e-04,
                    1.031527049983947e-06,
                    2.476134945389664e-08,
                ],
            ),
            (
                // overlap 0.3 → ⌊4.5⌋ = 4 samples = scipy noverlap=4.
                15,
                0.3,
                0.5,
                &[
                    4.923114152191676e-01,
                    2.500149024063902e+00,
                    5.946060652833004e-01,
                    7.46803433040875e-02,
                    6.5133090153899e-02,
                    2.327788674944861e-02,
                    7.232415991537341e-04,
                    3.209157928960486e-05,
                ],
            ),
        ];
        for (l, overlap, d, expected) in cases {
            let psd = welch(&x, d, l, overlap).expect("valid");
            assert_eq!(psd.density.len(), expected.len());
            for (k, (&got, &want)) in psd.density.iter().zip(expected).enumerate() {
                assert!(
                    (got - want).abs() <= 1e-9 * want.abs().max(1e-12),
                    "L={l} bin {k}: {got:e} vs {want:e}"
                );
                let f = k as f64 / (l as f64 * d);
                assert!((psd.frequency[k] - f).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn white_noise_is_flat_at_two_sigma_squared_d() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        // Uniform on [−a, a): variance a²/3.
        let a = 3.0;
        let sigma2 = a * a / 3.0;
        let d = 0.02;
        let x: Vec<f64> = (0..1 << 18)
            .map(|_| a * (2.0 * uniform(&mut rng) - 1.0))
            .collect();
        let psd = welch(&x, d, 256, 0.5).expect("valid");
        let level = 2.0 * sigma2 * d;
        let inner = &psd.density[1..psd.density.len() - 1];
        let mean = inner.iter().sum::<f64>() / inner.len() as f64;
        assert!((mean / level - 1.0).abs() < 0.02, "{mean} vs {level}");
        for (k, p) in inner.iter().enumerate() {
            assert!(
                (p / level - 1.0).abs() < 0.15,
                "bin {}: {p} vs {level}",
                k + 1
            );
        }
        // The DC and Nyquist bins carry no doubling: about half the level.
        let nyq = psd.density[psd.density.len() - 1];
        assert!((nyq / (0.5 * level) - 1.0).abs() < 0.25, "{nyq}");
        assert!((psd.total_power() / sigma2 - 1.0).abs() < 0.02);
    }

    #[test]
    fn sine_power_integrates_to_half_amplitude_squared() {
        let d = 1e-3;
        let (amp, f0) = (1.5, 62.5); // exactly bin 16 of a 256-sample segment
        let x: Vec<f64> = (0..20_000)
            .map(|n| amp * (2.0 * PI * f0 * n as f64 * d + 0.3).sin())
            .collect();
        let psd = welch(&x, d, 256, 0.5).expect("valid");
        let power = psd.total_power();
        assert!((power / (amp * amp / 2.0) - 1.0).abs() < 1e-3, "{power}");
        let peak =
            psd.density.iter().enumerate().fold(
                (0, 0.0),
                |best, (k, &p)| if p > best.1 { (k, p) } else { best },
            );
        assert_eq!(peak.0, 16);
        assert!((psd.frequency[peak.0] - f0).abs() < 1e-9);
        // A band around the peak holds essentially all of it (Hann main lobe ±2 bins).
        let band = psd.band_power(f0 - 3.0 * psd.resolution(), f0 + 3.0 * psd.resolution());
        assert!((band / power - 1.0).abs() < 1e-6);
    }

    #[test]
    fn parseval_holds_per_segment() {
        // ∑ P_k Δf = mean over segments of ∑ (x − x̄)² w² / ∑ w², computed in the time domain.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let x: Vec<f64> = (0..1_000).map(|_| uniform(&mut rng) - 0.2).collect();
        for (l, overlap) in [(64usize, 0.5), (63, 0.75), (100, 0.0)] {
            let psd = welch(&x, 0.1, l, overlap).expect("valid");
            let step = l - (overlap * l as f64).floor() as usize;
            let w: Vec<f64> = (0..l)
                .map(|n| (PI * n as f64 / l as f64).sin().powi(2))
                .collect();
            let w2: f64 = w.iter().map(|v| v * v).sum();
            let mut total = 0.0;
            let mut count = 0;
            let mut start = 0;
            while start + l <= x.len() {
                let seg = &x[start..start + l];
                let m = seg.iter().sum::<f64>() / l as f64;
                total += seg
                    .iter()
                    .zip(&w)
                    .map(|(v, wn)| (v - m).powi(2) * wn * wn)
                    .sum::<f64>()
                    / w2;
                count += 1;
                start += step;
            }
            let expected = total / count as f64;
            let got = psd.total_power();
            assert!(
                (got / expected - 1.0).abs() < 1e-12,
                "L={l}: {got} vs {expected}"
            );
        }
    }

    #[test]
    fn invalid_input_is_rejected() {
        let x = vec![0.0; 32];
        let path = |r: Result<Psd>| match r {
            Err(Error::Invalid { path, .. }) => path,
            other => panic!("expected Invalid, got {other:?}"),
        };
        assert_eq!(path(welch(&x, 0.0, 16, 0.5)), "d");
        assert_eq!(path(welch(&x, f64::NAN, 16, 0.5)), "d");
        assert_eq!(path(welch(&x, 1.0, 7, 0.5)), "segment_len");
        assert_eq!(path(welch(&x, 1.0, 33, 0.5)), "segment_len");
        assert_eq!(path(welch(&x, 1.0, 16, 1.0)), "overlap");
        assert_eq!(path(welch(&x, 1.0, 16, -0.1)), "overlap");
        assert_eq!(path(welch(&x, 1.0, 16, f64::NAN)), "overlap");
        let mut bad = x.clone();
        bad[5] = f64::INFINITY;
        assert_eq!(path(welch(&bad, 1.0, 16, 0.5)), "signal[5]");
        assert!(welch(&x, 1.0, 32, 0.99).is_ok());
    }
}
