//! Source study 000's model in T-S form: the half car in pitch with two Bouc-Wen MR
//! dampers and first-order coils, written as ẋ = A(θ) x + B u + E w with four premise
//! variables (two per damper), so that its 16-rule T-S model is exact inside the sectors.

use super::takagi_sugeno::{Premise, TsModel};
use nalgebra::DMatrix;

/// Half car (heave z, pitch θ nose-up, wheels z_uf, z_ur; a, b from the CG) with two
/// identical Bouc-Wen MR dampers (element/mr_bouc_wen.rs) and coils i̇ = η (u − i).
/// State x = [z, θ, z_uf, z_ur, ż, θ̇, ż_uf, ż_ur, z_f, z_r, i_f, i_r] (m, rad, m/s, rad/s,
/// A), inputs u = [i_f,cmd, i_r,cmd] (A), disturbances w = [z_rf, z_rr] (m; no tyre damping).
/// Damper j resists with F_j = (c_a + c_b i_j) Δ̇_j + (k_a + k_b i_j) Δ_j + (α_a + α_b i_j) z_j,
/// ż_j = δ Δ̇_j + ε_j z_j with ε_j = −γ|Δ̇_j||z_j| − β Δ̇_j z_j (n = 2), Δ_f = z + aθ − z_uf,
/// Δ_r = z − bθ − z_ur. Premises: θ₁ = i_f, θ₂ = ε_f, θ₃ = i_r, θ₄ = ε_r — each multiplies
/// a constant matrix, so A(θ) is affine in θ and the sector rewriting is exact.
#[derive(Debug, Clone, PartialEq)]
pub struct HalfCarMr {
    pub body_mass: f64,
    pub pitch_inertia: f64,
    pub a: f64,
    pub b: f64,
    pub wheel_mass: [f64; 2],
    pub spring: [f64; 2],
    pub tire: [f64; 2],
    /// c, k, α: (value at 0 A, slope per A).
    pub c: (f64, f64),
    pub k: (f64, f64),
    pub alpha: (f64, f64),
    pub gamma: f64,
    pub beta: f64,
    pub delta: f64,
    pub eta: f64,
    /// Sectors of the four premises, in order i_f, ε_f, i_r, ε_r.
    pub bounds: [(f64, f64); 4],
}

impl HalfCarMr {
    /// Δ_j and Δ̇_j (front j = 0, rear j = 1).
    pub fn deflections(&self, x: &[f64]) -> [(f64, f64); 2] {
        [
            (x[0] + self.a * x[1] - x[2], x[4] + self.a * x[5] - x[6]),
            (x[0] - self.b * x[1] - x[3], x[4] - self.b * x[5] - x[7]),
        ]
    }

    /// ε_j = −γ|Δ̇_j||z_j| − β Δ̇_j z_j.
    pub fn epsilon(&self, x: &[f64]) -> [f64; 2] {
        let d = self.deflections(x);
        [0, 1].map(|j| {
            let (v, z) = (d[j].1, x[8 + j]);
            -self.gamma * v.abs() * z.abs() - self.beta * v * z
        })
    }

    /// The nonlinear right-hand side written directly from the equations (the reference
    /// the T-S model is validated against).
    pub fn rhs(&self, x: &[f64], u: &[f64], w: &[f64]) -> Vec<f64> {
        let d = self.deflections(x);
        let eps = self.epsilon(x);
        let mut f = [0.0; 2];
        for j in 0..2 {
            let i = x[10 + j];
            let (dl, dv) = d[j];
            f[j] = self.spring[j] * dl
                + (self.c.0 + self.c.1 * i) * dv
                + (self.k.0 + self.k.1 * i) * dl
                + (self.alpha.0 + self.alpha.1 * i) * x[8 + j];
        }
        let mut dx = vec![0.0; 12];
        dx[..4].copy_from_slice(&x[4..8]);
        dx[4] = -(f[0] + f[1]) / self.body_mass;
        dx[5] = (-self.a * f[0] + self.b * f[1]) / self.pitch_inertia;
        dx[6] = (f[0] - self.tire[0] * (x[2] - w[0])) / self.wheel_mass[0];
        dx[7] = (f[1] - self.tire[1] * (x[3] - w[1])) / self.wheel_mass[1];
        for j in 0..2 {
            dx[8 + j] = self.delta * d[j].1 + eps[j] * x[8 + j];
            dx[10 + j] = self.eta * (u[j] - x[10 + j]);
        }
        dx
    }

    /// Rows of Δ_j and Δ̇_j as linear forms of x.
    fn rows(&self, j: usize) -> ([f64; 12], [f64; 12]) {
        let mut dl = [0.0; 12];
        let mut dv = [0.0; 12];
        let (arm, wheel) = if j == 0 { (self.a, 2) } else { (-self.b, 3) };
        dl[0] = 1.0;
        dl[1] = arm;
        dl[wheel] = -1.0;
        dv[4] = 1.0;
        dv[5] = arm;
        dv[wheel + 4] = -1.0;
        (dl, dv)
    }
}

impl TsModel for HalfCarMr {
    fn states(&self) -> Vec<String> {
        [
            "body.heave",
            "body.pitch",
            "front.wheel",
            "rear.wheel",
            "body.heave_vel",
            "body.pitch_vel",
            "front.wheel_vel",
            "rear.wheel_vel",
            "front.damper.z",
            "rear.damper.z",
            "front.current",
            "rear.current",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    }
    fn inputs(&self) -> Vec<String> {
        vec!["front.command".into(), "rear.command".into()]
    }
    fn disturbances(&self) -> Vec<String> {
        vec!["front.road".into(), "rear.road".into()]
    }
    fn premises(&self) -> Vec<Premise> {
        let names = [
            "front.current",
            "front.epsilon",
            "rear.current",
            "rear.epsilon",
        ];
        names
            .iter()
            .zip(self.bounds)
            .map(|(n, (lo, hi))| Premise {
                name: n.to_string(),
                min: lo,
                max: hi,
            })
            .collect()
    }
    fn premise_values(&self, x: &[f64], _u: &[f64]) -> Vec<f64> {
        let e = self.epsilon(x);
        vec![x[10], e[0], x[11], e[1]]
    }
    fn matrices(&self, th: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let mut a = DMatrix::<f64>::zeros(12, 12);
        for k in 0..4 {
            a[(k, k + 4)] = 1.0;
        }
        // Damper force row of corner j as a linear form of x, with i_j frozen at its premise.
        for j in 0..2 {
            let (dl, dv) = self.rows(j);
            let i = th[2 * j];
            let mut frow = [0.0; 12];
            for c in 0..12 {
                frow[c] = (self.spring[j] + self.k.0 + self.k.1 * i) * dl[c]
                    + (self.c.0 + self.c.1 * i) * dv[c];
            }
            frow[8 + j] += self.alpha.0 + self.alpha.1 * i;
            let arm = if j == 0 { -self.a } else { self.b };
            for c in 0..12 {
                a[(4, c)] -= frow[c] / self.body_mass;
                a[(5, c)] += arm * frow[c] / self.pitch_inertia;
                a[(6 + j, c)] += frow[c] / self.wheel_mass[j];
            }
            a[(6 + j, 2 + j)] -= self.tire[j] / self.wheel_mass[j];
            // Bouc-Wen: ż_j = δ Δ̇_j + ε_j z_j.
            for c in 0..12 {
                a[(8 + j, c)] += self.delta * dv[c];
            }
            a[(8 + j, 8 + j)] += th[2 * j + 1];
            a[(10 + j, 10 + j)] = -self.eta;
        }
        let mut b = DMatrix::<f64>::zeros(12, 2);
        b[(10, 0)] = self.eta;
        b[(11, 1)] = self.eta;
        let mut e = DMatrix::<f64>::zeros(12, 2);
        e[(6, 0)] = self.tire[0] / self.wheel_mass[0];
        e[(7, 1)] = self.tire[1] / self.wheel_mass[1];
        (a, b, e)
    }
}

impl HalfCarMr {
    /// The parameter set the tests and docs use in place of study 000's lost numbers:
    /// study 002's half car (preset `study002-half-pitch`: M = 600 kg, I = 1050 kg·m²,
    /// a = b = 1.1 m, m_u = 50 kg, k_s = 18 kN/m, k_t = 180 kN/m; its 120 N·s/m tyre damping
    /// is dropped, as in study 000's model) and the substitute
    /// Bouc-Wen damper of tests/fixtures/mr (c = 800 + 1800 i N·s/m, k = 300 + 600 i N/m,
    /// α = 8000 + 40000 i N/m, γ = β = 3·10⁵ m⁻², δ = 60, η = 100 s⁻¹). Current sectors are
    /// the command range [0.18, 1.75] A; the ε sectors ±3000 s⁻¹ are a starting point, to be
    /// replaced by `ts_validation::envelope_bounds`.
    pub fn study002_substitute() -> Self {
        Self {
            body_mass: 600.0,
            pitch_inertia: 1050.0,
            a: 1.1,
            b: 1.1,
            wheel_mass: [50.0, 50.0],
            spring: [18000.0, 18000.0],
            tire: [180000.0, 180000.0],
            c: (800.0, 1800.0),
            k: (300.0, 600.0),
            alpha: (8000.0, 40000.0),
            gamma: 3.0e5,
            beta: 3.0e5,
            delta: 60.0,
            eta: 100.0,
            bounds: [
                (0.18, 1.75),
                (-3000.0, 3000.0),
                (0.18, 1.75),
                (-3000.0, 3000.0),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::takagi_sugeno::build;
    use super::*;

    fn model() -> HalfCarMr {
        HalfCarMr::study002_substitute()
    }

    #[test]
    fn sixteen_rule_model_is_exact_inside_the_sectors() {
        let m = model();
        let ts = build(&m).expect("build");
        assert_eq!(ts.rules.len(), 16);
        // Deterministic pseudo-random states inside the sectors.
        let mut seed = 12345u64;
        let mut rnd = |s: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            s * (((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0)
        };
        let mut checked = 0;
        for _ in 0..500 {
            let mut x = vec![0.0; 12];
            x[..4].iter_mut().for_each(|v| *v = rnd(0.05));
            x[4..8].iter_mut().for_each(|v| *v = rnd(0.5));
            x[8] = rnd(0.01);
            x[9] = rnd(0.01);
            x[10] = 0.96 + rnd(0.75);
            x[11] = 0.96 + rnd(0.75);
            let u = [0.96 + rnd(0.7), 0.96 + rnd(0.7)];
            let w = [rnd(0.04), rnd(0.04)];
            let theta = m.premise_values(&x, &u);
            let (_, exits) = ts.memberships(&theta);
            if !exits.is_empty() {
                continue;
            }
            let a = m.rhs(&x, &u, &w);
            let b = ts.rhs(&theta, &x, &u, &w);
            for i in 0..12 {
                let scale = a[i].abs().max(1.0);
                assert!(
                    (a[i] - b[i]).abs() < 1e-10 * scale,
                    "state {i}: {} vs {}",
                    a[i],
                    b[i]
                );
            }
            checked += 1;
        }
        assert!(checked > 300, "{checked} points inside the sectors");
    }
}
