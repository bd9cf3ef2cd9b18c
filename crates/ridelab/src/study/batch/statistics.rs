//! Monte Carlo statistics of one metric over a batch's successful runs.
//!
//! - mean x̄, sample standard deviation s (divisor n − 1), standard error s/√n and the
//!   two-sided confidence interval of the mean x̄ ± t_{1−α/2, n−1} s/√n (Student's t;
//!   exact for normal data, asymptotically right for any finite-variance metric);
//! - percentiles by linear interpolation between order statistics (Hyndman & Fan 1996,
//!   definition 7: NumPy's and R's default), so they match `numpy.percentile`;
//! - a histogram with Freedman–Diaconis bins (width 2 IQR n^(−1/3)), the empirical CDF,
//!   and the running mean with its confidence interval against the run count (in run
//!   order, so it does not depend on thread count).

use serde::Serialize;

/// Percentile levels reported, in percent.
pub const PERCENTILES: [f64; 7] = [1.0, 5.0, 25.0, 50.0, 75.0, 95.0, 99.0];

/// Summary statistics of one metric.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub n: usize,
    pub mean: f64,
    pub std: f64,
    /// Standard error of the mean, s/√n.
    pub sem: f64,
    /// 95 % confidence interval of the mean.
    pub mean_ci95: [f64; 2],
    pub min: f64,
    pub max: f64,
    /// (level in percent, value) for each of [`PERCENTILES`].
    pub percentiles: Vec<(f64, f64)>,
}

/// The p-th percentile (0 ≤ p ≤ 100) of sorted data, Hyndman–Fan definition 7.
pub fn percentile_sorted(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 1 {
        return sorted[0];
    }
    let h = (n - 1) as f64 * p / 100.0;
    let k = (h.floor() as usize).min(n - 2);
    sorted[k] + (h - k as f64) * (sorted[k + 1] - sorted[k])
}

/// P(|T| ≤ t) for Student's t with ν degrees of freedom, by the finite sums of
/// Abramowitz & Stegun 26.7.3 (ν odd) and 26.7.4 (ν even), θ = atan(t/√ν).
fn t_central_mass(t: f64, nu: u64) -> f64 {
    let theta = (t / (nu as f64).sqrt()).atan();
    let (s, c) = theta.sin_cos();
    let c2 = c * c;
    if nu % 2 == 1 {
        let mut sum = 0.0;
        if nu > 1 {
            // cosθ + (2/3)cos³θ + (2·4)/(3·5)cos⁵θ + … up to cos^(ν−2)θ.
            let mut term = c;
            sum = term;
            let mut k = 1u64;
            while 2 * k + 1 < nu {
                term *= c2 * (2 * k) as f64 / (2 * k + 1) as f64;
                sum += term;
                k += 1;
            }
        }
        2.0 / std::f64::consts::PI * (theta + s * sum)
    } else {
        // 1 + (1/2)cos²θ + (1·3)/(2·4)cos⁴θ + … up to cos^(ν−2)θ.
        let mut term = 1.0;
        let mut sum = 1.0;
        let mut k = 1u64;
        while 2 * k < nu {
            term *= c2 * (2 * k - 1) as f64 / (2 * k) as f64;
            sum += term;
            k += 1;
        }
        s * sum
    }
}

/// Student's t quantile t_{p, ν} for p ∈ (1/2, 1): bisection on the exact CDF for
/// ν ≤ 1000, the Cornish–Fisher expansion in 1/ν (A&S 26.7.5, error below 1e-12 there)
/// above.
pub fn t_quantile(p: f64, nu: u64) -> f64 {
    let z = super::distribution::normal_quantile(p);
    if nu > 1000 {
        let v = nu as f64;
        let (z3, z5, z7, z9) = (z.powi(3), z.powi(5), z.powi(7), z.powi(9));
        let g1 = (z3 + z) / 4.0;
        let g2 = (5.0 * z5 + 16.0 * z3 + 3.0 * z) / 96.0;
        let g3 = (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / 384.0;
        let g4 = (79.0 * z9 + 776.0 * z7 + 1482.0 * z5 - 1920.0 * z3 - 945.0 * z) / 92160.0;
        return z + g1 / v + g2 / (v * v) + g3 / v.powi(3) + g4 / v.powi(4);
    }
    let target = 2.0 * p - 1.0;
    let (mut lo, mut hi) = (0.0, z.max(1.0));
    while t_central_mass(hi, nu.max(1)) < target {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_central_mass(mid, nu.max(1)) < target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Summary of `values` (finite), or `None` when empty.
pub fn summarize(values: &[f64]) -> Option<Summary> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let std = if n > 1 {
        (values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    let sem = std / (n as f64).sqrt();
    let half = if n > 1 {
        t_quantile(0.975, (n - 1) as u64) * sem
    } else {
        f64::INFINITY
    };
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    Some(Summary {
        n,
        mean,
        std,
        sem,
        mean_ci95: [mean - half, mean + half],
        min: sorted[0],
        max: sorted[n - 1],
        percentiles: PERCENTILES
            .iter()
            .map(|&p| (p, percentile_sorted(&sorted, p)))
            .collect(),
    })
}

/// Histogram: bin edges (bins + 1) and counts. Freedman–Diaconis width, between 5 and
/// 100 bins; one bin around a constant metric.
pub fn histogram(values: &[f64]) -> (Vec<f64>, Vec<u64>) {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n == 0 {
        return (Vec::new(), Vec::new());
    }
    let (lo, hi) = (sorted[0], sorted[n - 1]);
    if hi <= lo {
        let w = lo.abs().max(1e-12) * 1e-3;
        return (vec![lo - w, lo + w], vec![n as u64]);
    }
    let iqr = percentile_sorted(&sorted, 75.0) - percentile_sorted(&sorted, 25.0);
    let width = 2.0 * iqr / (n as f64).cbrt();
    let bins = if width > 0.0 {
        ((hi - lo) / width).ceil() as usize
    } else {
        (n as f64).sqrt().ceil() as usize
    }
    .clamp(5, 100);
    let w = (hi - lo) / bins as f64;
    let edges: Vec<f64> = (0..=bins).map(|k| lo + k as f64 * w).collect();
    let mut counts = vec![0u64; bins];
    for x in &sorted {
        let k = (((x - lo) / w) as usize).min(bins - 1);
        counts[k] += 1;
    }
    (edges, counts)
}

/// Running mean and its 95 % confidence interval after n runs, for up to `points`
/// counts spaced evenly in log n from 2 to the total: (n, mean, low, high).
pub fn convergence(values: &[f64], points: usize) -> Vec<(usize, f64, f64, f64)> {
    let total = values.len();
    if total < 2 {
        return Vec::new();
    }
    let mut at: Vec<usize> = (0..points.max(2))
        .map(|k| {
            let f = k as f64 / (points.max(2) - 1) as f64;
            (2.0 * (total as f64 / 2.0).powf(f)).round() as usize
        })
        .map(|n| n.clamp(2, total))
        .collect();
    at.dedup();
    // Welford's running mean and sum of squares.
    let (mut mean, mut m2) = (0.0, 0.0);
    let mut out = Vec::with_capacity(at.len());
    let mut next = at.iter().peekable();
    for (i, x) in values.iter().enumerate() {
        let n = i + 1;
        let d = x - mean;
        mean += d / n as f64;
        m2 += d * (x - mean);
        if next.peek() == Some(&&n) {
            next.next();
            let sem = (m2 / (n - 1) as f64).sqrt() / (n as f64).sqrt();
            let half = t_quantile(0.975, (n - 1) as u64) * sem;
            out.push((n, mean, mean - half, mean + half));
        }
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_tables() {
        // Student's t, two-sided 95 % (A&S Table 26.10 / any statistics table).
        for (nu, t) in [
            (1, 12.706_204_736),
            (2, 4.302_652_730),
            (3, 3.182_446_305),
            (4, 2.776_445_105),
            (5, 2.570_581_836),
            (10, 2.228_138_852),
            (30, 2.042_272_456),
            (100, 1.983_971_519),
            (1000, 1.962_339_081),
            (100_000, 1.959_987_708),
        ] {
            let got = t_quantile(0.975, nu);
            assert!((got - t).abs() < 2e-9 * t, "nu = {nu}: {got} vs {t}");
        }
        // Continuity across the switch to the expansion.
        assert!((t_quantile(0.975, 1000) - t_quantile(0.975, 1001)).abs() < 1e-5);
    }

    #[test]
    fn percentiles_are_numpys() {
        // numpy.percentile([1, 2, 3, 4, 10], [0, 25, 50, 90, 100]) = [1, 2, 3, 7.6, 10].
        let v = [1.0, 2.0, 3.0, 4.0, 10.0];
        for (p, want) in [
            (0.0, 1.0),
            (25.0, 2.0),
            (50.0, 3.0),
            (90.0, 7.6),
            (100.0, 10.0),
        ] {
            assert!((percentile_sorted(&v, p) - want).abs() < 1e-12, "p = {p}");
        }
        let s = summarize(&v).unwrap();
        assert!((s.mean - 4.0).abs() < 1e-15);
        assert!((s.std - 12.5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn histogram_counts_everything_and_convergence_ends_at_the_mean() {
        let v: Vec<f64> = (0..1000)
            .map(|k| ((k * 7919) % 1000) as f64 / 1000.0)
            .collect();
        let (edges, counts) = histogram(&v);
        assert_eq!(edges.len(), counts.len() + 1);
        assert_eq!(counts.iter().sum::<u64>(), 1000);
        let c = convergence(&v, 50);
        let last = c.last().unwrap();
        assert_eq!(last.0, 1000);
        assert!((last.1 - summarize(&v).unwrap().mean).abs() < 1e-12);
        assert!(c.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
