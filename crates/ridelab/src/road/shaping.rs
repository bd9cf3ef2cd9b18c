//! The road as a shaping filter: a rational model of the ISO 8608 PSD in spatial
//! frequency, shared by the covariance analysis (which realises it in time at the
//! vehicle's speed) and by the road generator's `spectrum = "filter"` (which draws roads
//! with exactly its PSD).
//!
//! # The model
//!
//! With m = jn (n in cycles/m) the road height is white noise through
//!
//! R(m) = 1/(m + n_min) · F(m) · n_max/(m + n_max),
//! G_d(n) = G_d(n0) n0² |R(jn)|²  (one-sided, m³),
//!
//! so that G_d ≈ G_d(n0)(n/n0)^(−w) between the corners: the first factor gives the n⁻²
//! of w = 2 (flat below n_min, the classic first-order road), the last a roll-off above
//! n_max (so that the road rate has a finite variance), and F ≈ (n/n0)^γ with
//! γ = 1 − w/2 supplies the rest of the slope. For w = 2, F = 1 and the model is exact
//! in closed form. For other w (0 < w < 4), F is Oustaloup's recursive approximation of a
//! fractional power over [n_min/10, 10 n_max] (A. Oustaloup et al., "Frequency-band
//! complex noninteger differentiator: characterization and synthesis", IEEE Trans.
//! Circuits Syst. I 47(1), 2000):
//!
//! F(m) = K Π_{k=−N}^{N} (m + z_k)/(m + p_k),
//! z_k = n_b (n_h/n_b)^{(k + N + (1 − γ)/2)/(2N + 1)},
//! p_k = n_b (n_h/n_b)^{(k + N + (1 + γ)/2)/(2N + 1)},
//!
//! N = 3 (seven pole–zero pairs), K set so that |F(j n_r)| = (n_r/n0)^γ at the band's
//! geometric centre n_r = √(n_min n_max). [`ShapingFilter::fit_error_db`] states how far
//! the model's PSD is from the ISO law inside the band.

use super::iso8608::{Iso8608Settings, N0};
use num_complex::Complex64;

/// Oustaloup order N (2N + 1 pole–zero pairs) for w ≠ 2.
pub const OUSTALOUP_N: i32 = 3;
/// The fractional factor is fitted over [n_min/10, 10 n_max].
pub const OUSTALOUP_WIDEN: f64 = 10.0;

/// The rational road model of one set of ISO 8608 settings (module documentation), in
/// spatial frequency (cycles/m).
#[derive(Debug, Clone, PartialEq)]
pub struct ShapingFilter {
    /// G_d(n0) n0² (m³·cycles²/m²).
    pub level: f64,
    /// Corners n_min and n_max (cycles/m).
    pub n_min: f64,
    pub n_max: f64,
    /// Gain K and the (zero, pole) pairs of F (cycles/m); empty for w = 2.
    pub gain: f64,
    pub pairs: Vec<(f64, f64)>,
}

impl ShapingFilter {
    /// The model of `settings` (waviness in (0, 4); the caller validates the settings).
    pub fn new(settings: &Iso8608Settings) -> Self {
        let (a, c) = (settings.n_min, settings.n_max);
        let gamma = 1.0 - settings.waviness / 2.0;
        let mut f = ShapingFilter {
            level: settings.gd_n0 * N0 * N0,
            n_min: a,
            n_max: c,
            gain: 1.0,
            pairs: Vec::new(),
        };
        if gamma != 0.0 {
            let (nb, nh) = (a / OUSTALOUP_WIDEN, c * OUSTALOUP_WIDEN);
            let n = OUSTALOUP_N;
            let span = (2 * n + 1) as f64;
            for k in -n..=n {
                let z = nb * (nh / nb).powf((k + n) as f64 / span + (1.0 - gamma) / (2.0 * span));
                let p = nb * (nh / nb).powf((k + n) as f64 / span + (1.0 + gamma) / (2.0 * span));
                f.pairs.push((z, p));
            }
            let nr = (a * c).sqrt();
            f.gain = (nr / N0).powf(gamma) / f.fraction(nr).norm();
        }
        f
    }

    /// F(jn) (1 for w = 2).
    pub fn fraction(&self, n: f64) -> Complex64 {
        let m = Complex64::new(0.0, n);
        self.pairs
            .iter()
            .fold(Complex64::new(self.gain, 0.0), |acc, (z, p)| {
                acc * (m + z) / (m + p)
            })
    }

    /// The model's PSD G_d(n0) n0² |R(jn)|² (m³) at n ≥ 0 cycles/m.
    pub fn psd(&self, n: f64) -> f64 {
        let r = n / self.n_max;
        self.level * self.fraction(n).norm_sqr()
            / ((n * n + self.n_min * self.n_min) * (1.0 + r * r))
    }

    /// Largest |10 log10(G_model/G_ISO)| (dB) over [2 n_min, n_max/2] (200 log-spaced
    /// points), G_ISO = G_d(n0)(n/n0)^(−w): the corners' own share (about 0.97 dB at the
    /// ends, as for w = 2) plus the fit's ripple.
    pub fn fit_error_db(&self, settings: &Iso8608Settings) -> f64 {
        let (lo, hi) = (2.0 * self.n_min, self.n_max / 2.0);
        (0..200)
            .map(|k| {
                let n = lo * (hi / lo).powf(k as f64 / 199.0);
                let iso = settings.gd_n0 * (n / N0).powf(-settings.waviness);
                (10.0 * (self.psd(n) / iso).log10()).abs()
            })
            .fold(0.0, f64::max)
    }

    /// Number of states of the time-domain realisation: 2 + one per pole–zero pair.
    pub fn order(&self) -> usize {
        2 + self.pairs.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::iso8608::RoadClass;

    /// w = 2 is the closed form; for w = 1.5, 2.5 and 3 the model follows the ISO law
    /// within 1.1 dB inside [2 n_min, n_max/2] (the corners' 0.97 dB at the ends plus the
    /// ripple), and its local slope at the centre is −w within 0.05.
    #[test]
    fn follows_the_iso_law() {
        let base = Iso8608Settings::from_class(RoadClass::C);
        let f2 = ShapingFilter::new(&base);
        assert!(f2.pairs.is_empty());
        let n = 0.3;
        let closed = base.gd_n0 * N0 * N0
            / ((n * n + base.n_min.powi(2)) * (1.0 + (n / base.n_max).powi(2)));
        assert!((f2.psd(n) / closed - 1.0).abs() < 1e-14);
        for w in [1.5, 2.5, 3.0] {
            let s = Iso8608Settings {
                waviness: w,
                ..base
            };
            let f = ShapingFilter::new(&s);
            assert_eq!(f.order(), 9);
            let err = f.fit_error_db(&s);
            assert!(err < 1.1, "w = {w}: {err} dB");
            let nc = (s.n_min * s.n_max).sqrt();
            let slope = (f.psd(nc * 1.01).ln() - f.psd(nc / 1.01).ln()) / (1.01f64.ln() * 2.0);
            assert!((slope + w).abs() < 0.05, "w = {w}: slope {slope}");
        }
    }
}
