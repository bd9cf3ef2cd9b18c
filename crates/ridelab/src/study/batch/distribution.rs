//! Distributions of a Monte Carlo design, each drawn through its quantile function
//! x = Q(u) from one uniform u ∈ (0, 1), so that a run's parameters depend only on its
//! own random stream and a truncated distribution costs no rejection loop.
//!
//! - uniform on [a, b]: Q(u) = a + (b − a) u;
//! - log-uniform on [a, b] (a > 0): Q(u) = a (b/a)^u, for values spanning decades;
//! - normal N(μ, σ²), optionally truncated to [a, b]:
//!   Q(u) = μ + σ Φ⁻¹(Φ(α) + u (Φ(β) − Φ(α))), α = (a − μ)/σ, β = (b − μ)/σ;
//! - log-normal with median m and log-standard deviation s (ln x ~ N(ln m, s²)),
//!   optionally truncated to [a, b] (0 < a): the truncated normal above in ln x.
//!
//! Φ is the standard normal CDF through `libm::erfc` (musl's port of Sun's fdlibm,
//! accurate to about 1 ulp); Φ⁻¹ is P. J. Acklam's rational approximation (relative error
//! 1.15e-9) refined by one Halley step, which brings it to about 1e-15 (tested against
//! Φ). Truncation far in a tail uses the complementary CDF on the upper side, so that
//! Φ(α) and Φ(β) keep their precision there.

use crate::error::{Error, Result};

/// One parameter's distribution (values in the parameter's SI unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    Uniform {
        low: f64,
        high: f64,
    },
    LogUniform {
        low: f64,
        high: f64,
    },
    /// Normal, truncated to [low, high] (±∞ for none).
    Normal {
        mean: f64,
        std: f64,
        low: f64,
        high: f64,
    },
    /// ln x ~ N(ln median, sigma²), truncated to [low, high] (0 and ∞ for none).
    LogNormal {
        median: f64,
        sigma: f64,
        low: f64,
        high: f64,
    },
}

/// Standard normal CDF Φ(z) = erfc(−z/√2)/2.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// Upper tail 1 − Φ(z), without cancellation for large z.
fn normal_sf(z: f64) -> f64 {
    0.5 * libm::erfc(z / std::f64::consts::SQRT_2)
}

/// Standard normal quantile Φ⁻¹(p) for p ∈ (0, 1): Acklam's approximation, then one
/// Halley step on Φ(x) − p (the refinement he gives with it).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.024_25;
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let x = if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    };
    // Halley: e = Φ(x) − p, u = e √(2π) e^{x²/2}, x ← x − u / (1 + x u / 2). In the
    // upper tail e is formed from the survival function to keep its digits.
    // 1 − p is exact for p ≥ 1/2 (Sterbenz), so Φ(x) − p = (1 − p) − (1 − Φ(x)) there.
    let e = if x > 0.0 {
        (1.0 - p) - normal_sf(x)
    } else {
        normal_cdf(x) - p
    };
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (x * x / 2.0).exp();
    x - u / (1.0 + x * u / 2.0)
}

/// Φ⁻¹ of the point a fraction `u` of the way through the standard normal's mass on
/// [α, β]. On the upper side (α > 0) it works with survival probabilities, so that a
/// truncation deep in the tail keeps its precision.
fn truncated_standard(alpha: f64, beta: f64, u: f64) -> f64 {
    let z = if alpha > 0.0 {
        let (sa, sb) = (normal_sf(alpha), normal_sf(beta));
        -normal_quantile(sa - u * (sa - sb))
    } else {
        let (pa, pb) = (normal_cdf(alpha), normal_cdf(beta));
        normal_quantile(pa + u * (pb - pa))
    };
    // Rounding at the ends must not step outside the interval.
    z.clamp(alpha, beta)
}

impl Distribution {
    /// Checks the parameters; `at` names the `[[parameter]]` table in errors.
    pub fn validate(&self, at: &str) -> Result<()> {
        let err = |m: String| Err(Error::invalid(at, m));
        let finite = |x: f64| x.is_finite();
        match *self {
            Distribution::Uniform { low, high } => {
                if !(finite(low) && finite(high) && low < high) {
                    return err(format!(
                        "uniform needs finite `low` < `high`, got {low} and {high}"
                    ));
                }
            }
            Distribution::LogUniform { low, high } => {
                if !(finite(low) && finite(high) && 0.0 < low && low < high) {
                    return err(format!(
                        "log-uniform needs finite 0 < `low` < `high`, got {low} and {high}"
                    ));
                }
            }
            Distribution::Normal {
                mean,
                std,
                low,
                high,
            } => {
                if !(finite(mean) && finite(std) && std > 0.0) {
                    return err(format!(
                        "normal needs a finite `mean` and `std` > 0, got {mean} and {std}"
                    ));
                }
                Self::check_bounds(low, high, at)?;
                let (a, b) = ((low - mean) / std, (high - mean) / std);
                if truncated_mass(a, b) < 1e-12 {
                    return err(format!(
                        "the truncation [{low}, {high}] holds almost none of N({mean}, {std}^2) (mass below 1e-12); widen it or move the mean"
                    ));
                }
            }
            Distribution::LogNormal {
                median,
                sigma,
                low,
                high,
            } => {
                if !(finite(median) && median > 0.0 && finite(sigma) && sigma > 0.0) {
                    return err(format!(
                        "lognormal needs `median` > 0 and `sigma` > 0 (the standard deviation of ln x), got {median} and {sigma}"
                    ));
                }
                if low < 0.0 {
                    return err(format!("lognormal `low` must be >= 0, got {low}"));
                }
                Self::check_bounds(low, high, at)?;
                let (a, b) = (
                    (low.ln() - median.ln()) / sigma,
                    (high.ln() - median.ln()) / sigma,
                );
                if truncated_mass(a, b) < 1e-12 {
                    return err(format!(
                        "the truncation [{low}, {high}] holds almost none of this lognormal (mass below 1e-12)"
                    ));
                }
            }
        }
        Ok(())
    }

    fn check_bounds(low: f64, high: f64, at: &str) -> Result<()> {
        if low.is_nan() || high.is_nan() || low >= high {
            return Err(Error::invalid(
                at,
                format!("needs `low` < `high`, got {low} and {high}"),
            ));
        }
        Ok(())
    }

    /// The value at quantile u ∈ (0, 1).
    pub fn quantile(&self, u: f64) -> f64 {
        match *self {
            Distribution::Uniform { low, high } => low + (high - low) * u,
            Distribution::LogUniform { low, high } => low * (high / low).powf(u),
            Distribution::Normal {
                mean,
                std,
                low,
                high,
            } => {
                let z = truncated_standard((low - mean) / std, (high - mean) / std, u);
                (mean + std * z).clamp(low, high)
            }
            Distribution::LogNormal {
                median,
                sigma,
                low,
                high,
            } => {
                let m = median.ln();
                let z = truncated_standard((low.ln() - m) / sigma, (high.ln() - m) / sigma, u);
                (m + sigma * z).exp().clamp(low, high)
            }
        }
    }

    /// The distribution's mean, in closed form (for checks and reports).
    pub fn mean(&self) -> f64 {
        let phi = |z: f64| (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
        match *self {
            Distribution::Uniform { low, high } => 0.5 * (low + high),
            Distribution::LogUniform { low, high } => (high - low) / (high / low).ln(),
            Distribution::Normal {
                mean,
                std,
                low,
                high,
            } => {
                // E[X] = μ + σ (φ(α) − φ(β)) / Z (Johnson, Kotz & Balakrishnan 1994).
                let (a, b) = ((low - mean) / std, (high - mean) / std);
                mean + std * (phi(a) - phi(b)) / truncated_mass(a, b)
            }
            Distribution::LogNormal {
                median,
                sigma,
                low,
                high,
            } => {
                // E[X] = e^{m + s²/2} (Φ(β − s) − Φ(α − s)) / Z.
                let m = median.ln();
                let (a, b) = ((low.ln() - m) / sigma, (high.ln() - m) / sigma);
                (m + 0.5 * sigma * sigma).exp() * truncated_mass(a - sigma, b - sigma)
                    / truncated_mass(a, b)
            }
        }
    }
}

/// Φ(β) − Φ(α), from the side that keeps its digits.
fn truncated_mass(a: f64, b: f64) -> f64 {
    if a > 0.0 {
        normal_sf(a) - normal_sf(b)
    } else {
        normal_cdf(b) - normal_cdf(a)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn quantile_inverts_the_cdf() {
        for k in 1..2000 {
            let p = k as f64 / 2000.0;
            let x = normal_quantile(p);
            assert!(
                (normal_cdf(x) - p).abs() < 2e-16 * 4.0 + 1e-15 * p,
                "p = {p}"
            );
        }
        for p in [1e-300, 1e-100, 1e-20, 1e-8, 1e-3] {
            let x = normal_quantile(p);
            assert!(((normal_cdf(x) - p) / p).abs() < 1e-13, "p = {p}");
            let y = normal_quantile(1.0 - p);
            if p >= 1e-15 {
                assert!(((normal_sf(y) - p) / p).abs() < 1e-6, "1 - p, p = {p}");
            }
        }
        // Known values (Abramowitz & Stegun, Table 26.5).
        assert!((normal_quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-14);
        assert!((normal_quantile(0.5)).abs() < 1e-16);
    }

    #[test]
    fn truncated_stays_inside_and_is_monotone() {
        let d = Distribution::Normal {
            mean: 0.0,
            std: 1.0,
            low: 6.0,
            high: 7.0,
        };
        d.validate("p").unwrap();
        let mut last = f64::NEG_INFINITY;
        for k in 0..=100 {
            let x = d.quantile(k as f64 / 100.0);
            assert!((6.0..=7.0).contains(&x) && x >= last);
            last = x;
        }
    }
}
