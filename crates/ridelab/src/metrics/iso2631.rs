//! ISO 2631-1:1997 frequency weightings (Wk, Wd, Wc, We, Wj), weighted r.m.s. and the
//! fourth-power vibration dose value (VDV).
//!
//! # Transfer functions
//!
//! ISO 2631-1:1997 Annex A (realisation parameters as tabulated in ISO 8041), with
//! ω_k = 2π f_k (rad/s), f_k in Hz, and s = jω:
//!
//! * band-limit high-pass   H_h(s) = s² / (s² + ω1 s/Q1 + ω1²)
//! * band-limit low-pass    H_l(s) = ω2² / (s² + ω2 s/Q2 + ω2²)
//! * a-v transition         H_t(s) = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²)
//! * upward step            H_s(s) = (ω5/ω6)² · (1 + s/(Q5 ω5) + s²/ω5²) / (1 + s/(Q6 ω6) + s²/ω6²)
//! * total                  W(s)   = K · H_h H_l H_t H_s
//!
//! A frequency of ∞ makes its factor 1: f3 = ∞ gives the numerator 1 of H_t, f3 = f4 = ∞
//! gives H_t = 1 and f5 = f6 = ∞ gives H_s = 1.
//!
//! | W  | f1  | Q1   | f2  | Q2   | f3   | f4   | Q4   | f5   | Q5   | f6   | Q6   | K |
//! |----|-----|------|-----|------|------|------|------|------|------|------|------|---|
//! | Wk | 0.4 | 1/√2 | 100 | 1/√2 | 12.5 | 12.5 | 0.63 | 2.37 | 0.91 | 3.35 | 0.91 | 1 |
//! | Wd | 0.4 | 1/√2 | 100 | 1/√2 | 2.0  | 2.0  | 0.63 | ∞    | –    | ∞    | –    | 1 |
//! | Wc | 0.4 | 1/√2 | 100 | 1/√2 | 8.0  | 8.0  | 0.63 | ∞    | –    | ∞    | –    | 1 |
//! | We | 0.4 | 1/√2 | 100 | 1/√2 | 1.0  | 1.0  | 0.63 | ∞    | –    | ∞    | –    | 1 |
//! | Wj | 0.4 | 1/√2 | 100 | 1/√2 | ∞    | ∞    | 1    | 3.75 | 0.91 | 5.32 | 0.91 | 1 |
//!
//! # Time-domain filtering
//!
//! The cascade is realised as a continuous state-space system (one second-order section
//! per finite factor, so Wk has order 8 and the others order 6) and discretised exactly
//! for a piecewise-linear (first-order-hold) input with the matrix exponential of an
//! augmented matrix. The digital filter therefore reproduces the ANALOG filter's response
//! to the straight-line interpolation of the samples. For a sampled sine of frequency f
//! the interpolation itself attenuates the fundamental by sinc²(f·dt) =
//! (sin(π f dt)/(π f dt))² (0.13 % at f = 20 Hz, dt = 1 ms), so choose dt ≪ 1/f_max when
//! that matters.

use crate::error::{require_finite, require_positive, Error, Result};
use nalgebra::{DMatrix, DVector, RowDVector};
use num_complex::Complex64;
use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// The ISO 2631-1:1997 frequency weightings.
///
/// * `Wk` — vertical (z-axis) whole-body vibration, seated/standing/recumbent (health,
///   comfort, perception).
/// * `Wd` — horizontal (x-, y-axis) whole-body vibration.
/// * `Wc` — seat-back x-axis.
/// * `We` — rotational vibration (roll, pitch, yaw).
/// * `Wj` — vertical vibration under the head of a recumbent person.
///
/// Source: ISO 2631-1:1997 Annex A, Table A.2 (parameters as in ISO 8041).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Weighting {
    /// Vertical whole-body weighting.
    Wk,
    /// Horizontal whole-body weighting.
    Wd,
    /// Seat-back (x-axis) weighting.
    Wc,
    /// Rotational weighting.
    We,
    /// Recumbent head (vertical) weighting.
    Wj,
}

/// Realisation parameters of one weighting (see the module table).
///
/// Frequencies in Hz (`f64::INFINITY` for "∞"), quality factors dimensionless, gain `k`
/// dimensionless. Quality factors belonging to an infinite frequency are not used (they
/// are stored as 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightingParameters {
    /// High-pass corner f1 (Hz).
    pub f1: f64,
    /// High-pass quality factor Q1.
    pub q1: f64,
    /// Low-pass corner f2 (Hz).
    pub f2: f64,
    /// Low-pass quality factor Q2.
    pub q2: f64,
    /// a-v transition numerator corner f3 (Hz, may be ∞).
    pub f3: f64,
    /// a-v transition denominator corner f4 (Hz, may be ∞).
    pub f4: f64,
    /// a-v transition quality factor Q4.
    pub q4: f64,
    /// Upward-step numerator corner f5 (Hz, may be ∞).
    pub f5: f64,
    /// Upward-step numerator quality factor Q5.
    pub q5: f64,
    /// Upward-step denominator corner f6 (Hz, may be ∞).
    pub f6: f64,
    /// Upward-step denominator quality factor Q6.
    pub q6: f64,
    /// Overall gain K.
    pub k: f64,
}

impl Weighting {
    /// All five weightings.
    pub const ALL: [Weighting; 5] = [
        Weighting::Wk,
        Weighting::Wd,
        Weighting::Wc,
        Weighting::We,
        Weighting::Wj,
    ];

    /// Realisation parameters (ISO 2631-1:1997 Table A.2 / ISO 8041), frequencies in Hz.
    pub fn parameters(&self) -> WeightingParameters {
        let inf = f64::INFINITY;
        let base = WeightingParameters {
            f1: 0.4,
            q1: FRAC_1_SQRT_2,
            f2: 100.0,
            q2: FRAC_1_SQRT_2,
            f3: inf,
            f4: inf,
            q4: 0.63,
            f5: inf,
            q5: 1.0,
            f6: inf,
            q6: 1.0,
            k: 1.0,
        };
        match self {
            Weighting::Wk => WeightingParameters {
                f3: 12.5,
                f4: 12.5,
                f5: 2.37,
                q5: 0.91,
                f6: 3.35,
                q6: 0.91,
                ..base
            },
            Weighting::Wd => WeightingParameters {
                f3: 2.0,
                f4: 2.0,
                ..base
            },
            Weighting::Wc => WeightingParameters {
                f3: 8.0,
                f4: 8.0,
                ..base
            },
            Weighting::We => WeightingParameters {
                f3: 1.0,
                f4: 1.0,
                ..base
            },
            Weighting::Wj => WeightingParameters {
                q4: 1.0,
                f5: 3.75,
                q5: 0.91,
                f6: 5.32,
                q6: 0.91,
                ..base
            },
        }
    }

    /// Complex frequency response W(j2πf) (dimensionless: weighted acceleration per unit
    /// acceleration) at frequency `f_hz` (Hz), evaluated directly from the product
    /// W = K · H_h H_l H_t H_s of the module documentation (ISO 2631-1:1997 Annex A).
    ///
    /// Finite `f_hz` gives a finite result (W(0) = 0); W → 0 as |f| → ∞, which is what
    /// an infinite `f_hz` returns. A NaN frequency returns NaN.
    pub fn response(&self, f_hz: f64) -> Complex64 {
        if f_hz.is_infinite() {
            return Complex64::new(0.0, 0.0);
        }
        let p = self.parameters();
        let s = Complex64::new(0.0, 2.0 * PI * f_hz);
        let one = Complex64::new(1.0, 0.0);
        let w1 = 2.0 * PI * p.f1;
        let w2 = 2.0 * PI * p.f2;
        let hh = s * s / (s * s + s * (w1 / p.q1) + w1 * w1);
        let hl = Complex64::new(w2 * w2, 0.0) / (s * s + s * (w2 / p.q2) + w2 * w2);
        let mut w = hh * hl * p.k;
        if p.f4.is_finite() {
            let w3 = 2.0 * PI * p.f3;
            let w4 = 2.0 * PI * p.f4;
            let num = if p.f3.is_finite() { one + s / w3 } else { one };
            let den = one + s / (p.q4 * w4) + s * s / (w4 * w4);
            w *= num / den;
        }
        if p.f5.is_finite() && p.f6.is_finite() {
            let w5 = 2.0 * PI * p.f5;
            let w6 = 2.0 * PI * p.f6;
            let num = one + s / (p.q5 * w5) + s * s / (w5 * w5);
            let den = one + s / (p.q6 * w6) + s * s / (w6 * w6);
            w *= (w5 / w6) * (w5 / w6) * num / den;
        }
        w
    }

    /// Magnitude |W(j2πf)| (dimensionless) at `f_hz` (Hz); see [`Weighting::response`].
    pub fn magnitude(&self, f_hz: f64) -> f64 {
        self.response(f_hz).norm()
    }

    /// Second-order sections of the cascade in normalised form (see [`Section`]).
    fn sections(&self) -> Vec<Section> {
        let p = self.parameters();
        let mut out = vec![
            // H_h = p²/(p² + p/Q1 + 1), p = s/ω1.
            Section {
                omega: 2.0 * PI * p.f1,
                q: p.q1,
                c0: 0.0,
                c1: 0.0,
                c2: 1.0,
            },
            // H_l = 1/(p² + p/Q2 + 1), p = s/ω2.
            Section {
                omega: 2.0 * PI * p.f2,
                q: p.q2,
                c0: 1.0,
                c1: 0.0,
                c2: 0.0,
            },
        ];
        if p.f4.is_finite() {
            // H_t = (1 + (ω4/ω3) p)/(p² + p/Q4 + 1), p = s/ω4.
            let c1 = if p.f3.is_finite() { p.f4 / p.f3 } else { 0.0 };
            out.push(Section {
                omega: 2.0 * PI * p.f4,
                q: p.q4,
                c0: 1.0,
                c1,
                c2: 0.0,
            });
        }
        if p.f5.is_finite() && p.f6.is_finite() {
            // H_s = (r² + (r/Q5) p + p²)/(p² + p/Q6 + 1), p = s/ω6, r = ω5/ω6.
            let r = p.f5 / p.f6;
            out.push(Section {
                omega: 2.0 * PI * p.f6,
                q: p.q6,
                c0: r * r,
                c1: r / p.q5,
                c2: 1.0,
            });
        }
        out
    }

    /// Continuous state-space realisation ẋ = A x + B u, y = C x + D u of the whole
    /// cascade K · H_h H_l H_t H_s (u: unweighted acceleration, y: weighted acceleration,
    /// both in the same unit, e.g. m/s²; A in 1/s).
    ///
    /// Each finite factor is one second-order section with normalised states
    /// x1 = U/(p² + p/Q + 1), x2 = p·x1, p = s/ω (A_i = ω[[0, 1], [−1, −1/Q]],
    /// B_i = [0, ω]ᵀ), and the sections are connected in series
    /// (A = [[A1, 0], [B2 C1, A2]], B = [B1; B2 D1], C = [D2 C1, C2], D = D2 D1). The order
    /// is 8 for Wk and 6 for the other weightings.
    pub fn state_space(&self) -> StateSpace {
        let mut sys = StateSpace {
            a: DMatrix::zeros(0, 0),
            b: DVector::zeros(0),
            c: RowDVector::zeros(0),
            d: 1.0,
        };
        for sec in self.sections() {
            sys = sys.series(&sec.state_space());
        }
        let k = self.parameters().k;
        sys.c *= k;
        sys.d *= k;
        sys
    }
}

/// One second-order section H(p) = (c2 p² + c1 p + c0)/(p² + p/Q + 1) with p = s/ω
/// (ω in rad/s). Realisation: x1' = ω x2, x2' = ω(−x1 − x2/Q + u),
/// y = c2 u + (c0 − c2) x1 + (c1 − c2/Q) x2.
#[derive(Debug, Clone, Copy)]
struct Section {
    omega: f64,
    q: f64,
    c0: f64,
    c1: f64,
    c2: f64,
}

impl Section {
    fn state_space(&self) -> StateSpace {
        let w = self.omega;
        StateSpace {
            a: DMatrix::from_row_slice(2, 2, &[0.0, w, -w, -w / self.q]),
            b: DVector::from_column_slice(&[0.0, w]),
            c: RowDVector::from_row_slice(&[self.c0 - self.c2, self.c1 - self.c2 / self.q]),
            d: self.c2,
        }
    }
}

/// A single-input single-output continuous linear system ẋ = A x + B u, y = C x + D u
/// (time in s; A in 1/s, B and C in the units that make y and u share a unit).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix A (n × n, 1/s).
    pub a: DMatrix<f64>,
    /// Input vector B (n).
    pub b: DVector<f64>,
    /// Output row C (1 × n).
    pub c: RowDVector<f64>,
    /// Feed-through D.
    pub d: f64,
}

impl StateSpace {
    /// Number of states n.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Series connection `self` then `next` (output of `self` drives `next`):
    /// A = [[A1, 0], [B2 C1, A2]], B = [B1; B2 D1], C = [D2 C1, C2], D = D2 D1.
    pub fn series(&self, next: &StateSpace) -> StateSpace {
        let n1 = self.order();
        let n2 = next.order();
        let n = n1 + n2;
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&next.a);
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(&next.b * &self.c));
        let mut b = DVector::zeros(n);
        b.rows_mut(0, n1).copy_from(&self.b);
        b.rows_mut(n1, n2).copy_from(&(&next.b * self.d));
        let mut c = RowDVector::zeros(n);
        c.columns_mut(0, n1).copy_from(&(&self.c * next.d));
        c.columns_mut(n1, n2).copy_from(&next.c);
        StateSpace {
            a,
            b,
            c,
            d: self.d * next.d,
        }
    }

    /// Frequency response G(j2πf) = C (j2πf I − A)⁻¹ B + D at `f_hz` (Hz), by complex LU
    /// solution. Returns [`Error::Linalg`] if j2πf is (numerically) a pole.
    pub fn response(&self, f_hz: f64) -> Result<Complex64> {
        require_finite("f_hz", f_hz)?;
        let n = self.order();
        let jw = Complex64::new(0.0, 2.0 * PI * f_hz);
        let m = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
            let diag = if i == j { jw } else { Complex64::new(0.0, 0.0) };
            diag - Complex64::new(self.a[(i, j)], 0.0)
        });
        let rhs = DVector::<Complex64>::from_fn(n, |i, _| Complex64::new(self.b[i], 0.0));
        let x = m
            .lu()
            .solve(&rhs)
            .ok_or_else(|| Error::Linalg(format!("(jωI − A) is singular at f = {f_hz} Hz")))?;
        let y = x
            .iter()
            .zip(self.c.iter())
            .fold(Complex64::new(self.d, 0.0), |acc, (xi, ci)| acc + xi * ci);
        Ok(y)
    }
}

/// A weighting filter discretised for a fixed sample interval `dt` (s).
///
/// Exact first-order-hold (piecewise-linear input) discretisation of the continuous
/// realisation [`Weighting::state_space`]: with the augmented matrix
///
/// M = [[A·dt, B·dt, 0], [0, 0, 1], [0, 0, 0]] ((n+2) × (n+2)),  e^M = [[Φ, Γ0, Γ1], [0, 1, 1], [0, 0, 1]],
///
/// the state after one interval of the linear ramp u(t_k + σ dt) = u_k + σ(u_{k+1} − u_k)
/// is x_{k+1} = Φ x_k + Γ0 u_k + Γ1 (u_{k+1} − u_k), and y_k = C x_k + D u_k. The matrix
/// exponential is computed once (Padé with scaling and squaring, nalgebra).
/// Source: Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, 3rd ed.,
/// §6.3.2 (triangle-hold equivalent).
#[derive(Debug, Clone)]
pub struct WeightingFilter {
    weighting: Weighting,
    dt: f64,
    /// Φ row-major (n × n), and Γ₀, Γ₁, C as plain slices: the per-sample loop runs on
    /// contiguous memory without index checks (the same operations in the same order as
    /// the matrix form, so the same bits).
    phi: Vec<f64>,
    gamma0: Vec<f64>,
    gamma1: Vec<f64>,
    c: Vec<f64>,
    d: f64,
}

impl WeightingFilter {
    /// Discretises `weighting` for sample interval `dt` (s, finite and > 0).
    pub fn new(weighting: Weighting, dt: f64) -> Result<Self> {
        require_positive("dt", dt)?;
        let sys = weighting.state_space();
        let n = sys.order();
        let mut m = DMatrix::zeros(n + 2, n + 2);
        m.view_mut((0, 0), (n, n)).copy_from(&(&sys.a * dt));
        m.view_mut((0, n), (n, 1)).copy_from(&(&sys.b * dt));
        m[(n, n + 1)] = 1.0;
        let e = m.exp();
        if e.iter().any(|v| !v.is_finite()) {
            return Err(Error::Linalg(format!(
                "matrix exponential of the {} filter is not finite for dt = {dt} s",
                weighting_name(weighting)
            )));
        }
        Ok(WeightingFilter {
            weighting,
            dt,
            phi: (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| e[(i, j)])
                .collect(),
            gamma0: (0..n).map(|i| e[(i, n)]).collect(),
            gamma1: (0..n).map(|i| e[(i, n + 1)]).collect(),
            c: sys.c.iter().copied().collect(),
            d: sys.d,
        })
    }

    /// The weighting this filter realises.
    pub fn weighting(&self) -> Weighting {
        self.weighting
    }

    /// Sample interval (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Filters `samples` (any acceleration unit, e.g. m/s², uniformly spaced by
    /// [`WeightingFilter::dt`]) from a zero initial state and returns the weighted signal
    /// at the same instants, in the same unit.
    ///
    /// Errors: `signal` empty, or a non-finite sample (path `signal[i]`).
    pub fn apply(&self, samples: &[f64]) -> Result<Vec<f64>> {
        validate_signal(samples)?;
        // The weightings' orders, with the order known to the compiler: the same
        // operations in the same order (so the same bits) with the loops unrolled.
        let out = match self.c.len() {
            2 => self.run::<2>(samples),
            4 => self.run::<4>(samples),
            6 => self.run::<6>(samples),
            8 => self.run::<8>(samples),
            _ => self.run_any(samples),
        };
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                format!("signal[{i}]"),
                "weighted signal overflowed (input magnitude too large)",
            ));
        }
        Ok(out)
    }

    /// [`WeightingFilter::apply`]'s recursion for a filter of order `N`.
    fn run<const N: usize>(&self, samples: &[f64]) -> Vec<f64> {
        let mut phi = [[0.0; N]; N];
        for (r, row) in phi.iter_mut().zip(self.phi.chunks_exact(N)) {
            r.copy_from_slice(row);
        }
        let (mut g0, mut g1, mut c) = ([0.0; N], [0.0; N], [0.0; N]);
        g0.copy_from_slice(&self.gamma0);
        g1.copy_from_slice(&self.gamma1);
        c.copy_from_slice(&self.c);
        let mut x = [0.0; N];
        let mut out = Vec::with_capacity(samples.len());
        for (k, &u) in samples.iter().enumerate() {
            let mut y = self.d * u;
            for i in 0..N {
                y += c[i] * x[i];
            }
            out.push(y);
            if let Some(&u_next) = samples.get(k + 1) {
                let du = u_next - u;
                let mut next = [0.0; N];
                for i in 0..N {
                    let mut acc = g0[i] * u + g1[i] * du;
                    for j in 0..N {
                        acc += phi[i][j] * x[j];
                    }
                    next[i] = acc;
                }
                x = next;
            }
        }
        out
    }

    /// The same recursion for any order.
    fn run_any(&self, samples: &[f64]) -> Vec<f64> {
        let n = self.c.len();
        let mut x = vec![0.0; n];
        let mut x_next = vec![0.0; n];
        let mut out = Vec::with_capacity(samples.len());
        for (k, &u) in samples.iter().enumerate() {
            let mut y = self.d * u;
            for (ci, xi) in self.c.iter().zip(&x) {
                y += ci * xi;
            }
            out.push(y);
            if let Some(&u_next) = samples.get(k + 1) {
                let du = u_next - u;
                for (((xn, row), g0), g1) in x_next
                    .iter_mut()
                    .zip(self.phi.chunks_exact(n))
                    .zip(&self.gamma0)
                    .zip(&self.gamma1)
                {
                    let mut acc = g0 * u + g1 * du;
                    for (p, xj) in row.iter().zip(&x) {
                        acc += p * xj;
                    }
                    *xn = acc;
                }
                std::mem::swap(&mut x, &mut x_next);
            }
        }
        out
    }
}

/// The state of a [`WeightingFilter`] fed one sample at a time: the streaming form of
/// [`WeightingFilter::apply`], for runs whose samples are never all in memory.
///
/// `apply` computes y_k = C x_k + D u_k and then x_{k+1} = Φ x_k + Γ₀ u_k + Γ₁ (u_{k+1} − u_k);
/// here the update to x_{k+1} waits until u_{k+1} arrives. The operations and their order
/// are the same, so the weighted samples are the same bits (tested).
#[derive(Debug, Clone)]
pub struct FilterState {
    x: Vec<f64>,
    next: Vec<f64>,
    /// The previous input sample, once there is one.
    last: Option<f64>,
}

impl FilterState {
    /// A zero initial state for `filter`.
    pub fn new(filter: &WeightingFilter) -> Self {
        let n = filter.c.len();
        FilterState {
            x: vec![0.0; n],
            next: vec![0.0; n],
            last: None,
        }
    }

    /// Feeds the next input sample u (uniformly spaced by the filter's dt) and returns the
    /// weighted sample at the same instant, in the input's unit. Non-finite input gives
    /// non-finite output; the caller checks (metrics refuse a non-finite result).
    pub fn push(&mut self, f: &WeightingFilter, u: f64) -> f64 {
        let n = self.x.len();
        if let Some(prev) = self.last {
            let du = u - prev;
            for (i, xn) in self.next.iter_mut().enumerate() {
                let mut acc = f.gamma0[i] * prev + f.gamma1[i] * du;
                for (p, xj) in f.phi[i * n..(i + 1) * n].iter().zip(&self.x) {
                    acc += p * xj;
                }
                *xn = acc;
            }
            std::mem::swap(&mut self.x, &mut self.next);
        }
        self.last = Some(u);
        let mut y = f.d * u;
        for (ci, xi) in f.c.iter().zip(&self.x) {
            y += ci * xi;
        }
        y
    }
}

fn weighting_name(w: Weighting) -> &'static str {
    match w {
        Weighting::Wk => "Wk",
        Weighting::Wd => "Wd",
        Weighting::Wc => "Wc",
        Weighting::We => "We",
        Weighting::Wj => "Wj",
    }
}

fn validate_signal(samples: &[f64]) -> Result<()> {
    if samples.is_empty() {
        return Err(Error::invalid("signal", "must contain at least one sample"));
    }
    if let Some(i) = samples.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(
            format!("signal[{i}]"),
            format!("must be a finite number, got {}", samples[i]),
        ));
    }
    Ok(())
}

/// Weights the acceleration record `samples` (e.g. m/s², uniformly sampled with interval
/// `dt` in s, first sample at t = 0) with `w`: the exact response of the analog filter
/// W(s) (module documentation, ISO 2631-1:1997 Annex A) to the piecewise-linear
/// interpolation of the samples, from zero initial state, sampled at the same instants.
/// Output in the unit of the input.
///
/// Errors: `dt` not finite and > 0 (path `dt`), `signal` empty or a sample non-finite
/// (path `signal` / `signal[i]`).
pub fn weight_signal(w: Weighting, samples: &[f64], dt: f64) -> Result<Vec<f64>> {
    WeightingFilter::new(w, dt)?.apply(samples)
}

/// Frequency-weighted r.m.s. acceleration a_w (unit of the input, e.g. m/s²) of the record
/// `samples` (interval `dt` in s), ISO 2631-1:1997 eq. (1):
///
/// a_w = [ (1/T) ∫₀ᵀ a_w(t)² dt ]^½,  T = (N − 1)·dt,
///
/// with a_w(t) from [`weight_signal`] and the integral evaluated by the trapezoidal rule
/// (the end samples count half, consistent with the piecewise-linear signal model; this
/// differs from the plain mean of squares by O(1/N)). A single sample gives |a_w(0)|.
/// The filter transient from the zero initial state is included; discard a lead-in
/// yourself if it matters.
pub fn weighted_rms(w: Weighting, samples: &[f64], dt: f64) -> Result<f64> {
    let aw = weight_signal(w, samples, dt)?;
    Ok(trapezoid_rms(&aw))
}

/// The r.m.s. of an already weighted record by the trapezoidal rule, as
/// [`weighted_rms`] computes it (for callers that also need the weighted signal, e.g. for
/// the VDV, and so filter once).
pub fn trapezoid_rms(a: &[f64]) -> f64 {
    match a {
        [] => 0.0,
        [x] => x.abs(),
        _ => {
            let n = a.len();
            let inner: f64 = a[1..n - 1].iter().map(|v| v * v).sum();
            let ends = 0.5 * (a[0] * a[0] + a[n - 1] * a[n - 1]);
            ((inner + ends) / (n - 1) as f64).sqrt()
        }
    }
}

/// Fourth-power vibration dose value (ISO 2631-1:1997 eq. (8)) in m/s^1.75 for a weighted
/// acceleration record in m/s² (interval `dt` in s):
///
/// VDV = [ ∫₀ᵀ a_w(t)⁴ dt ]^¼,  trapezoidal rule over the N samples (T = (N − 1)·dt).
///
/// `weighted` is normally the output of [`weight_signal`] (already validated). This
/// function does not fail: it returns 0 when there are fewer than two samples, when `dt`
/// is not finite and > 0, or when a sample is not finite; use [`try_vdv`] to get those
/// cases reported as errors.
pub fn vdv(weighted: &[f64], dt: f64) -> f64 {
    try_vdv(weighted, dt).unwrap_or(0.0)
}

/// [`vdv`] with validation: errors for `dt` not finite and > 0 (path `dt`) and for an
/// empty record or non-finite sample (path `signal` / `signal[i]`). A single sample gives
/// 0 (zero duration). Unit: m/s^1.75 for a_w in m/s².
pub fn try_vdv(weighted: &[f64], dt: f64) -> Result<f64> {
    require_positive("dt", dt)?;
    validate_signal(weighted)?;
    let n = weighted.len();
    if n < 2 {
        return Ok(0.0);
    }
    let p4 = |v: f64| {
        let q = v * v;
        q * q
    };
    let inner: f64 = weighted[1..n - 1].iter().map(|&v| p4(v)).sum();
    let ends = 0.5 * (p4(weighted[0]) + p4(weighted[n - 1]));
    Ok(((inner + ends) * dt).powf(0.25))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ISO 2631-1:1997 Table 3 (nominal one-third-octave band centre frequency in Hz,
    /// Wk × 1000, Wd × 1000).
    const TABLE3: [(f64, f64, f64); 34] = [
        (0.1, 31.2, 62.4),
        (0.125, 48.6, 97.3),
        (0.16, 79.0, 158.0),
        (0.2, 121.0, 243.0),
        (0.25, 182.0, 365.0),
        (0.315, 263.0, 530.0),
        (0.4, 352.0, 713.0),
        (0.5, 418.0, 853.0),
        (0.63, 459.0, 944.0),
        (0.8, 477.0, 992.0),
        (1.0, 482.0, 1011.0),
        (1.25, 484.0, 1008.0),
        (1.6, 494.0, 968.0),
        (2.0, 531.0, 890.0),
        (2.5, 631.0, 776.0),
        (3.15, 804.0, 642.0),
        (4.0, 967.0, 512.0),
        (5.0, 1039.0, 409.0),
        (6.3, 1054.0, 323.0),
        (8.0, 1036.0, 253.0),
        (10.0, 988.0, 202.0),
        (12.5, 902.0, 161.0),
        (16.0, 768.0, 125.0),
        (20.0, 636.0, 100.0),
        (25.0, 513.0, 80.0),
        (31.5, 405.0, 63.2),
        (40.0, 314.0, 49.4),
        (50.0, 246.0, 38.8),
        (63.0, 186.0, 29.5),
        (80.0, 132.0, 21.1),
        (100.0, 88.7, 14.1),
        (125.0, 54.0, 8.63),
        (160.0, 28.5, 4.55),
        (200.0, 15.2, 2.43),
    ];

    /// The table is evaluated at the NOMINAL band centres: all 34 × 2 entries then agree
    /// within 0.33 %, whereas the exact preferred frequencies 10^(k/10) are off by up to
    /// 2.6 % (e.g. 160 Hz vs 158.49 Hz on the steep low-pass skirt), so the published
    /// values were computed at the nominal frequencies.
    #[test]
    fn analog_magnitude_matches_iso2631_table3() {
        for &(f, wk, wd) in &TABLE3 {
            for (w, expected) in [(Weighting::Wk, wk), (Weighting::Wd, wd)] {
                let got = 1000.0 * w.magnitude(f);
                let rel = (got / expected - 1.0).abs();
                assert!(
                    rel < 0.005,
                    "{w:?} at {f} Hz: {got} vs table {expected} ({:.3} %)",
                    100.0 * rel
                );
            }
        }
    }

    #[test]
    fn state_space_response_matches_direct_formula() {
        for w in Weighting::ALL {
            let sys = w.state_space();
            let expected_order = if w == Weighting::Wk { 8 } else { 6 };
            assert_eq!(sys.order(), expected_order, "{w:?}");
            for &f in &[0.05, 0.3, 1.0, 2.37, 4.0, 12.5, 47.0, 100.0, 400.0] {
                let direct = w.response(f);
                let ss = sys.response(f).expect("not a pole");
                let err = (ss - direct).norm() / direct.norm();
                assert!(err < 1e-10, "{w:?} at {f} Hz: {ss} vs {direct}");
            }
        }
    }

    #[test]
    fn limits_of_the_response() {
        // Independent asymptotes: W(0) = 0 (high-pass); far below f1 the magnitude is
        // (f/f1)² · H_t(0) · H_s(0) with H_t(0) = 1 and H_s(0) = (f5/f6)² (Wk, Wj); far
        // above f2 it is (f2/f)² · H_t(∞) · H_s(∞) with H_s(∞) = 1 and
        // |H_t(∞)| = f4²/(f3 f) (Wk, Wd, Wc, We) or 1 (Wj).
        for (w, step, f3f4) in [
            (Weighting::Wk, (2.37f64 / 3.35).powi(2), Some((12.5, 12.5))),
            (Weighting::Wd, 1.0, Some((2.0, 2.0))),
            (Weighting::Wc, 1.0, Some((8.0, 8.0))),
            (Weighting::We, 1.0, Some((1.0, 1.0))),
            (Weighting::Wj, (3.75f64 / 5.32).powi(2), None),
        ] {
            assert_eq!(w.magnitude(0.0), 0.0);
            assert_eq!(w.magnitude(f64::INFINITY), 0.0);
            let hi_f = 1e6;
            let hi = w.magnitude(hi_f);
            let transition = f3f4.map_or(1.0, |(f3, f4): (f64, f64)| f4 * f4 / (f3 * hi_f));
            let expected_hi = (100.0 / hi_f).powi(2) * transition;
            assert!(
                (hi / expected_hi - 1.0).abs() < 1e-3,
                "{w:?}: {hi} vs {expected_hi}"
            );
            let lo = w.magnitude(1e-4);
            let expected = (1e-4f64 / 0.4).powi(2) * step;
            assert!(
                (lo / expected - 1.0).abs() < 1e-3,
                "{w:?}: {lo} vs {expected}"
            );
        }
    }

    /// Amplitude of the steady-state part of y at frequency f: projection on e^{−jωt}
    /// over an integer number of periods after `skip` samples.
    fn steady_amplitude(y: &[f64], f: f64, dt: f64, skip: usize, periods: usize) -> f64 {
        let per = (1.0 / (f * dt)).round() as usize;
        let n = per * periods;
        let mut acc = Complex64::new(0.0, 0.0);
        for (k, &v) in y[skip..skip + n].iter().enumerate() {
            let t = (skip + k) as f64 * dt;
            acc += v * Complex64::from_polar(1.0, -2.0 * PI * f * t);
        }
        2.0 * acc.norm() / n as f64
    }

    fn sine(f: f64, dt: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| (2.0 * PI * f * k as f64 * dt).sin())
            .collect()
    }

    /// Steady-state sine amplitude through the discretised filter vs the analog |W(f)|.
    /// 1 and 5 Hz at dt = 1 ms against |W| within 0.1 %; at 20 Hz the piecewise-linear
    /// interpolation of a 1 ms sampled sine loses sinc²(0.02) = 0.13 % by itself, so 20 Hz
    /// is run at dt = 0.25 ms (loss 0.008 %). A tighter check including the sinc² factor
    /// follows in `digital_sine_amplitude_matches_foh_theory`.
    #[test]
    fn digital_sine_amplitude_matches_analog_magnitude() {
        for w in [Weighting::Wk, Weighting::Wd, Weighting::Wj] {
            for &(f, dt) in &[(1.0, 1e-3), (5.0, 1e-3), (20.0, 2.5e-4)] {
                let skip = (10.0 / dt) as usize;
                let n = skip + (5.0 / dt) as usize + 10;
                let y = weight_signal(w, &sine(f, dt, n), dt).expect("valid");
                let amp = steady_amplitude(&y, f, dt, skip, (4.0 * f) as usize);
                let expected = w.magnitude(f);
                let rel = (amp / expected - 1.0).abs();
                assert!(rel < 1e-3, "{w:?} {f} Hz: {amp} vs {expected}");
            }
        }
    }

    /// With the first-order-hold signal model the sampled steady-state gain is
    /// |W(f)|·sinc²(f dt) (images at k/dt ± f are negligible after W); check to 0.01 %,
    /// which would reject a zero-order-hold discretisation (gain sinc, 0.066 % off at
    /// 20 Hz) or a missing interpolation term.
    #[test]
    fn digital_sine_amplitude_matches_foh_theory() {
        let dt = 1e-3;
        for w in [Weighting::Wk, Weighting::Wd] {
            for &f in &[1.0, 5.0, 20.0, 50.0] {
                let skip = 10_000;
                let n = skip + 5_000 + 10;
                let y = weight_signal(w, &sine(f, dt, n), dt).expect("valid");
                let amp = steady_amplitude(&y, f, dt, skip, (4.0 * f) as usize);
                let x = PI * f * dt;
                let sinc = x.sin() / x;
                let expected = w.magnitude(f) * sinc * sinc;
                let rel = (amp / expected - 1.0).abs();
                assert!(rel < 1e-4, "{w:?} {f} Hz: {amp} vs {expected} ({rel:e})");
            }
        }
    }

    #[test]
    fn weighted_rms_of_sine_is_magnitude_over_sqrt2() {
        // 8 Hz sine, 60 s: the start-up transient contributes < 0.1 % to the mean square.
        let dt = 1e-3;
        let f = 8.0;
        let a = 2.0;
        let x: Vec<f64> = sine(f, dt, 60_001).iter().map(|v| a * v).collect();
        let rms = weighted_rms(Weighting::Wk, &x, dt).expect("valid");
        let expected = a * Weighting::Wk.magnitude(f) / 2f64.sqrt();
        assert!((rms / expected - 1.0).abs() < 2e-3, "{rms} vs {expected}");
    }

    #[test]
    fn vdv_of_sine_matches_closed_form() {
        // ∫₀ᵀ (A sin ωt)⁴ dt = (3/8) A⁴ T over whole periods.
        let dt = 1e-3;
        let (a, f, t): (f64, f64, f64) = (1.7, 4.0, 10.0);
        let n = (t / dt).round() as usize + 1;
        let x: Vec<f64> = sine(f, dt, n).iter().map(|v| a * v).collect();
        let got = vdv(&x, dt);
        let expected = (3.0 / 8.0 * a.powi(4) * t).powf(0.25);
        assert!((got / expected - 1.0).abs() < 1e-9, "{got} vs {expected}");
        assert_eq!(try_vdv(&x, dt), Ok(got));
    }

    #[test]
    fn trapezoidal_rms_of_ramp() {
        // a = t on [0, 1]: (1/T)∫ t² dt = 1/3; trapezoid with 3 points: (0 + 0.25 + 0.5)/2.
        let a = [0.0, 0.5, 1.0];
        assert!((trapezoid_rms(&a) - (0.375f64).sqrt()).abs() < 1e-15);
        assert_eq!(trapezoid_rms(&[-3.0]), 3.0);
    }

    #[test]
    fn invalid_input_is_rejected() {
        let path = |r: Result<Vec<f64>>| match r {
            Err(Error::Invalid { path, .. }) => path,
            other => panic!("expected Invalid, got {other:?}"),
        };
        assert_eq!(path(weight_signal(Weighting::Wk, &[], 1e-3)), "signal");
        assert_eq!(
            path(weight_signal(Weighting::Wk, &[0.0, f64::NAN], 1e-3)),
            "signal[1]"
        );
        assert_eq!(path(weight_signal(Weighting::Wk, &[0.0], 0.0)), "dt");
        assert_eq!(path(weight_signal(Weighting::Wk, &[0.0], f64::NAN)), "dt");
        assert!(weighted_rms(Weighting::Wd, &[1.0], -1.0).is_err());
        assert_eq!(vdv(&[1.0, f64::INFINITY], 1e-3), 0.0);
        assert_eq!(vdv(&[1.0, 2.0], 0.0), 0.0);
        assert!(try_vdv(&[1.0, 2.0], 0.0).is_err());
        assert!(try_vdv(&[], 1.0).is_err());
    }
}
