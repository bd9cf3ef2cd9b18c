//! Source study 000's model in T-S form: the half car in pitch with two Bouc-Wen MR
//! dampers and first-order coils, written as ẋ = A(θ) x + B u + E w with four premise
//! variables (two per damper), so that its 16-rule T-S model is exact inside the sectors.

use super::takagi_sugeno::{OutputRow, Premise, TsModel};
use nalgebra::DMatrix;

/// Which two nonlinear terms per damper become premise variables. Both make A(θ) affine in
/// θ, so both 16-rule models are exact inside their sectors; they differ in what the input
/// can do in a vertex system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PremiseSet {
    /// θ = (ρ_f, ε_f, ρ_r, ε_r) with ρ_j = c_b Δ̇_j + k_b Δ_j + α_b z_j, the damper force per
    /// ampere (N/A), multiplying the coil current: the paper's split (§1.5 of the reference
    /// notes). The current reaches the body in every vertex, so PDC synthesis has an input.
    ForcePerAmpere,
    /// θ = (i_f, ε_f, i_r, ε_r): the currents themselves, frozen in c(i), k(i), α(i). Exact
    /// too, but in every vertex the current acts on nothing (it only moves the memberships),
    /// so it suits simulation, not synthesis.
    Current,
}

/// Half car (heave z, pitch θ nose-up, wheels z_uf, z_ur; a, b from the CG) with two
/// identical Bouc-Wen MR dampers (element/mr_bouc_wen.rs) and coils i̇ = η (i_cmd − i).
/// State x = [z, θ, z_uf, z_ur, ż, θ̇, ż_uf, ż_ur, z_f, z_r, i_f − i₀, i_r − i₀] (m, rad,
/// m/s, rad/s, m, A), inputs u = [i_f,cmd − i₀, i_r,cmd − i₀] (A), disturbances
/// w = [z_rf, z_rr] (m; no tyre damping). Currents are offsets from the nominal i₀ so that
/// x = 0, u = 0 is an equilibrium inside the current range and |u| ≤ (i_max − i_min)/2 is the
/// whole range when i₀ is its midpoint.
/// Damper j resists with F_j = (c_a + c_b i_j) Δ̇_j + (k_a + k_b i_j) Δ_j + (α_a + α_b i_j) z_j,
/// ż_j = δ Δ̇_j + ε_j z_j with ε_j = −γ|Δ̇_j||z_j| − β Δ̇_j z_j (n = 2), Δ_f = z + aθ − z_uf,
/// Δ_r = z − bθ − z_ur. Premises: see [`PremiseSet`].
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
    /// The coil current range [i_min, i_max] in A (study 000: [0.18, 1.75]).
    pub current_range: (f64, f64),
    /// i₀ in A: the current the state and input are measured from.
    pub nominal_current: f64,
    pub premise_set: PremiseSet,
    /// Sectors of the four premises, in [`PremiseSet`] order.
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

    /// ρ_j = c_b Δ̇_j + k_b Δ_j + α_b z_j, the damper force per ampere (N/A).
    pub fn force_per_ampere(&self, x: &[f64]) -> [f64; 2] {
        let d = self.deflections(x);
        [0, 1].map(|j| self.c.1 * d[j].1 + self.k.1 * d[j].0 + self.alpha.1 * x[8 + j])
    }

    /// The damper forces F_f, F_r (N) at the state.
    pub fn damper_forces(&self, x: &[f64]) -> [f64; 2] {
        let d = self.deflections(x);
        [0, 1].map(|j| {
            let i = self.nominal_current + x[10 + j];
            let (dl, dv) = d[j];
            (self.c.0 + self.c.1 * i) * dv
                + (self.k.0 + self.k.1 * i) * dl
                + (self.alpha.0 + self.alpha.1 * i) * x[8 + j]
        })
    }

    /// The nonlinear right-hand side written directly from the equations (the reference
    /// the T-S model is validated against).
    pub fn rhs(&self, x: &[f64], u: &[f64], w: &[f64]) -> Vec<f64> {
        let d = self.deflections(x);
        let eps = self.epsilon(x);
        let fd = self.damper_forces(x);
        let f = [0, 1].map(|j| self.spring[j] * d[j].0 + fd[j]);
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

    /// The mechanical part of A(θ) and E shared by this model and its paper variant:
    /// rows 0–9 (positions, velocities, Bouc-Wen states) with the damper force of corner j
    /// written as `force_row(j)` (a linear form of x over 12 columns).
    pub(crate) fn mechanics(
        &self,
        force_row: impl Fn(usize) -> [f64; 12],
        epsilon: [f64; 2],
        delta: f64,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let mut a = DMatrix::<f64>::zeros(12, 12);
        for k in 0..4 {
            a[(k, k + 4)] = 1.0;
        }
        for j in 0..2 {
            let (dl, dv) = self.rows(j);
            let fr = force_row(j);
            let arm = if j == 0 { -self.a } else { self.b };
            for c in 0..12 {
                let f = fr[c] + self.spring[j] * dl[c];
                a[(4, c)] -= f / self.body_mass;
                a[(5, c)] += arm * f / self.pitch_inertia;
                a[(6 + j, c)] += f / self.wheel_mass[j];
                a[(8 + j, c)] += delta * dv[c];
            }
            a[(6 + j, 2 + j)] -= self.tire[j] / self.wheel_mass[j];
            a[(8 + j, 8 + j)] += epsilon[j];
        }
        let mut e = DMatrix::<f64>::zeros(12, 2);
        e[(6, 0)] = self.tire[0] / self.wheel_mass[0];
        e[(7, 1)] = self.tire[1] / self.wheel_mass[1];
        (a, e)
    }

    /// Damper force of corner j as a linear form of x with the current (absolute, A) frozen
    /// at `i` and, when `rho` is given, the current offset column carrying ρ_j.
    pub(crate) fn force_row(&self, j: usize, i: f64, rho: Option<f64>) -> [f64; 12] {
        let (dl, dv) = self.rows(j);
        let mut fr = [0.0; 12];
        for c in 0..12 {
            fr[c] = (self.k.0 + self.k.1 * i) * dl[c] + (self.c.0 + self.c.1 * i) * dv[c];
        }
        fr[8 + j] += self.alpha.0 + self.alpha.1 * i;
        if let Some(r) = rho {
            fr[10 + j] += r;
        }
        fr
    }

    /// Premise names in [`PremiseSet`] order.
    pub fn premise_names(&self) -> [&'static str; 4] {
        match self.premise_set {
            PremiseSet::ForcePerAmpere => [
                "front.force_per_amp",
                "front.epsilon",
                "rear.force_per_amp",
                "rear.epsilon",
            ],
            PremiseSet::Current => [
                "front.current",
                "front.epsilon",
                "rear.current",
                "rear.epsilon",
            ],
        }
    }
}

/// Physical premise ranges shared with the paper variant (see `premise_range`).
pub(crate) fn epsilon_or_current_range(
    set: PremiseSet,
    j: usize,
    gamma: f64,
    beta: f64,
    current: (f64, f64),
) -> (f64, f64) {
    let inf = f64::INFINITY;
    match (j % 2, set) {
        (1, _) if gamma >= beta.abs() => (-inf, 0.0),
        (0, PremiseSet::Current) => current,
        _ => (-inf, inf),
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
            "front.current_offset",
            "rear.current_offset",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    }
    fn inputs(&self) -> Vec<String> {
        vec!["front.command_offset".into(), "rear.command_offset".into()]
    }
    fn disturbances(&self) -> Vec<String> {
        vec!["front.road".into(), "rear.road".into()]
    }
    fn premises(&self) -> Vec<Premise> {
        self.premise_names()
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
        match self.premise_set {
            PremiseSet::ForcePerAmpere => {
                let r = self.force_per_ampere(x);
                vec![r[0], e[0], r[1], e[1]]
            }
            PremiseSet::Current => vec![
                self.nominal_current + x[10],
                e[0],
                self.nominal_current + x[11],
                e[1],
            ],
        }
    }
    fn matrices(&self, th: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let i0 = self.nominal_current;
        let (mut a, e) = match self.premise_set {
            PremiseSet::ForcePerAmpere => self.mechanics(
                |j| self.force_row(j, i0, Some(th[2 * j])),
                [th[1], th[3]],
                self.delta,
            ),
            // F = c(i)Δ̇ + k(i)Δ + α(i)z with i frozen at the premise; the offset column is 0.
            PremiseSet::Current => self.mechanics(
                |j| self.force_row(j, th[2 * j], None),
                [th[1], th[3]],
                self.delta,
            ),
        };
        a[(10, 10)] = -self.eta;
        a[(11, 11)] = -self.eta;
        let mut b = DMatrix::<f64>::zeros(12, 2);
        b[(10, 0)] = self.eta;
        b[(11, 1)] = self.eta;
        (a, b, e)
    }
    /// Currents stay in the command range; ε_j ≤ 0 always when γ ≥ |β| (then
    /// ε_j = −|Δ̇_j||z_j|(γ + β sgn(Δ̇_j z_j)) ≤ 0); ρ_j is unbounded.
    fn premise_range(&self, j: usize) -> (f64, f64) {
        epsilon_or_current_range(
            self.premise_set,
            j,
            self.gamma,
            self.beta,
            self.current_range,
        )
    }
    /// States by name, and `body.heave_acc` (z̈), `body.pitch_acc` (θ̈), `front.travel` /
    /// `rear.travel` (Δ_f, Δ_r in m, compression negative) and `front.tyre_deflection` /
    /// `rear.tyre_deflection` (z_u − z_r in m).
    fn output(&self, name: &str) -> Option<OutputRow> {
        let mut row = OutputRow::zeros(12, 2);
        match name {
            "body.heave_acc" => row.dx[4] = 1.0,
            "body.pitch_acc" => row.dx[5] = 1.0,
            "front.travel" => row.x = self.rows(0).0.to_vec(),
            "rear.travel" => row.x = self.rows(1).0.to_vec(),
            "front.tyre_deflection" | "rear.tyre_deflection" => {
                let j = usize::from(name.starts_with("rear"));
                row.x[2 + j] = 1.0;
                row.w[j] = -1.0;
            }
            _ => {
                let k = self.states().iter().position(|s| s == name)?;
                row.x[k] = 1.0;
            }
        }
        Some(row)
    }
}

impl HalfCarMr {
    /// The parameter set the tests and docs use in place of study 000's lost numbers:
    /// study 002's half car (preset `study002-half-pitch`: M = 600 kg, I = 1050 kg·m²,
    /// a = b = 1.1 m, m_u = 50 kg, k_s = 18 kN/m, k_t = 180 kN/m; its 120 N·s/m tyre damping
    /// is dropped, as in study 000's model) and the substitute
    /// Bouc-Wen damper of tests/fixtures/mr (c = 800 + 1800 i N·s/m, k = 300 + 600 i N/m,
    /// α = 8000 + 40000 i N/m, γ = β = 3·10⁵ m⁻², δ = 60, η = 100 s⁻¹), current range
    /// [0.18, 1.75] A with i₀ = 0.965 A, force-per-ampere premises. The sectors given here
    /// (ρ ±2000 N/A, ε ∈ [−8000, 0] s⁻¹) are a starting point, to be replaced by
    /// `ts_validation::envelope_bounds`.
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
            current_range: (0.18, 1.75),
            nominal_current: 0.965,
            premise_set: PremiseSet::ForcePerAmpere,
            bounds: [
                (-2000.0, 2000.0),
                (-8000.0, 0.0),
                (-2000.0, 2000.0),
                (-8000.0, 0.0),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::takagi_sugeno::build;
    use super::*;
    use rand_chacha::ChaCha8Rng;
    use rand_core::{Rng, SeedableRng};

    /// Both premise sets give a 16-rule model equal to the nonlinear right-hand side at
    /// random states inside the sectors (seeded ChaCha8).
    #[test]
    fn sixteen_rule_model_is_exact_inside_the_sectors() {
        for set in [PremiseSet::ForcePerAmpere, PremiseSet::Current] {
            let mut m = HalfCarMr::study002_substitute();
            m.premise_set = set;
            if set == PremiseSet::Current {
                m.bounds[0] = m.current_range;
                m.bounds[2] = m.current_range;
            }
            let ts = build(&m).expect("build");
            assert_eq!(ts.rules.len(), 16);
            let mut rng = ChaCha8Rng::seed_from_u64(12345);
            let mut rnd =
                |s: f64| s * (((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0);
            let mut checked = 0;
            for _ in 0..500 {
                let mut x = vec![0.0; 12];
                x[..4].iter_mut().for_each(|v| *v = rnd(0.05));
                x[4..8].iter_mut().for_each(|v| *v = rnd(0.5));
                x[8] = rnd(0.01);
                x[9] = rnd(0.01);
                x[10] = rnd(0.75);
                x[11] = rnd(0.75);
                let u = [rnd(0.7), rnd(0.7)];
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
                        "{set:?} state {i}: {} vs {}",
                        a[i],
                        b[i]
                    );
                }
                checked += 1;
            }
            assert!(
                checked > 150,
                "{set:?}: {checked} points inside the sectors"
            );
        }
    }
}
