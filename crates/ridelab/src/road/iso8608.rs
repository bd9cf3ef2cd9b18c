//! ISO 8608:2016 random road profiles.
//!
//! # Displacement PSD
//!
//! ISO 8608 classifies roads by the one-sided displacement PSD
//!
//! G_d(n) = G_d(n0) · (n/n0)^(−w),  n0 = 0.1 cycles/m,
//!
//! with n the spatial frequency (cycles/m), G_d in m³ (= m²/(cycles/m)) and the waviness
//! w = 2 by default. The class values G_d(n0) used here are the GEOMETRIC MEANS of the
//! class ranges (ISO 8608 Table 1): A 16, B 64, C 256, D 1024, E 4096, F 16384, G 65536,
//! H 262144 (× 10⁻⁶ m³). Some public generators use the class upper bounds, i.e. twice
//! these values (+3 dB); that is not done here.
//!
//! # Synthesis
//!
//! The band [n_min, n_max] is split into N equal bins of width Δn with
//! N = ⌈(n_max − n_min)·(s_max − s_min)⌉, so Δn = (n_max − n_min)/N ≤ 1/(s_max − s_min):
//! the components are spaced by Δn and the sum only repeats after 1/Δn ≥ s_max − s_min,
//! i.e. not within the generated range. With n_i = n_min + (i + ½)Δn (bin centres),
//!
//! z(s) = Σ_{i=0}^{N−1} √(2 G_d(n_i) Δn) · cos(2π n_i s + φ_i),
//!
//! (Shinozuka & Jan, J. Sound Vib. 25(1), 1972; ISO 8608 Annex C), φ_i uniform on
//! [0, 2π) drawn from the generator in the order i = 0, 1, …: φ_i = 2π·u_i with
//! u_i = (next_u64 ≫ 11)·2⁻⁵³ (the top 53 bits), so the stream depends only on the
//! ChaCha8 key stream, not on the `rand` crate's distribution code. Its variance is
//! Σ G_d(n_i) Δn ≈ ∫ G_d dn (for w = 2: G_d(n0)·n0²·(1/n_min − 1/n_max)).
//!
//! Heights z and analytic slopes z' are evaluated on a uniform grid s_j = s_min + j·ds
//! covering [s_min, s_max] with ds = 1/(M Δn), M the smallest 5-smooth integer
//! ≥ 20 n_max/Δn, hence ds ≤ 1/(20 n_max) (at least 20 points per shortest wavelength).
//! Because Δn·ds = 1/M exactly, both sums are one inverse FFT of length M each:
//! z_j = Re[e^{2πj n_c s'_j} · Σ_i C_i e^{2πj i j/M}], s'_j = j·ds, n_c = n_min + Δn/2,
//! C_i = a_i e^{j(φ_i + 2π n_i s_min)} (and j2πn_i C_i for the slope); this is exact up to
//! round-off and costs O(M log M). Between grid points the profile is the cubic Hermite
//! interpolant of (z_j, z'_j); its relative error for the shortest wavelength is about
//! 3·10⁻⁵ in height and 3·10⁻⁴ in slope.

use super::Profile;
use crate::error::{require_finite, require_positive, Error, Result};
use num_complex::Complex64;
use rand_chacha::ChaCha8Rng;
use rand_core::Rng;
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Reference spatial frequency n0 of ISO 8608 (cycles/m).
pub const N0: f64 = 0.1;
/// Default waviness w (dimensionless).
pub const DEFAULT_WAVINESS: f64 = 2.0;
/// Default lower band limit (cycles/m; wavelength 90.9 m), ISO 8608 §5.
pub const DEFAULT_N_MIN: f64 = 0.011;
/// Default upper band limit (cycles/m; wavelength 0.353 m), ISO 8608 §5.
pub const DEFAULT_N_MAX: f64 = 2.83;
/// Largest synthesis grid (points per FFT) accepted by [`Iso8608Profile::generate`].
pub const MAX_GRID_POINTS: usize = 1 << 24;

/// The highest upper band limit `n_max` accepted (cycles/m): a 1 cm wavelength.
pub const MAX_N_MAX: f64 = 100.0;

/// ISO 8608 road classes A (very good) … H (very poor).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RoadClass {
    /// G_d(n0) = 16 × 10⁻⁶ m³.
    A,
    /// G_d(n0) = 64 × 10⁻⁶ m³.
    B,
    /// G_d(n0) = 256 × 10⁻⁶ m³.
    C,
    /// G_d(n0) = 1024 × 10⁻⁶ m³.
    D,
    /// G_d(n0) = 4096 × 10⁻⁶ m³.
    E,
    /// G_d(n0) = 16384 × 10⁻⁶ m³.
    F,
    /// G_d(n0) = 65536 × 10⁻⁶ m³.
    G,
    /// G_d(n0) = 262144 × 10⁻⁶ m³.
    H,
}

impl RoadClass {
    /// All classes, A to H.
    pub const ALL: [RoadClass; 8] = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
        RoadClass::F,
        RoadClass::G,
        RoadClass::H,
    ];

    /// Class value G_d(n0) in m³: the geometric mean of the class range,
    /// 16·4^k × 10⁻⁶ m³ for class index k (A = 0 … H = 7), ISO 8608 Table 1.
    pub fn gd_n0(&self) -> f64 {
        let k = *self as i32;
        16.0e-6 * 4f64.powi(k)
    }

    /// Parses the class letter, case-sensitive: "A" … "H"; anything else is `None`.
    pub fn from_letter(letter: &str) -> Option<Self> {
        Some(match letter {
            "A" => RoadClass::A,
            "B" => RoadClass::B,
            "C" => RoadClass::C,
            "D" => RoadClass::D,
            "E" => RoadClass::E,
            "F" => RoadClass::F,
            "G" => RoadClass::G,
            "H" => RoadClass::H,
            _ => return None,
        })
    }

    /// The class letter "A" … "H".
    pub fn letter(&self) -> &'static str {
        match self {
            RoadClass::A => "A",
            RoadClass::B => "B",
            RoadClass::C => "C",
            RoadClass::D => "D",
            RoadClass::E => "E",
            RoadClass::F => "F",
            RoadClass::G => "G",
            RoadClass::H => "H",
        }
    }
}

/// The shape of the displacement PSD a profile is synthesised with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Spectrum {
    /// The ISO 8608 law G_d(n) = G_d(n0)(n/n0)^(−w) on [n_min, n_max], zero outside
    /// (sharp band edges): the road of ISO 8608 Annex C and of every shipped study.
    #[default]
    Band,
    /// The PSD of the shaping filter of the covariance analysis (`analysis::covariance`),
    /// G_d(n) = G_d(n0) n0² / ((n² + n_min²)(1 + (n/n_max)²)): the w = 2 law between the
    /// corners n_min and n_max, flat below n_min, falling as n⁻⁴ above n_max (a first-order
    /// road filter followed by a first-order low-pass, so that the road rate has a finite
    /// variance). Synthesised on (0, 20 n_max]. Only with w = 2. A road the covariance
    /// analysis describes exactly, for checking it against Monte Carlo runs.
    Filter,
}

/// The [`Spectrum::Filter`] road is synthesised up to this multiple of n_max: beyond it
/// the remaining road-rate variance is 3 % of the total and the height variance 0.003 %
/// (tails of n⁻² and n⁻⁴ spectra).
pub const FILTER_SYNTHESIS_SPAN: f64 = 20.0;

impl Spectrum {
    /// The scenario spelling: `band` or `filter`.
    pub fn name(&self) -> &'static str {
        match self {
            Spectrum::Band => "band",
            Spectrum::Filter => "filter",
        }
    }
}

/// Parameters of an ISO 8608 profile: G_d(n) = gd_n0 · (n/n0)^(−waviness) on
/// [n_min, n_max], n0 = 0.1 cycles/m (or the shaping filter's, see [`Spectrum`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Iso8608Settings {
    /// G_d(n0) in m³ (finite, > 0).
    pub gd_n0: f64,
    /// Waviness w (dimensionless, finite, > 0).
    pub waviness: f64,
    /// Lower spatial-frequency limit (cycles/m, finite, > 0).
    pub n_min: f64,
    /// Upper spatial-frequency limit (cycles/m, finite, > n_min).
    pub n_max: f64,
    /// PSD shape: the ISO band (default) or the covariance analysis' shaping filter's.
    #[serde(default)]
    pub spectrum: Spectrum,
}

/// A displacement PSD law G_d(n) (m³ at n cycles/m), see
/// [`Iso8608Settings::displacement_psd`].
#[derive(Debug, Clone, PartialEq)]
pub enum DisplacementPsd {
    /// The ISO 8608 power law gd_n0·(n/n0)^(−w).
    Band { gd_n0: f64, waviness: f64 },
    /// The rational shaping filter's PSD ([`super::shaping::ShapingFilter::psd`]).
    Filter(super::shaping::ShapingFilter),
}

impl DisplacementPsd {
    /// G_d(n) in m³, n > 0 in cycles/m.
    pub fn at(&self, n: f64) -> f64 {
        match self {
            DisplacementPsd::Band { gd_n0, waviness } => gd_n0 * (n / N0).powf(-waviness),
            DisplacementPsd::Filter(f) => f.psd(n),
        }
    }
}

impl Iso8608Settings {
    /// Settings of a class: G_d(n0) = [`RoadClass::gd_n0`], w = 2, band 0.011–2.83
    /// cycles/m.
    pub fn from_class(class: RoadClass) -> Self {
        Iso8608Settings {
            gd_n0: class.gd_n0(),
            waviness: DEFAULT_WAVINESS,
            n_min: DEFAULT_N_MIN,
            n_max: DEFAULT_N_MAX,
            spectrum: Spectrum::Band,
        }
    }

    /// Validated settings (see [`Iso8608Settings::validate`]).
    pub fn new(gd_n0: f64, waviness: f64, n_min: f64, n_max: f64) -> Result<Self> {
        let s = Iso8608Settings {
            gd_n0,
            waviness,
            n_min,
            n_max,
            spectrum: Spectrum::Band,
        };
        s.validate()?;
        Ok(s)
    }

    /// Checks gd_n0 > 0, waviness > 0, n_min > 0, n_max > n_min (all finite); the error
    /// path names the field (`gd_n0`, `waviness`, `n_min`, `n_max`).
    pub fn validate(&self) -> Result<()> {
        require_positive("gd_n0", self.gd_n0)?;
        require_positive("waviness", self.waviness)?;
        require_positive("n_min", self.n_min)?;
        require_finite("n_max", self.n_max)?;
        if self.spectrum == Spectrum::Filter && !(self.waviness > 0.0 && self.waviness < 4.0) {
            return Err(Error::invalid(
                "waviness",
                format!(
                    "spectrum = \"filter\" models waviness in (0, 4) (a rational shaping filter); got {}",
                    self.waviness
                ),
            ));
        }
        if self.n_max <= self.n_min {
            return Err(Error::invalid(
                "n_max",
                format!(
                    "must be greater than n_min = {} cycles/m, got {}",
                    self.n_min, self.n_max
                ),
            ));
        }
        // Wavelengths below 1 cm are texture that a tyre's contact patch (about 0.1 m
        // long) filters out, far outside ISO 8608's band (up to 2.83 cycles/m); above
        // this the grid (spacing 1/(20 n_max)) grows to millions of points per metre
        // driven (n_max = 2483 built 16 million points per track, 1.5 GB, in 3 s).
        if self.n_max > MAX_N_MAX {
            return Err(Error::invalid(
                "n_max",
                format!(
                    "{} cycles/m; allowed: above n_min and at most {MAX_N_MAX} cycles/m (a 1 cm wavelength)",
                    crate::number::format(self.n_max)
                ),
            ));
        }
        Ok(())
    }

    /// Displacement PSD G_d(n) = gd_n0·(n/n0)^(−w) in m³ at n cycles/m (ISO 8608 eq. (3)),
    /// for any n > 0 (the band limits are not applied here); for [`Spectrum::Filter`]
    /// gd_n0·n0²/((n² + n_min²)(1 + (n/n_max)²)).
    /// Builds the law on each call (for the filter, its Oustaloup sections): loops over
    /// many n use [`Iso8608Settings::psd_law`] once instead.
    pub fn displacement_psd(&self, n: f64) -> f64 {
        self.psd_law().at(n)
    }

    /// The displacement PSD law of these settings, built once for evaluation at many n.
    pub fn psd_law(&self) -> DisplacementPsd {
        match self.spectrum {
            Spectrum::Band => DisplacementPsd::Band {
                gd_n0: self.gd_n0,
                waviness: self.waviness,
            },
            Spectrum::Filter => DisplacementPsd::Filter(super::shaping::ShapingFilter::new(self)),
        }
    }

    /// The band the cosines are placed on (cycles/m): [n_min, n_max] for the ISO band,
    /// [0, 20 n_max] for the filter's shape (its PSD is finite at n = 0).
    pub fn synthesis_band(&self) -> (f64, f64) {
        match self.spectrum {
            Spectrum::Band => (self.n_min, self.n_max),
            Spectrum::Filter => (0.0, FILTER_SYNTHESIS_SPAN * self.n_max),
        }
    }

    /// Band variance ∫_{n_min}^{n_max} G_d(n) dn in m²:
    /// gd_n0·n0^w·(n_max^(1−w) − n_min^(1−w))/(1 − w), or gd_n0·n0·ln(n_max/n_min) for
    /// w = 1. For w = 2 this is gd_n0·n0²·(1/n_min − 1/n_max).
    /// For [`Spectrum::Filter`] with w = 2, by partial fractions with a = n_min, c = n_max
    /// and N = 20 n_max: ∫_0^N = gd_n0 n0² c²/(c² − a²)·(atan(N/a)/a − atan(N/c)/c); for
    /// other w by Simpson's rule in ln n over [10⁻⁶ n_min, N] (4 000 intervals) plus the
    /// flat part below.
    pub fn band_variance(&self) -> f64 {
        if self.spectrum == Spectrum::Filter && self.waviness != 2.0 {
            let f = super::shaping::ShapingFilter::new(self);
            let (lo, hi) = (1e-6 * self.n_min, self.synthesis_band().1);
            let steps = 4000;
            let h = (hi / lo).ln() / steps as f64;
            let g = |k: usize| {
                let n = lo * (k as f64 * h).exp();
                f.psd(n) * n
            };
            let mut sum = g(0) + g(steps);
            for k in 1..steps {
                sum += if k % 2 == 1 { 4.0 } else { 2.0 } * g(k);
            }
            return sum * h / 3.0 + f.psd(0.0) * lo;
        }
        if self.spectrum == Spectrum::Filter {
            let (a, c) = (self.n_min, self.n_max);
            let top = self.synthesis_band().1;
            return self.gd_n0 * N0 * N0 * c * c / (c * c - a * a)
                * ((top / a).atan() / a - (top / c).atan() / c);
        }
        let w = self.waviness;
        if (w - 1.0).abs() < 1e-12 {
            self.gd_n0 * N0 * (self.n_max / self.n_min).ln()
        } else {
            self.gd_n0 * N0.powf(w) * (self.n_max.powf(1.0 - w) - self.n_min.powf(1.0 - w))
                / (1.0 - w)
        }
    }
}

/// Uniform double on [0, 1) from the top 53 bits of one `next_u64`.
fn uniform01(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Smallest integer ≥ n whose only prime factors are 2, 3 and 5 (fast FFT sizes).
fn next_smooth(n: usize) -> usize {
    let mut m = n.max(1);
    loop {
        let mut r = m;
        for p in [2, 3, 5] {
            while r.is_multiple_of(p) {
                r /= p;
            }
        }
        if r == 1 {
            return m;
        }
        m += 1;
    }
}

/// A generated ISO 8608 random profile on [s_min, s_max] (m), stored as heights (m) and
/// slopes (m/m) on a uniform grid and evaluated by cubic Hermite interpolation (see the
/// module documentation for the synthesis). Outside [s_min, s_max] the height holds the
/// end value and the slope is 0.
#[derive(Clone)]
pub struct Iso8608Profile {
    settings: Iso8608Settings,
    s_min: f64,
    s_max: f64,
    ds: f64,
    delta_n: f64,
    n_components: usize,
    heights: Vec<f64>,
    slopes: Vec<f64>,
    h_start: f64,
    h_end: f64,
}

impl std::fmt::Debug for Iso8608Profile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Iso8608Profile")
            .field("settings", &self.settings)
            .field("s_min", &self.s_min)
            .field("s_max", &self.s_max)
            .field("ds", &self.ds)
            .field("delta_n", &self.delta_n)
            .field("n_components", &self.n_components)
            .field("grid_points", &self.heights.len())
            .finish()
    }
}

thread_local! {
    /// One FFT planner per thread: planning (twiddle factors, algorithm choice) costs
    /// about as much as the transform itself, and a batch generates thousands of roads of
    /// the same length. The planner returns the same algorithm for the same size, so the
    /// profiles are the same bits as with a fresh planner.
    static PLANNER: std::cell::RefCell<FftPlanner<f64>> = std::cell::RefCell::new(FftPlanner::new());
}

/// Scratch of at most this many points (16 MiB per buffer) is kept between roads.
const KEEP_SCRATCH_POINTS: usize = 1 << 20;

thread_local! {
    /// Height and slope transform buffers and the FFT's scratch, reused per thread.
    #[allow(clippy::type_complexity)]
    static SCRATCH: std::cell::RefCell<(Vec<Complex64>, Vec<Complex64>, Vec<Complex64>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new(), Vec::new())) };
}

/// The inverse FFT of length `m`, planned once per thread.
fn inverse_fft(m: usize) -> std::sync::Arc<dyn rustfft::Fft<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_inverse(m))
}

impl Iso8608Profile {
    /// Generates a profile for `settings` on [s_min, s_max] (m), drawing the N phases from
    /// `rng` (module documentation: sum of cosines on N = ⌈(n_max − n_min)(s_max − s_min)⌉
    /// bin centres, Δn ≤ 1/(s_max − s_min), grid ds = 1/(MΔn) ≤ 1/(20 n_max)).
    ///
    /// Errors: invalid settings (field path), non-finite `s_min` (`s_min`), `s_max` not
    /// finite or ≤ s_min (`s_max`), or a range × band so large that the synthesis grid
    /// would exceed [`MAX_GRID_POINTS`] (`s_max`).
    pub fn generate(
        settings: &Iso8608Settings,
        s_min: f64,
        s_max: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<Self> {
        Self::check(settings, s_min, s_max)?;
        Ok(Self::synthesize(settings, s_min, s_max, rng))
    }

    /// The checks of [`Iso8608Profile::generate`] without the synthesis: valid settings,
    /// a finite range with s_max > s_min, and a synthesis grid within
    /// [`MAX_GRID_POINTS`]. The grid grows with s_max − s_min, so a range that passes
    /// makes every shorter range with the same settings pass too.
    pub fn check(settings: &Iso8608Settings, s_min: f64, s_max: f64) -> Result<()> {
        Self::check_range(settings, s_min, s_max)?;
        let length = s_max - s_min;
        let m_target = Self::grid_target(settings, length);
        if !(m_target.is_finite() && m_target <= MAX_GRID_POINTS as f64) {
            return Err(Error::invalid(
                "s_max",
                format!(
                    "range of {} m with band {}–{} cycles/m needs about {m_target:.3e} \
                     grid points (limit {MAX_GRID_POINTS}); the range is the distance the \
                     wheels cover (road.speed × simulation.duration, plus the wheelbase): \
                     shorten it or narrow the band (n_min, n_max)",
                    crate::number::format(length),
                    crate::number::format(settings.n_min),
                    crate::number::format(settings.n_max)
                ),
            ));
        }
        Ok(())
    }

    /// The checks of [`Iso8608Profile::check`] without the grid limit: valid settings
    /// and a finite range with s_max > s_min (the chunked profile's whole range).
    pub fn check_range(settings: &Iso8608Settings, s_min: f64, s_max: f64) -> Result<()> {
        settings.validate()?;
        require_finite("s_min", s_min)?;
        require_finite("s_max", s_max)?;
        let length = s_max - s_min;
        if !(length.is_finite() && length > 0.0) {
            return Err(Error::invalid(
                "s_max",
                format!(
                    "must be a finite distance greater than s_min = {} m, got {} m (the range \
                     the wheels cover: road.speed × simulation.duration, the wheelbase)",
                    crate::number::format(s_min),
                    crate::number::format(s_max)
                ),
            ));
        }
        Ok(())
    }

    /// Number of components N = ⌈(n_max − n_min)·length⌉ (at least 1) and the grid size
    /// target M ≥ 20 n_top / Δn = 20 n_top · N / (n_top − n_low), both as floats, over the
    /// synthesis band [n_low, n_top].
    /// The top is the synthesis band's (n_max for the ISO band, 20 n_max for the
    /// filter's shape), so that every synthesised wavelength gets 20 grid points.
    fn components_and_grid(settings: &Iso8608Settings, length: f64) -> (f64, f64) {
        let (lo, hi) = settings.synthesis_band();
        let band = hi - lo;
        let n_comp = (band * length).ceil().max(1.0);
        (n_comp, (20.0 * hi * n_comp / band).ceil())
    }

    fn grid_target(settings: &Iso8608Settings, length: f64) -> f64 {
        Self::components_and_grid(settings, length).1
    }

    /// The synthesis of [`Iso8608Profile::generate`] for arguments that passed
    /// [`Iso8608Profile::check`].
    pub(crate) fn synthesize(
        settings: &Iso8608Settings,
        s_min: f64,
        s_max: f64,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let length = s_max - s_min;
        let (lo, hi) = settings.synthesis_band();
        let band = hi - lo;
        let (n_comp_f, m_target) = Self::components_and_grid(settings, length);
        let n_comp = n_comp_f as usize;
        let m = next_smooth(m_target as usize);
        let delta_n = band / n_comp as f64;
        let ds = 1.0 / (m as f64 * delta_n);
        let n_c = lo + 0.5 * delta_n;
        let law = settings.psd_law();

        // The transform buffers are per-thread scratch, reused from road to road: a batch
        // generates thousands of roads, and fresh megabyte buffers each time cost more in
        // page faults (the allocator returns them to the system) than the FFT itself.
        SCRATCH.with(|cell| -> Self {
            let mut guard = cell.borrow_mut();
            let (hbuf, dbuf, scratch) = &mut *guard;
            for b in [&mut *hbuf, &mut *dbuf] {
                b.clear();
                b.resize(m, Complex64::new(0.0, 0.0));
            }
            for (i, (h, d)) in hbuf
                .iter_mut()
                .zip(dbuf.iter_mut())
                .take(n_comp)
                .enumerate()
            {
                let n_i = n_c + i as f64 * delta_n;
                let amp = (2.0 * law.at(n_i) * delta_n).sqrt();
                let phi = 2.0 * PI * uniform01(rng);
                // Phase at s_min, reduced mod 1 cycle before scaling by 2π to keep precision.
                let start = 2.0 * PI * (n_i * s_min).rem_euclid(1.0);
                let c = Complex64::from_polar(amp, phi + start);
                *h = c;
                *d = c * Complex64::new(0.0, 2.0 * PI * n_i);
            }
            let ifft = inverse_fft(m);
            scratch.clear();
            scratch.resize(ifft.get_inplace_scratch_len(), Complex64::new(0.0, 0.0));
            ifft.process_with_scratch(hbuf, scratch);
            ifft.process_with_scratch(dbuf, scratch);

            // Grid points j = 0 … n_intervals with s_j = s_min + j ds ≥ s_max at the end.
            let n_intervals = ((length / ds) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
            let n_points = n_intervals + 1;
            let mut heights = Vec::with_capacity(n_points);
            let mut slopes = Vec::with_capacity(n_points);
            let carrier_step = n_c * ds; // cycles per grid step of the bin-0 carrier
            for j in 0..n_points {
                let carrier =
                    Complex64::from_polar(1.0, 2.0 * PI * (carrier_step * j as f64).fract());
                let k = j % m;
                heights.push((carrier * hbuf[k]).re);
                slopes.push((carrier * dbuf[k]).re);
            }

            let mut profile = Iso8608Profile {
                settings: *settings,
                s_min,
                s_max,
                ds,
                delta_n,
                n_components: n_comp,
                heights,
                slopes,
                h_start: 0.0,
                h_end: 0.0,
            };
            profile.h_start = profile.heights[0];
            profile.h_end = profile.hermite(s_max).0;
            // Keep ordinary sizes for the next road; give a very long road's back.
            if m > KEEP_SCRATCH_POINTS {
                *guard = (Vec::new(), Vec::new(), Vec::new());
            }
            profile
        })
    }

    /// Cubic Hermite interpolation of (height, slope) at `s` in [s_min, s_max]:
    /// with t = (s − s_k)/ds, h = h00 z_k + h10 ds z'_k + h01 z_{k+1} + h11 ds z'_{k+1},
    /// h00 = (1 + 2t)(1 − t)², h10 = t(1 − t)², h01 = t²(3 − 2t), h11 = t²(t − 1), and the
    /// slope is the exact derivative dh/ds of that cubic.
    fn hermite(&self, s: f64) -> (f64, f64) {
        let x = ((s - self.s_min) / self.ds).max(0.0);
        let last = self.heights.len() - 2;
        // x ≥ 0, so truncation is floor (without the libm call `floor` is on x86-64's
        // baseline: 15 % of an MR sedan run was in this function).
        let k = (x as usize).min(last);
        let t = x - k as f64;
        let (z0, z1) = (self.heights[k], self.heights[k + 1]);
        let (m0, m1) = (self.slopes[k], self.slopes[k + 1]);
        let u = 1.0 - t;
        let h00 = (1.0 + 2.0 * t) * u * u;
        let h10 = t * u * u;
        let h01 = t * t * (3.0 - 2.0 * t);
        let h11 = t * t * (t - 1.0);
        let z = h00 * z0 + h10 * self.ds * m0 + h01 * z1 + h11 * self.ds * m1;
        let dz = 6.0 * t * (t - 1.0) * (z0 - z1) / self.ds
            + (1.0 - 4.0 * t + 3.0 * t * t) * m0
            + (3.0 * t * t - 2.0 * t) * m1;
        (z, dz)
    }

    /// The grid: first point s0 = s_min (m), spacing ds (m) and the heights (m) at
    /// s0 + j·ds. The last point is at or up to one ds beyond s_max.
    pub fn samples(&self) -> (f64, f64, &[f64]) {
        (self.s_min, self.ds, &self.heights)
    }

    /// Analytic slopes dz/ds (m/m) at the grid points of [`Iso8608Profile::samples`].
    pub fn grid_slopes(&self) -> &[f64] {
        &self.slopes
    }

    /// Realised r.m.s. height (m): √(mean of z_j²) over the grid points with s_j ≤ s_max
    /// (mean included, not removed).
    pub fn rms(&self) -> f64 {
        let n =
            (((self.s_max - self.s_min) / self.ds).floor() as usize + 1).min(self.heights.len());
        let sum: f64 = self.heights[..n].iter().map(|z| z * z).sum();
        (sum / n as f64).sqrt()
    }

    /// Spectral r.m.s. height (m): √(Σ G_d(n_i) Δn), the r.m.s. of the sum of cosines
    /// over an infinite record (the midpoint-rule value of √∫ G_d dn).
    pub fn spectral_rms(&self) -> f64 {
        let s = &self.settings;
        let law = s.psd_law();
        (0..self.n_components)
            .map(|i| {
                let n_i = s.synthesis_band().0 + (i as f64 + 0.5) * self.delta_n;
                law.at(n_i) * self.delta_n
            })
            .sum::<f64>()
            .sqrt()
    }

    /// The settings the profile was generated with.
    pub fn settings(&self) -> &Iso8608Settings {
        &self.settings
    }

    /// The generated range (s_min, s_max) in m.
    pub fn range(&self) -> (f64, f64) {
        (self.s_min, self.s_max)
    }

    /// Frequency spacing Δn (cycles/m) and number N of cosine components.
    pub fn components(&self) -> (f64, usize) {
        (self.delta_n, self.n_components)
    }
}

impl Profile for Iso8608Profile {
    /// Cubic Hermite interpolant of the grid (m); z(s_min) for s < s_min (and for NaN),
    /// z(s_max) for s > s_max.
    fn height(&self, s: f64) -> f64 {
        self.height_slope(s).0
    }

    /// Derivative of the Hermite interpolant (m/m) on [s_min, s_max]; 0 outside (and for
    /// NaN).
    fn slope(&self, s: f64) -> f64 {
        self.height_slope(s).1
    }

    fn height_slope(&self, s: f64) -> (f64, f64) {
        held_ends(
            s,
            (self.s_min, self.s_max),
            (self.h_start, self.h_end),
            |s| self.hermite(s),
        )
    }

    /// Empty: the interpolant is C¹ (height and slope continuous) everywhere inside the
    /// range, but its second derivative jumps at every grid point (spacing ds) and the
    /// slope jumps to 0 at s_min and s_max; those are not reported, since they are far too
    /// many to land a step on and the jumps are small.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }
}

/// The [`Profile`] contract at the ends of a profile synthesised on [s_min, s_max] whose
/// inside is `inside(s)` = (height, slope): the height holds z(s_min) = `h_start` below
/// the range (and for NaN) and z(s_max) = `h_end` above it; the slope is the inside's on
/// the closed range and 0 outside (and for NaN). Shared by [`Iso8608Profile`] and the
/// chunked profile, which differ only inside.
pub(super) fn held_ends(
    s: f64,
    (s_min, s_max): (f64, f64),
    (h_start, h_end): (f64, f64),
    inside: impl Fn(f64) -> (f64, f64),
) -> (f64, f64) {
    if s > s_min && s < s_max {
        inside(s)
    } else if s.is_nan() {
        (h_start, 0.0)
    } else {
        let h = if s <= s_min { h_start } else { h_end };
        let slope = if s == s_min || s == s_max {
            inside(s).1
        } else {
            0.0
        };
        (h, slope)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::psd::welch;
    use rand_core::SeedableRng;

    fn road(class: RoadClass, length: f64, seed: u64) -> Iso8608Profile {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        Iso8608Profile::generate(&Iso8608Settings::from_class(class), 0.0, length, &mut rng)
            .expect("valid settings")
    }

    #[test]
    fn class_values_and_letters() {
        let expected = [
            16.0, 64.0, 256.0, 1024.0, 4096.0, 16384.0, 65536.0, 262144.0,
        ];
        for (c, e) in RoadClass::ALL.iter().zip(expected) {
            assert!((c.gd_n0() / (e * 1e-6) - 1.0).abs() < 1e-15, "{c:?}");
            assert_eq!(RoadClass::from_letter(c.letter()), Some(*c));
        }
        assert_eq!(RoadClass::from_letter("d"), None);
        assert_eq!(RoadClass::from_letter("I"), None);
        assert_eq!(RoadClass::from_letter(""), None);
    }

    /// Fitted G_d(n0) within ±1 dB of the class value. The road is 2000 m long and sampled
    /// every 0.1 m (Nyquist 5 cycles/m > n_max); Welch with 2048-sample (204.8 m) segments
    /// gives Δn = 0.0049 cycles/m. The fit uses only bins in [2 n_min, n_max/2]: near n_min
    /// the Hann main lobe (±2 bins ≈ ±0.01 cycles/m) smears the abrupt band edge where the
    /// spectrum is largest, and near n_max the spectrum drops to zero so leakage and
    /// the finite sampling bias the top bins.
    #[test]
    fn fitted_class_level_within_one_db() {
        for (class, seed) in [(RoadClass::D, 1u64), (RoadClass::A, 2), (RoadClass::H, 3)] {
            let p = road(class, 2000.0, seed);
            let dx = 0.1;
            let z: Vec<f64> = (0..20_000).map(|k| p.height(k as f64 * dx)).collect();
            let psd = welch(&z, dx, 2048, 0.5).expect("valid");
            let s = p.settings();
            let (lo, hi) = (2.0 * s.n_min, s.n_max / 2.0);
            let mut sum = 0.0;
            let mut count = 0;
            for (&n, &g) in psd.frequency.iter().zip(&psd.density) {
                if n >= lo && n <= hi {
                    // log10 G = log10 G_d(n0) − w log10(n/n0), w = 2 fixed.
                    sum += g.log10() + 2.0 * (n / N0).log10();
                    count += 1;
                }
            }
            assert!(count > 200);
            let fit = 10f64.powf(sum / count as f64);
            let db = 10.0 * (fit / class.gd_n0()).log10();
            assert!(db.abs() < 1.0, "class {class:?}: {db:+.2} dB");
        }
    }

    /// The filter's shape: variance equal to the closed form of `band_variance` (checked
    /// here against a midpoint sum) within 2 %, and the Welch PSD over G_d(n) within ±1 dB
    /// on average, including below n_min where the ISO band would be empty and above n_max;
    /// waviness other than 2 is refused.
    #[test]
    fn filter_spectrum_has_the_filter_psd() {
        let settings = Iso8608Settings {
            n_min: 0.05,
            n_max: 0.5,
            spectrum: Spectrum::Filter,
            ..Iso8608Settings::from_class(RoadClass::C)
        };
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let p = Iso8608Profile::generate(&settings, 0.0, 4000.0, &mut rng).expect("valid");
        let top = settings.synthesis_band().1;
        let steps = 2_000_000;
        let h = top / steps as f64;
        let midpoint: f64 = (0..steps)
            .map(|k| settings.displacement_psd((k as f64 + 0.5) * h) * h)
            .sum();
        assert!((settings.band_variance() / midpoint - 1.0).abs() < 1e-6);
        let dx = 0.05;
        let z: Vec<f64> = (0..80_000).map(|k| p.height(k as f64 * dx)).collect();
        let mean = z.iter().sum::<f64>() / z.len() as f64;
        let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / z.len() as f64;
        let expected = settings.band_variance();
        assert!((var / expected - 1.0).abs() < 0.02, "{var} vs {expected}");
        let psd = welch(&z, dx, 4096, 0.5).expect("valid");
        let (mut sum, mut count) = (0.0, 0);
        for (&n, &d) in psd.frequency.iter().zip(&psd.density) {
            if (0.02..=2.0).contains(&n) {
                sum += (d / settings.displacement_psd(n)).log10();
                count += 1;
            }
        }
        let db = 10.0 * sum / count as f64;
        assert!(db.abs() < 1.0, "{db:+.2} dB");
        let bad = Iso8608Settings {
            waviness: 4.5,
            ..settings
        };
        assert!(matches!(bad.validate(), Err(Error::Invalid { path, .. }) if path == "waviness"));
        // w = 2.5: the rational model's PSD and its numerically integrated variance.
        let w25 = Iso8608Settings {
            waviness: 2.5,
            ..settings
        };
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let p = Iso8608Profile::generate(&w25, 0.0, 4000.0, &mut rng).expect("valid");
        let z: Vec<f64> = (0..80_000).map(|k| p.height(k as f64 * dx)).collect();
        let mean = z.iter().sum::<f64>() / z.len() as f64;
        let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / z.len() as f64;
        let expected = w25.band_variance();
        assert!((var / expected - 1.0).abs() < 0.03, "{var} vs {expected}");
        let psd = welch(&z, dx, 4096, 0.5).expect("valid");
        let (mut sum, mut count) = (0.0, 0);
        for (&n, &d) in psd.frequency.iter().zip(&psd.density) {
            if (0.02..=2.0).contains(&n) {
                sum += (d / w25.displacement_psd(n)).log10();
                count += 1;
            }
        }
        assert!((10.0 * sum / count as f64).abs() < 1.0);
    }

    #[test]
    fn same_seed_same_profile_different_seed_different() {
        let a = road(RoadClass::C, 300.0, 42);
        let b = road(RoadClass::C, 300.0, 42);
        let c = road(RoadClass::C, 300.0, 43);
        assert_eq!(a.samples().2, b.samples().2);
        assert_eq!(a.grid_slopes(), b.grid_slopes());
        for s in [0.0, 17.3, 299.99] {
            assert_eq!(a.height(s), b.height(s));
        }
        let diff = a
            .samples()
            .2
            .iter()
            .zip(c.samples().2)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(diff > 0.1 * a.rms(), "{diff}");
    }

    #[test]
    fn variance_matches_band_integral() {
        for (class, seed, length) in [
            (RoadClass::D, 5u64, 1000.0),
            (RoadClass::B, 6, 500.0),
            (RoadClass::F, 7, 2000.0),
        ] {
            let p = road(class, length, seed);
            let s = p.settings();
            // Closed form for w = 2, independent of band_variance().
            let expected = s.gd_n0 * N0 * N0 * (1.0 / s.n_min - 1.0 / s.n_max);
            assert!((s.band_variance() / expected - 1.0).abs() < 1e-12);
            let (_, _, z) = p.samples();
            let n = z.len() - 1;
            let mean = z[..n].iter().sum::<f64>() / n as f64;
            let var = z[..n].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
            assert!(
                (var / expected - 1.0).abs() < 0.02,
                "{class:?}: {var} vs {expected}"
            );
            // The spectral variance Σ G_d(n_i) Δn is the midpoint rule for ∫ G_d dn; on the
            // convex n⁻² law it is low by (Δn²/24)·∫ G_d'' dn, i.e. relative to the integral
            // Δn²/12 · (n_min⁻³ − n_max⁻³)/(n_min⁻¹ − n_max⁻¹) (0.07 % at 1000 m).
            let spectral = p.spectral_rms().powi(2);
            let dn = p.components().0;
            let midpoint_bias = dn * dn / 12.0 * (s.n_min.powi(-3) - s.n_max.powi(-3))
                / (1.0 / s.n_min - 1.0 / s.n_max);
            assert!(spectral < expected);
            assert!((1.0 - spectral / expected - midpoint_bias).abs() < 0.05 * midpoint_bias);
        }
    }

    /// The FFT synthesis against a direct evaluation of Σ a_i cos(2π n_i s + φ_i) with the
    /// phases re-drawn from the same seed as documented (top 53 bits of next_u64).
    #[test]
    fn matches_direct_cosine_sum() {
        let settings = Iso8608Settings::from_class(RoadClass::E);
        let (s_min, s_max) = (1234.5, 1434.5);
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let p = Iso8608Profile::generate(&settings, s_min, s_max, &mut rng).expect("valid");
        let band = settings.n_max - settings.n_min;
        let n_comp = (band * (s_max - s_min)).ceil() as usize;
        let dn = band / n_comp as f64;
        assert_eq!(p.components(), (dn, n_comp));
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let comps: Vec<(f64, f64, f64)> = (0..n_comp)
            .map(|i| {
                let n = settings.n_min + (i as f64 + 0.5) * dn;
                let a = (2.0 * settings.gd_n0 * (n / 0.1).powi(-2) * dn).sqrt();
                let phi = 2.0 * PI * (rng.next_u64() >> 11) as f64 / 2f64.powi(53);
                (n, a, phi)
            })
            .collect();
        let slope_rms = (comps
            .iter()
            .map(|(n, a, _)| (a * 2.0 * PI * n).powi(2) / 2.0))
        .sum::<f64>()
        .sqrt();
        let rms = p.spectral_rms();
        for k in 0..200 {
            let s = s_min + 0.7 + k as f64 * 0.9917;
            let (mut z, mut dz) = (0.0, 0.0);
            for &(n, a, phi) in &comps {
                let arg = 2.0 * PI * n * s + phi;
                z += a * arg.cos();
                dz -= a * 2.0 * PI * n * arg.sin();
            }
            assert!(
                (p.height(s) - z).abs() < 1e-5 * rms,
                "s={s}: {} vs {z}",
                p.height(s)
            );
            assert!(
                (p.slope(s) - dz).abs() < 1e-3 * slope_rms,
                "s={s}: {} vs {dz}",
                p.slope(s)
            );
        }
    }

    #[test]
    fn hermite_slope_is_derivative_of_height() {
        let p = road(RoadClass::D, 100.0, 8);
        let (_, ds, _) = p.samples();
        assert!(ds <= 1.0 / (20.0 * DEFAULT_N_MAX));
        let h = 1e-6;
        for k in 0..500 {
            let s = 0.5 + k as f64 * 0.1987;
            let fd = (p.height(s + h) - p.height(s - h)) / (2.0 * h);
            let sl = p.slope(s);
            assert!(
                (fd - sl).abs() < 1e-6 * (1.0 + sl.abs()),
                "s={s}: {fd} vs {sl}"
            );
        }
        // Grid points reproduce the stored values exactly.
        let (s0, ds, z) = p.samples();
        for j in [0usize, 1, 17, 1000] {
            let s = s0 + j as f64 * ds;
            assert!((p.height(s) - z[j]).abs() < 1e-12);
            assert!((p.slope(s) - p.grid_slopes()[j]).abs() < 1e-9);
        }
    }

    #[test]
    fn holds_end_values_outside_range() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let settings = Iso8608Settings::from_class(RoadClass::C);
        let p = Iso8608Profile::generate(&settings, 10.0, 60.0, &mut rng).expect("valid");
        assert_eq!(p.height(-5.0), p.height(10.0));
        assert_eq!(p.height(1e9), p.height(60.0));
        assert!((p.height(60.0) - p.height(60.0 - 1e-9)).abs() < 1e-9);
        assert_eq!(p.slope(9.99), 0.0);
        assert_eq!(p.slope(60.01), 0.0);
        assert_eq!(p.slope(f64::NAN), 0.0);
        assert!(p.height(f64::NAN).is_finite());
        assert!(p.breakpoints().is_empty());
        assert!(p.height(10.0) != 0.0);
    }

    #[test]
    fn invalid_settings_name_the_field() {
        let path = |r: Result<Iso8608Settings>| match r {
            Err(Error::Invalid { path, .. }) => path,
            other => panic!("expected Invalid, got {other:?}"),
        };
        assert_eq!(path(Iso8608Settings::new(0.0, 2.0, 0.011, 2.83)), "gd_n0");
        assert_eq!(
            path(Iso8608Settings::new(1e-6, -1.0, 0.011, 2.83)),
            "waviness"
        );
        assert_eq!(path(Iso8608Settings::new(1e-6, 2.0, 0.0, 2.83)), "n_min");
        assert_eq!(path(Iso8608Settings::new(1e-6, 2.0, 0.5, 0.5)), "n_max");
        assert_eq!(
            path(Iso8608Settings::new(1e-6, 2.0, 0.5, f64::INFINITY)),
            "n_max"
        );
        assert!(Iso8608Settings::new(1e-6, 2.0, 0.011, 2.83).is_ok());

        let gen_path = |settings: Iso8608Settings, a: f64, b: f64| {
            let mut rng = ChaCha8Rng::seed_from_u64(0);
            match Iso8608Profile::generate(&settings, a, b, &mut rng) {
                Err(Error::Invalid { path, .. }) => path,
                other => panic!("expected Invalid, got {other:?}"),
            }
        };
        let good = Iso8608Settings::from_class(RoadClass::A);
        let bad = Iso8608Settings {
            n_max: 0.001,
            ..good
        };
        assert_eq!(gen_path(bad, 0.0, 10.0), "n_max");
        assert_eq!(gen_path(good, 0.0, 0.0), "s_max");
        assert_eq!(gen_path(good, 0.0, -1.0), "s_max");
        assert_eq!(gen_path(good, f64::NAN, 1.0), "s_min");
        assert_eq!(gen_path(good, 0.0, 1e9), "s_max");
    }
}
