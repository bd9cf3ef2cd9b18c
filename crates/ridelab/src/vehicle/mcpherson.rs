//! Planar McPherson corner kinematics (source study 002 ch. 6, after Hong, Jeon & Sohn,
//! "A new modeling of the Macpherson suspension system and its optimal pole-placement
//! control", MED'99; Hong, Sohn & Hedrick, ASME J. Dyn. Syst. Meas. Control 124, 2002;
//! geometry and parameters in docs/models.md §13).

use crate::error::{require_positive, Error, Result};

/// Geometry of the planar McPherson strut (m, rad). Points: P1 strut top mount on the
/// body, P2 = P1 − L12 (cos α, sin α) the control-arm pivot on the body, P3 = P2 + L23
/// (cos θ, sin θ) the strut's lower joint on the arm, P4 = P2 + L24 (cos θ, sin θ) the
/// wheel point. θ is the control-arm angle (θ = 0 at static equilibrium, Hong's design
/// position); the strut length s = |P1 − P3| and its angle φ follow from loop closure:
/// L23 cos θ − L12 cos α = s sin φ, L12 sin α − L23 sin θ = s cos φ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct McPherson {
    /// Angle α of the body link P2→P1 (rad).
    pub alpha: f64,
    pub l12: f64,
    pub l23: f64,
    pub l24: f64,
}

impl McPherson {
    /// Validates lengths > 0 and a geometry whose strut does not pass through the pivot.
    pub fn new(alpha: f64, l12: f64, l23: f64, l24: f64, path: &str) -> Result<Self> {
        let g = Self {
            alpha,
            l12: require_positive(&format!("{path}.l12"), l12)?,
            l23: require_positive(&format!("{path}.l23"), l23)?,
            l24: require_positive(&format!("{path}.l24"), l24)?,
        };
        if !alpha.is_finite() || g.ds(0.0).abs() < 1e-9 * l23 {
            return Err(Error::invalid(
                format!("{path}.alpha_deg"),
                "the strut must not be aligned with the control arm at the design position (ds/dθ = 0)",
            ));
        }
        Ok(g)
    }

    /// Strut length s(θ) (m).
    pub fn s(&self, th: f64) -> f64 {
        let (a, b) = self.legs(th);
        a.hypot(b)
    }

    fn legs(&self, th: f64) -> (f64, f64) {
        (
            self.l23 * th.cos() - self.l12 * self.alpha.cos(),
            self.l12 * self.alpha.sin() - self.l23 * th.sin(),
        )
    }

    /// ds/dθ = −L12 L23 sin(α − θ) / s (m/rad).
    pub fn ds(&self, th: f64) -> f64 {
        -self.l12 * self.l23 * (self.alpha - th).sin() / self.s(th)
    }

    /// d²s/dθ² (m/rad²), by differentiating ds/dθ: (L12 L23 cos(α − θ) − s'²)/s.
    pub fn d2s(&self, th: f64) -> f64 {
        let s = self.s(th);
        let d = self.ds(th);
        (self.l12 * self.l23 * (self.alpha - th).cos() - d * d) / s
    }

    /// Strut angle φ(θ) from the vertical (rad); the wheel's camber changes with it.
    pub fn strut_angle(&self, th: f64) -> f64 {
        let (a, b) = self.legs(th);
        a.atan2(b)
    }

    /// Camber change φ(θ) − φ(0) (rad): the knuckle is rigid with the strut.
    pub fn camber(&self, th: f64) -> f64 {
        self.strut_angle(th) - self.strut_angle(0.0)
    }

    /// Lateral wheel-point movement L24 (cos θ − 1) (m).
    pub fn track_change(&self, th: f64) -> f64 {
        self.l24 * (th.cos() - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hong() -> McPherson {
        McPherson::new(75f64.to_radians(), 0.66, 0.35, 0.35, "m").expect("valid")
    }

    #[test]
    fn loop_closure_holds() {
        let g = hong();
        for th in [-0.3, -0.1, 0.0, 0.05, 0.2] {
            let (s, phi) = (g.s(th), g.strut_angle(th));
            let e1 = g.l23 * f64::cos(th) - g.l12 * g.alpha.cos() - s * phi.sin();
            let e2 = g.l12 * g.alpha.sin() - g.l23 * f64::sin(th) - s * phi.cos();
            assert!(e1.abs() < 1e-14 && e2.abs() < 1e-14, "θ = {th}");
            // P1 − P3 has length s.
            let p3 = (g.l23 * th.cos(), g.l23 * th.sin());
            let p1 = (g.l12 * g.alpha.cos(), g.l12 * g.alpha.sin());
            assert!(((p1.0 - p3.0).hypot(p1.1 - p3.1) - s).abs() < 1e-14);
        }
        // Hong's set (MED'99): s0 ≈ 0.662 m, φ0 ≈ 15.7° (docs/models.md §13).
        assert!((g.s(0.0) - 0.662).abs() < 1e-3);
        assert!((g.strut_angle(0.0).to_degrees() - 15.7).abs() < 0.1);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let g = hong();
        for th in [-0.2, 0.0, 0.15] {
            let h = 1e-6;
            let ds = (g.s(th + h) - g.s(th - h)) / (2.0 * h);
            let d2 = (g.s(th + h) - 2.0 * g.s(th) + g.s(th - h)) / (h * h);
            assert!((g.ds(th) - ds).abs() < 1e-8, "{} vs {ds}", g.ds(th));
            assert!((g.d2s(th) - d2).abs() < 1e-3, "{} vs {d2}", g.d2s(th));
        }
    }
}
