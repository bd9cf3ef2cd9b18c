//! ISO 8608 random profiles of any length, synthesised lazily in independent chunks.
//!
//! [`Iso8608Profile`] synthesises the whole range in one inverse FFT: exact, but its grid
//! and transform buffers grow with the length (about 450 MB for the two tracks of an hour
//! at 30 m/s). [`ChunkedIso8608Profile`] splits the range into chunks and synthesises each
//! only when a wheel reaches it, keeping the few most recently used.
//!
//! # Chunks
//!
//! The range [s_min, s_max] is cut into K = ⌈(s_max − s_min)/L⌉ chunk cores of equal
//! length L_c = (s_max − s_min)/K ≤ L, with L = max(2 000 m, 40/n_min) (the longest
//! wavelength 1/n_min fits at least 40 times, so each chunk resolves the band's lower
//! edge with Δn ≤ n_min/40). Chunk c is an independent [`Iso8608Profile`] on
//! [s_min + c·L_c − F/2, s_min + (c+1)·L_c + F/2] (clipped to the range), F =
//! max(200 m, 4/n_min) the crossfade length, its phases drawn from its own ChaCha8 stream:
//! the generator keyed by the 32-byte key drawn once from the scenario's stream (four
//! `next_u64`, little-endian) with `set_stream(c)`. A chunk therefore depends only on
//! (seed, track, chunk index), never on the order in which chunks are visited.
//!
//! # Crossfade
//!
//! Around each inner chunk boundary b, on |s − b| < F/2, the profile is
//!
//! z(s) = cos θ(u) · z_a(s) + sin θ(u) · z_b(s),  u = (s − b + F/2)/F,
//! θ(u) = (π/2)(3u² − 2u³),
//!
//! with z_a, z_b the two chunks meeting there. Because the chunks are independent and of
//! equal variance σ², E[z²] = (cos²θ + sin²θ) σ² = σ² at every s: the fade keeps the
//! variance (a linear fade would dip to σ²/2 mid-way). θ'(0) = θ'(1) = 0, so the height
//! and the slope z' = cos θ z_a' + sin θ z_b' + θ'(u)/F · (cos θ z_b − sin θ z_a) are
//! continuous (C¹, like the Hermite interpolant inside each chunk). Inside the fade the
//! correlation over a lag τ is cos(θ(s+τ) − θ(s)) R(τ) instead of R(τ): at most 17 % lower
//! at the longest wavelength τ = 1/n_min ≤ F/4 over the 2 × F/2 of each boundary, which
//! the PSD and variance tests bound.

use super::iso8608::{held_ends, Iso8608Profile, Iso8608Settings};
use super::Profile;
use crate::error::Result;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use std::f64::consts::FRAC_PI_2;
use std::sync::{Arc, Mutex};

/// Roads longer than this (m) are synthesised in chunks by the scenario builder; shorter
/// ones in one piece ([`Iso8608Profile`]), as before chunking existed. 10 km is 333 s at
/// 30 m/s; its one-piece grid holds about 570 000 points per track (about 27 MB with the
/// transform buffers).
pub const CHUNKED_ABOVE: f64 = 10_000.0;

/// Smallest chunk core length L (m), see the module documentation.
pub const MIN_CHUNK_LENGTH: f64 = 2_000.0;
/// Smallest crossfade length F (m).
pub const MIN_CROSSFADE: f64 = 200.0;
/// Chunks kept in memory per profile: the one under the front wheels, the previous one
/// (rear wheels a wheelbase behind, a rejected step) and the two of a crossfade.
const CACHED_CHUNKS: usize = 4;

/// An ISO 8608 profile synthesised lazily in independent, crossfaded chunks (module
/// documentation). Same [`Profile`] contract as [`Iso8608Profile`]: outside [s_min,
/// s_max] the height holds the end value and the slope is 0.
pub struct ChunkedIso8608Profile {
    settings: Iso8608Settings,
    s_min: f64,
    s_max: f64,
    /// Core length L_c (m).
    core: f64,
    /// Crossfade length F (m).
    crossfade: f64,
    chunks: usize,
    key: [u8; 32],
    /// Most recently used first.
    cache: Mutex<Vec<(usize, Arc<Iso8608Profile>)>>,
    h_start: f64,
    h_end: f64,
}

impl std::fmt::Debug for ChunkedIso8608Profile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ChunkedIso8608Profile")
            .field("settings", &self.settings)
            .field("s_min", &self.s_min)
            .field("s_max", &self.s_max)
            .field("core", &self.core)
            .field("crossfade", &self.crossfade)
            .field("chunks", &self.chunks)
            .finish()
    }
}

impl ChunkedIso8608Profile {
    /// A profile for `settings` on [s_min, s_max] (m), drawing its 32-byte chunk key from
    /// `rng` (four `next_u64`). Nothing is synthesised here except the first and last
    /// chunks (for the end values); the others come when first evaluated.
    ///
    /// Errors: those of [`Iso8608Profile::check_range`] on the whole range, and the grid
    /// limit of [`Iso8608Profile::check`] on the longest chunk (field paths `gd_n0` …
    /// `s_max`): there is no limit on the length itself.
    pub fn generate(
        settings: &Iso8608Settings,
        s_min: f64,
        s_max: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<Self> {
        Iso8608Profile::check_range(settings, s_min, s_max)?;
        let length = s_max - s_min;
        let nominal = MIN_CHUNK_LENGTH.max(40.0 / settings.n_min);
        let chunks = (length / nominal).ceil().max(1.0) as usize;
        let core = length / chunks as f64;
        let crossfade = MIN_CROSSFADE.max(4.0 / settings.n_min).min(core);
        // The longest chunk (an inner one) decides whether every chunk's grid fits.
        let longest = if chunks > 1 {
            (core + crossfade).min(length)
        } else {
            length
        };
        Iso8608Profile::check(settings, s_min, s_min + longest)?;
        let mut key = [0u8; 32];
        for word in key.chunks_exact_mut(8) {
            word.copy_from_slice(&rng.next_u64().to_le_bytes());
        }
        let mut profile = ChunkedIso8608Profile {
            settings: *settings,
            s_min,
            s_max,
            core,
            crossfade,
            chunks,
            key,
            cache: Mutex::new(Vec::with_capacity(CACHED_CHUNKS)),
            h_start: 0.0,
            h_end: 0.0,
        };
        profile.h_start = profile.with_chunk(0, |p| p.height(s_min));
        profile.h_end = profile.with_chunk(chunks - 1, |p| p.height(s_max));
        Ok(profile)
    }

    /// Chunk c's range [a_c, b_c] (m): its core widened by F/2 on each inner side.
    pub fn chunk_range(&self, c: usize) -> (f64, f64) {
        let half = 0.5 * self.crossfade;
        let a = if c == 0 {
            self.s_min
        } else {
            self.s_min + c as f64 * self.core - half
        };
        let b = if c + 1 >= self.chunks {
            self.s_max
        } else {
            self.s_min + (c + 1) as f64 * self.core + half
        };
        (a, b)
    }

    /// Chunk c synthesised on its own: its own ChaCha8 stream (key, stream c).
    pub fn synthesize_chunk(&self, c: usize) -> Iso8608Profile {
        let mut rng = ChaCha8Rng::from_seed(self.key);
        rng.set_stream(c as u64);
        let (a, b) = self.chunk_range(c);
        // `generate` checked the longest chunk, and the check is monotone in length.
        Iso8608Profile::synthesize(&self.settings, a, b, &mut rng)
    }

    /// Runs `f` on chunk c, synthesising it (and evicting the least recently used) if it
    /// is not cached.
    fn with_chunk<R>(&self, c: usize, f: impl FnOnce(&Iso8608Profile) -> R) -> R {
        // A poisoned lock only means another thread panicked while holding it; the cache
        // holds complete chunks or none, so it stays usable.
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(pos) = cache.iter().position(|(k, _)| *k == c) {
            if pos != 0 {
                let hit = cache.remove(pos);
                cache.insert(0, hit);
            }
        } else {
            let chunk = Arc::new(self.synthesize_chunk(c));
            if cache.len() == CACHED_CHUNKS {
                cache.pop();
            }
            cache.insert(0, (c, chunk));
        }
        f(&cache[0].1)
    }

    /// Height and slope inside [s_min, s_max]: one chunk, or two crossfaded.
    fn evaluate(&self, s: f64) -> (f64, f64) {
        let x = (s - self.s_min) / self.core;
        // Truncation of x ≥ 0 is floor, and x < 0 (or NaN) gives chunk 0 either way.
        let c = (x.max(0.0) as usize).min(self.chunks - 1);
        let offset = s - (self.s_min + c as f64 * self.core);
        let half = 0.5 * self.crossfade;
        if c > 0 && offset < half {
            self.blend(c - 1, (offset + half) / self.crossfade, s)
        } else if c + 1 < self.chunks && offset > self.core - half {
            self.blend(c, (offset - (self.core - half)) / self.crossfade, s)
        } else {
            self.with_chunk(c, |p| p.height_slope(s))
        }
    }

    /// The crossfade between chunk c and c + 1 at fade position u in [0, 1].
    fn blend(&self, c: usize, u: f64, s: f64) -> (f64, f64) {
        let u = u.clamp(0.0, 1.0);
        let theta = FRAC_PI_2 * u * u * (3.0 - 2.0 * u);
        let dtheta_ds = FRAC_PI_2 * 6.0 * u * (1.0 - u) / self.crossfade;
        let (za, dza) = self.with_chunk(c, |p| p.height_slope(s));
        let (zb, dzb) = self.with_chunk(c + 1, |p| p.height_slope(s));
        let (sin, cos) = theta.sin_cos();
        (
            cos * za + sin * zb,
            cos * dza + sin * dzb + dtheta_ds * (cos * zb - sin * za),
        )
    }

    /// Number of chunks K, core length L_c (m) and crossfade length F (m).
    pub fn layout(&self) -> (usize, f64, f64) {
        (self.chunks, self.core, self.crossfade)
    }

    /// Chunks currently held in memory (at most 4).
    pub fn cached_chunks(&self) -> usize {
        self.cache.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    /// The settings the profile was generated with.
    pub fn settings(&self) -> &Iso8608Settings {
        &self.settings
    }

    /// The generated range (s_min, s_max) in m.
    pub fn range(&self) -> (f64, f64) {
        (self.s_min, self.s_max)
    }
}

impl Profile for ChunkedIso8608Profile {
    /// The chunk (or crossfade) at s (m); z(s_min) for s < s_min and NaN, z(s_max) for
    /// s > s_max.
    fn height(&self, s: f64) -> f64 {
        self.height_slope(s).0
    }

    /// Slope (m/m) on [s_min, s_max]; 0 outside and for NaN.
    fn slope(&self, s: f64) -> f64 {
        self.height_slope(s).1
    }

    fn height_slope(&self, s: f64) -> (f64, f64) {
        held_ends(
            s,
            (self.s_min, self.s_max),
            (self.h_start, self.h_end),
            |s| self.evaluate(s),
        )
    }

    /// Empty, as for [`Iso8608Profile`]: C¹ everywhere inside the range, including the
    /// crossfades.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::psd::welch;
    use crate::road::iso8608::{RoadClass, N0};

    /// A class with n_min = 0.05 cycles/m: chunks of L = 2 000 m and fades of F = 200 m,
    /// small enough for quick tests of the chunk logic.
    fn quick_road(length: f64, seed: u64) -> ChunkedIso8608Profile {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let settings = Iso8608Settings {
            n_min: 0.05,
            ..Iso8608Settings::from_class(RoadClass::D)
        };
        ChunkedIso8608Profile::generate(&settings, 0.0, length, &mut rng).expect("valid settings")
    }

    fn road(class: RoadClass, length: f64, seed: u64) -> ChunkedIso8608Profile {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        ChunkedIso8608Profile::generate(&Iso8608Settings::from_class(class), 0.0, length, &mut rng)
            .expect("valid settings")
    }

    #[test]
    fn layout_follows_the_band() {
        let p = road(RoadClass::D, 100_000.0, 1);
        let (k, core, fade) = p.layout();
        // L = max(2000, 40/0.011) = 3636.4 m, K = ⌈100 000/3636.4⌉ = 28.
        assert_eq!(k, 28);
        assert!((core - 100_000.0 / 28.0).abs() < 1e-9);
        assert!((fade - 4.0 / 0.011).abs() < 1e-9);
        assert_eq!(p.chunk_range(0).0, 0.0);
        assert_eq!(p.chunk_range(27).1, 100_000.0);
        let (a, b) = p.chunk_range(5);
        assert!((a - (5.0 * core - fade / 2.0)).abs() < 1e-9);
        assert!((b - (6.0 * core + fade / 2.0)).abs() < 1e-9);
    }

    /// Away from the crossfades the profile is its chunk, bit for bit, and the chunk is
    /// the one-piece synthesis on the chunk's range from the chunk's own stream.
    #[test]
    fn cores_are_independent_one_piece_syntheses() {
        let p = quick_road(8_000.0, 7);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut key = [0u8; 32];
        for w in key.chunks_exact_mut(8) {
            w.copy_from_slice(&rng.next_u64().to_le_bytes());
        }
        for c in [0usize, 3, p.layout().0 - 1] {
            let mut chunk_rng = ChaCha8Rng::from_seed(key);
            chunk_rng.set_stream(c as u64);
            let (a, b) = p.chunk_range(c);
            let one = Iso8608Profile::generate(p.settings(), a, b, &mut chunk_rng).expect("valid");
            let (_, core, fade) = p.layout();
            let mid = c as f64 * core + 0.5 * core;
            for k in 0..50 {
                let s = mid - 0.49 * (core - fade) + k as f64 * 0.98 * (core - fade) / 50.0;
                assert_eq!(p.height_slope(s), one.height_slope(s), "chunk {c}, s = {s}");
            }
        }
    }

    /// Visiting the road backwards, or jumping about, gives the same bits as driving it.
    #[test]
    fn values_do_not_depend_on_visiting_order() {
        let forward = quick_road(12_000.0, 3);
        let backward = quick_road(12_000.0, 3);
        assert_eq!(forward.layout().0, 6);
        let points: Vec<f64> = (0..4000).map(|k| k as f64 * 2.999 + 0.3).collect();
        let a: Vec<(f64, f64)> = points.iter().map(|&s| forward.height_slope(s)).collect();
        let b: Vec<(f64, f64)> = points
            .iter()
            .rev()
            .map(|&s| backward.height_slope(s))
            .collect();
        let b: Vec<(f64, f64)> = b.into_iter().rev().collect();
        assert_eq!(a, b);
        assert!(forward.cached_chunks() <= CACHED_CHUNKS);
        let other = quick_road(12_000.0, 4);
        assert!((other.height(7_345.0) - forward.height(7_345.0)).abs() > 1e-6);
    }

    /// Height and slope continuous across every crossfade edge, and the slope the
    /// derivative of the height inside the fades.
    #[test]
    fn crossfades_are_c1() {
        let p = quick_road(10_000.0, 11);
        let (k, core, fade) = p.layout();
        assert_eq!((k, fade), (5, 200.0));
        for c in 1..k {
            let b = c as f64 * core;
            for edge in [b - fade / 2.0, b + fade / 2.0] {
                let (z0, d0) = p.height_slope(edge - 1e-7);
                let (z1, d1) = p.height_slope(edge + 1e-7);
                // Over 2·10⁻⁷ m the height moves by the slope times that, nothing more.
                assert!(
                    (z1 - z0 - 0.5 * (d0 + d1) * 2e-7).abs() < 1e-11,
                    "height jump at {edge}"
                );
                assert!((d0 - d1).abs() < 1e-5, "slope jump at {edge}: {d0} vs {d1}");
            }
            for j in 1..20 {
                let s = b - fade / 2.0 + j as f64 * fade / 20.0 + 0.013;
                let h = 1e-5;
                let fd = (p.height(s + h) - p.height(s - h)) / (2.0 * h);
                let sl = p.slope(s);
                assert!(
                    (fd - sl).abs() < 1e-5 * (1.0 + sl.abs()),
                    "s = {s}: {fd} vs {sl}"
                );
            }
        }
    }

    /// Over 40 km (11 chunks, crossfades included) the variance is the band integral
    /// within 2 % and the fitted class level within ±1 dB, as for the one-piece road.
    /// Sampled every 0.2 m (Nyquist 2.5 cycles/m): the band's top above it aliases onto
    /// 2.17–2.5 cycles/m, outside the fitted bins.
    #[test]
    fn long_road_keeps_the_iso_statistics() {
        let p = road(RoadClass::D, 40_000.0, 5);
        let s = p.settings();
        let dx = 0.2;
        let z: Vec<f64> = (0..200_000).map(|k| p.height(k as f64 * dx)).collect();
        let mean = z.iter().sum::<f64>() / z.len() as f64;
        let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / z.len() as f64;
        let expected = s.gd_n0 * N0 * N0 * (1.0 / s.n_min - 1.0 / s.n_max);
        assert!((var / expected - 1.0).abs() < 0.02, "{var} vs {expected}");
        let psd = welch(&z, dx, 2048, 0.5).expect("valid");
        let (lo, hi) = (2.0 * s.n_min, s.n_max / 2.0);
        let (mut sum, mut count) = (0.0, 0);
        for (&n, &g) in psd.frequency.iter().zip(&psd.density) {
            if n >= lo && n <= hi {
                sum += g.log10() + 2.0 * (n / N0).log10();
                count += 1;
            }
        }
        let db = 10.0 * (10f64.powf(sum / count as f64) / s.gd_n0).log10();
        assert!(db.abs() < 1.0, "{db:+.2} dB");
        assert!(p.cached_chunks() <= CACHED_CHUNKS);
    }

    #[test]
    fn holds_end_values_and_refuses_bad_ranges() {
        let p = road(RoadClass::C, 12_000.0, 2);
        assert_eq!(p.height(-1.0), p.height(0.0));
        assert_eq!(p.height(1e9), p.height(12_000.0));
        assert_eq!(p.slope(-1.0), 0.0);
        assert_eq!(p.slope(f64::NAN), 0.0);
        assert!(p.breakpoints().is_empty());
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let good = Iso8608Settings::from_class(RoadClass::C);
        let path = |r: Result<ChunkedIso8608Profile>| match r {
            Err(crate::error::Error::Invalid { path, .. }) => path,
            other => panic!("expected Invalid, got {other:?}"),
        };
        assert_eq!(
            path(ChunkedIso8608Profile::generate(&good, 0.0, -1.0, &mut rng)),
            "s_max"
        );
        // 500 km: beyond the one-piece grid limit (about 296 km for this band), fine here.
        let long =
            ChunkedIso8608Profile::generate(&good, 0.0, 5e5, &mut rng).expect("no length limit");
        assert!(long.height(4.9e5).is_finite());
        assert!(Iso8608Profile::check(&good, 0.0, 5e5).is_err());
        let tiny_band = Iso8608Settings {
            n_min: 1e-7,
            ..good
        };
        // L = 40/n_min = 4·10⁸ m: one chunk of that length exceeds the grid limit.
        assert_eq!(
            path(ChunkedIso8608Profile::generate(
                &tiny_band, 0.0, 1e9, &mut rng
            )),
            "s_max"
        );
    }
}
