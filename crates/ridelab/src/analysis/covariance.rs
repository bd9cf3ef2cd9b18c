//! Stationary covariance of a linear vehicle on a random road, by the Lyapunov equation.
//!
//! # The road as a shaping filter
//!
//! Each track's height z_r is the output of white noise ξ (E[ξ(t)ξ(τ)] = δ(t − τ))
//! through two first-order stages, at speed V:
//!
//! ż₁ = −α z₁ + β ξ,  ż_r = γ (z₁ − z_r),
//! α = 2π n_min V,  γ = 2π n_max V,  β = π n0 √(2 G_d(n0) V),
//!
//! whose spatial one-sided PSD is G_d(n0) n0² / ((n² + n_min²)(1 + (n/n_max)²)): the ISO
//! 8608 law with w = 2 (G_d(n0)(n/n0)⁻², ISO 8608:2016 eq. (3)) between the corners,
//! flat below n_min and falling as n⁻⁴ above n_max ([`Spectrum::Filter`], which the road
//! generator can also draw). The first stage is the classic first-order road model
//! (e.g. Mitschke & Wallentowitz, "Dynamik der Kraftfahrzeuge", ch. on road
//! excitation); the second keeps the road rate ż_r of finite variance, so that every
//! output, the tyre force through the tyre damper included, has a finite r.m.s. Its
//! height variance is β²γ / (2α(α + γ)) = π G_d(n0) n0² n_max / (2 n_min (n_min + n_max)),
//! against G_d(n0) n0² (1/n_min − 1/n_max) for the band-limited ISO road of the same
//! parameters (about π/2 times as much, nearly all of it at wavelengths beyond 1/n_min).
//!
//! # The wheelbase delay
//!
//! A wheel `lag` metres behind the first wheel of its track reads the same height
//! τ = lag/V later. e^{−sτ} is replaced by its (p, p) Padé approximant
//! P(−sτ)/P(sτ), P(x) = Σ_k (2p − k)! p! / ((2p)! k! (p − k)!) x^k, realised as a cascade
//! of first- and second-order all-pass sections from the roots of P (well conditioned,
//! unlike the companion form). An all-pass keeps each wheel's own input spectrum exact;
//! only the front–rear correlation carries the approximation, and the result reports
//! how much its r.m.s. values move from order p to p + 2.
//!
//! # The covariance
//!
//! The car (ẋ = A x + B_z z + B_ż ż, y = C x + D_z z + D_ż ż, from [`linearize`]), the
//! filters, the delays and, for every Wk-weighted channel, the ISO 2631-1 Wk filter
//! ([`Weighting::state_space`]) driven by that channel, form one system Ẋ = Ā X + B̄ ξ with
//! every channel an output y = C̄ X. Its stationary covariance P solves
//! Ā P + P Āᵀ + B̄ B̄ᵀ = 0 ([`lyapunov_schur`]), and r.m.s. y = √(C̄ P C̄ᵀ) (zero mean: all
//! channels are deviations from static equilibrium).

use super::linear::{linearize, LinearModel};
use crate::error::{Error, Result};
use crate::linalg::lyapunov_schur;
use crate::metrics::iso2631::{StateSpace, Weighting};
use crate::metrics::Metrics;
use crate::road::iso8608::{Iso8608Settings, N0};
use crate::road::shaping::ShapingFilter;
use crate::road::Side;
use crate::sim::Plant;
use crate::vehicle::VehicleModel;
use nalgebra::{DMatrix, DVector, RowDVector};
use std::f64::consts::PI;

/// Default Padé order p of the wheelbase delay.
pub const DEFAULT_PADE_ORDER: usize = 6;
/// Highest Padé order accepted (the roots of P lose accuracy beyond it).
pub const MAX_PADE_ORDER: usize = 12;
/// Largest relative mismatch between the model and its linearisation accepted.
pub const LINEARITY_TOLERANCE: f64 = 1e-6;

/// The shaping filter of one track realised in time at speed V (module documentation):
/// ẋ_f = A x_f + B ξ, z_r = C x_f, driven by unit white noise ξ.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadFilter {
    /// α = 2π n_min V (1/s), the first stage's pole.
    pub alpha: f64,
    /// γ = 2π n_max V (1/s), the low-pass pole.
    pub gamma: f64,
    /// β = π n0 √(2 G_d(n0) V) (m/√s), the noise gain.
    pub beta: f64,
    /// The realisation: states z₁, the fractional sections (w ≠ 2), z_r.
    pub system: StateSpace,
    /// Largest deviation (dB) of the model's PSD from the ISO law over
    /// [2 n_min, n_max/2] ([`ShapingFilter::fit_error_db`]).
    pub fit_error_db: f64,
}

/// Refuses settings the rational road model cannot describe: waviness outside (0, 4)
/// (path `waviness`).
pub fn check_rational(settings: &Iso8608Settings) -> Result<()> {
    if settings.waviness > 0.0 && settings.waviness < 4.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            "waviness",
            format!(
                "the covariance analysis models waviness in (0, 4) by a rational shaping filter; got {}",
                settings.waviness
            ),
        ))
    }
}

impl RoadFilter {
    /// The filter of `settings` at `speed` (m/s, > 0): the first stage β/(s + α), for
    /// w ≠ 2 the sections (s + 2πV z_k)/(s + 2πV p_k) of the spatial model's F (times its
    /// gain K), then γ/(s + γ). Errors: waviness outside (0, 4) (`waviness`), invalid
    /// settings (their field), speed not positive (`speed`).
    pub fn new(settings: &Iso8608Settings, speed: f64) -> Result<Self> {
        settings.validate()?;
        check_rational(settings)?;
        if !(speed.is_finite() && speed > 0.0) {
            return Err(Error::invalid(
                "speed",
                format!("must be a finite speed > 0 m/s, got {speed}"),
            ));
        }
        let model = ShapingFilter::new(settings);
        let alpha = 2.0 * PI * settings.n_min * speed;
        let gamma = 2.0 * PI * settings.n_max * speed;
        let beta = PI * N0 * (2.0 * settings.gd_n0 * speed).sqrt();
        let section = |a: f64, b: f64, c: f64, d: f64| StateSpace {
            a: DMatrix::from_element(1, 1, a),
            b: DVector::from_element(1, b),
            c: RowDVector::from_element(1, c),
            d,
        };
        let w = 2.0 * PI * speed;
        let mut sys = section(-alpha, beta, model.gain, 0.0);
        for (z, p) in &model.pairs {
            sys = sys.series(&section(-w * p, 1.0, w * (z - p), 1.0));
        }
        sys = sys.series(&section(-gamma, gamma, 1.0, 0.0));
        Ok(RoadFilter {
            alpha,
            gamma,
            beta,
            system: sys,
            fit_error_db: model.fit_error_db(settings),
        })
    }

    /// Stationary height variance C P Cᵀ (m²) and road-rate variance (C A) P (C A)ᵀ
    /// (m²/s²; C B = 0: no white part) from one Lyapunov solve A P + P Aᵀ + B Bᵀ = 0.
    /// For w = 2: β²γ / (2α(α + γ)) and β²γ² / (2(α + γ)).
    pub fn variances(&self) -> Result<RoadVariances> {
        let b = DMatrix::from_column_slice(self.system.order(), 1, self.system.b.as_slice());
        let p = lyapunov_schur(&self.system.a, &(&b * b.transpose()))?.0;
        let ca = &self.system.c * &self.system.a;
        Ok(RoadVariances {
            height: (&self.system.c * &p * self.system.c.transpose())[0],
            rate: (&ca * &p * ca.transpose())[0],
        })
    }
}

/// The stationary variances of a [`RoadFilter`]'s output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadVariances {
    /// Height variance (m²).
    pub height: f64,
    /// Road-rate variance (m²/s²).
    pub rate: f64,
}

/// A random road for the analysis: constant speed and the ISO 8608 parameters of each
/// track; `right = None` means the right track is the left one (identical tracks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomRoad {
    /// Forward speed V (m/s).
    pub speed: f64,
    pub left: Iso8608Settings,
    pub right: Option<Iso8608Settings>,
}

/// The (p, p) Padé approximant of e^{−sτ} as an all-pass cascade (module documentation);
/// for τ = 0 the identity (no states). Errors: p outside 1 ..= [`MAX_PADE_ORDER`], τ
/// negative or not finite.
pub fn pade_delay(tau: f64, p: usize) -> Result<StateSpace> {
    if !(1..=MAX_PADE_ORDER).contains(&p) {
        return Err(Error::invalid(
            "pade_order",
            format!("must be 1 to {MAX_PADE_ORDER}, got {p}"),
        ));
    }
    if !(tau.is_finite() && tau >= 0.0) {
        return Err(Error::invalid(
            "delay",
            format!("must be finite and ≥ 0 s, got {tau}"),
        ));
    }
    let mut sys = StateSpace {
        a: DMatrix::zeros(0, 0),
        b: DVector::zeros(0),
        c: RowDVector::zeros(0),
        d: 1.0,
    };
    if tau == 0.0 {
        return Ok(sys);
    }
    // c_0 = 1, c_{k+1} = c_k (p − k) / ((2p − k)(k + 1)).
    let mut coef = vec![1.0f64; p + 1];
    for k in 0..p {
        coef[k + 1] = coef[k] * (p - k) as f64 / (((2 * p - k) * (k + 1)) as f64);
    }
    // Roots of P (in σ = sτ) as the eigenvalues of the monic companion matrix.
    let mut comp = DMatrix::<f64>::zeros(p, p);
    for k in 0..p {
        comp[(0, k)] = -coef[p - 1 - k] / coef[p];
        if k + 1 < p {
            comp[(k + 1, k)] = 1.0;
        }
    }
    let roots = comp
        .try_schur(1e-15, 10_000)
        .ok_or_else(|| Error::Linalg("Padé roots: the Schur iteration did not converge".into()))?
        .complex_eigenvalues();
    for r in roots.iter() {
        let section = if r.im.abs() <= 1e-9 * r.norm() {
            // (σ + r)/(σ − r) = 1 + 2r/(σ − r).
            StateSpace {
                a: DMatrix::from_element(1, 1, r.re / tau),
                b: DVector::from_element(1, 1.0 / tau),
                c: RowDVector::from_element(1, 2.0 * r.re),
                d: 1.0,
            }
        } else if r.im > 0.0 {
            // (σ² + 2aσ + m²)/(σ² − 2aσ + m²) = 1 + 4aσ/(σ² − 2aσ + m²), a = Re r.
            let (a, m2) = (r.re, r.norm_sqr());
            StateSpace {
                a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0 / tau, -m2 / tau, 2.0 * a / tau]),
                b: DVector::from_column_slice(&[0.0, 1.0 / tau]),
                c: RowDVector::from_row_slice(&[0.0, 4.0 * a]),
                d: 1.0,
            }
        } else {
            continue;
        };
        sys = sys.series(&section);
    }
    if p % 2 == 1 {
        sys.c = -sys.c;
        sys.d = -sys.d;
    }
    if sys.order() != p {
        return Err(Error::Linalg(format!(
            "Padé order {p}: found {} of the denominator's roots",
            sys.order()
        )));
    }
    Ok(sys)
}

/// The result of [`covariance`], with its verification.
#[derive(Debug, Clone)]
pub struct Covariance {
    /// Stationary metrics under the names of metrics.json: `<channel>.rms` for every
    /// channel, `<channel>.wk_rms` for the Wk-weighted ones, `<c>.tire_force.rel_rms`
    /// and the `corner_mean.<stat>` of models with more than one corner.
    pub metrics: Metrics,
    /// Forward speed V (m/s).
    pub speed: f64,
    /// States of the augmented system (car, road filters, delays, Wk filters).
    pub states: usize,
    /// Each track's filter (left, then right when independent).
    pub filters: Vec<RoadFilter>,
    /// Delay τ (s) of each corner behind the first wheel on its track, in corner order.
    pub delays: Vec<(String, f64)>,
    pub pade_order: usize,
    /// The order the result is compared with: p + 2, or p − 2 for p = 11 and 12.
    pub compared_order: usize,
    /// Largest relative change of any r.m.s. metric from Padé order p to
    /// `compared_order` (0 when no wheel is delayed): the delay approximation's share of
    /// the error.
    pub pade_change: f64,
    /// For each corner whose tyre can lift off: the probability that a Gaussian dynamic
    /// tyre load of the computed r.m.s. is below −W (the tyre would leave the road), which
    /// the linear analysis does not model. Above about 1 % the result is not the car's.
    pub lift_off_probability: Vec<(String, f64)>,
    /// Backward error ‖Ā P + P Āᵀ + B̄ B̄ᵀ‖_F / (2‖Ā‖_F‖P‖_F + ‖B̄ B̄ᵀ‖_F) of the
    /// Lyapunov solution ([`lyapunov_schur`]).
    pub residual: f64,
    /// Largest relative mismatch between the model's right-hand side and outputs and
    /// their linearisation at a perturbed state (≤ [`LINEARITY_TOLERANCE`], else an
    /// error): the model is linear.
    pub linearity_error: f64,
}

/// How the road enters the car: per corner, the rows of X that give its height and rate.
struct Augmented {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    /// Every channel of the car as a row of X (ny × n).
    outputs: DMatrix<f64>,
}

/// Which track a wheel reads: 0 (left) or 1 (right, independent tracks only).
fn track_of(side: Side, independent: bool) -> usize {
    match (side, independent) {
        (Side::Right, true) => 1,
        _ => 0,
    }
}

/// Each wheel's delay (s) behind the first wheel on its track: (lag − min lag)/V, with
/// `wheels` as (lag behind the front axle in m, side).
fn wheel_delays(wheels: &[(f64, Side)], independent: bool, speed: f64) -> Vec<f64> {
    let first_lag = |t: usize| {
        wheels
            .iter()
            .filter(|(_, s)| track_of(*s, independent) == t)
            .map(|(l, _)| *l)
            .fold(f64::INFINITY, f64::min)
    };
    wheels
        .iter()
        .map(|(lag, side)| (lag - first_lag(track_of(*side, independent))) / speed)
        .collect()
}

/// Ā, B̄ and the car's channels as rows of X, for Padé order `p`.
fn assemble(
    lin: &LinearModel,
    wheels: &[(f64, Side)],
    filters: &[RoadFilter],
    independent: bool,
    speed: f64,
    p: usize,
) -> Result<Augmented> {
    let nx = lin.a.nrows();
    let nf: usize = filters.iter().map(|f| f.system.order()).sum();
    // Filter t's states start at foff[t].
    let mut foff = Vec::with_capacity(filters.len());
    let mut acc = nx;
    for f in filters {
        foff.push(acc);
        acc += f.system.order();
    }
    // Delay groups: (track, lag) pairs behind the first wheel of their track.
    let mut groups: Vec<(usize, f64, StateSpace)> = Vec::new();
    let mut corner_group = Vec::with_capacity(wheels.len());
    for ((_, side), tau) in wheels.iter().zip(wheel_delays(wheels, independent, speed)) {
        let t = track_of(*side, independent);
        if tau <= 0.0 {
            corner_group.push(None);
            continue;
        }
        let k = match groups
            .iter()
            .position(|(gt, gtau, _)| *gt == t && *gtau == tau)
        {
            Some(k) => k,
            None => {
                groups.push((t, tau, pade_delay(tau, p)?));
                groups.len() - 1
            }
        };
        corner_group.push(Some(k));
    }
    let nd: usize = groups.iter().map(|g| g.2.order()).sum();
    let n = nx + nf + nd;
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DMatrix::<f64>::zeros(n, filters.len());
    // Filters: ẋ_f = A_f x_f + B_f ξ_t; z_r = C_f x_f, ż_r = C_f A_f x_f (C_f B_f = 0).
    for (t, f) in filters.iter().enumerate() {
        let (o, m) = (foff[t], f.system.order());
        a.view_mut((o, o), (m, m)).copy_from(&f.system.a);
        for i in 0..m {
            b[(o + i, t)] = f.system.b[i];
        }
    }
    // Height and rate rows of each track's filter output.
    let height_row = |t: usize| {
        let mut r = RowDVector::<f64>::zeros(n);
        let c = &filters[t].system.c;
        r.columns_mut(foff[t], c.len()).copy_from(c);
        r
    };
    let rate_row = |t: usize| {
        let mut r = RowDVector::<f64>::zeros(n);
        let ca = &filters[t].system.c * &filters[t].system.a;
        r.columns_mut(foff[t], ca.len()).copy_from(&ca);
        r
    };
    // Delays: ẋ_g = A_g x_g + B_g z_r(t); y_g = C_g x_g + D_g z_r(t);
    // ẏ_g = C_g (A_g x_g + B_g z_r) + D_g ż_r.
    let mut group_rows = Vec::with_capacity(groups.len());
    let mut off = nx + nf;
    for (t, _, g) in &groups {
        let ng = g.order();
        a.view_mut((off, off), (ng, ng)).copy_from(&g.a);
        let zr = height_row(*t);
        for i in 0..ng {
            for j in 0..n {
                a[(off + i, j)] += g.b[i] * zr[j];
            }
        }
        let mut h = &zr * g.d;
        let mut r = rate_row(*t) * g.d;
        let ca = &g.c * &g.a;
        let cb = (&g.c * &g.b)[0];
        for j in 0..ng {
            h[off + j] += g.c[j];
            r[off + j] += ca[j];
        }
        r += &zr * cb;
        group_rows.push((h, r));
        off += ng;
    }
    // The car, driven by each corner's height and rate rows.
    a.view_mut((0, 0), (nx, nx)).copy_from(&lin.a);
    let ny = lin.c.nrows();
    let mut outputs = DMatrix::<f64>::zeros(ny, n);
    outputs.view_mut((0, 0), (ny, nx)).copy_from(&lin.c);
    for (corner, (_, zc, rc)) in lin.road_columns.iter().enumerate() {
        let t = track_of(wheels[corner].1, independent);
        let (h, r) = match corner_group[corner] {
            Some(k) => group_rows[k].clone(),
            None => (height_row(t), rate_row(t)),
        };
        for i in 0..nx {
            let (bz, br) = (lin.b[(i, *zc)], rc.map_or(0.0, |c| lin.b[(i, c)]));
            for j in 0..n {
                a[(i, j)] += bz * h[j] + br * r[j];
            }
        }
        for o in 0..ny {
            let (dz, dr) = (lin.d[(o, *zc)], rc.map_or(0.0, |c| lin.d[(o, c)]));
            for j in 0..n {
                outputs[(o, j)] += dz * h[j] + dr * r[j];
            }
        }
    }
    Ok(Augmented { a, b, outputs })
}

/// Whether a channel gets a Wk-weighted r.m.s. in metrics.json (the same channels as
/// the online metrics).
fn weighted(name: &str) -> bool {
    crate::metrics::online::is_wk_weighted(name)
}

/// The stationary metrics for Padé order `p`: (metrics, states, residual).
fn solve(
    model: &VehicleModel,
    lin: &LinearModel,
    filters: &[RoadFilter],
    independent: bool,
    speed: f64,
    p: usize,
) -> Result<(Metrics, usize, f64)> {
    let aug = assemble(lin, model.wheel_positions(), filters, independent, speed, p)?;
    let channels = model.channels();
    let wk = Weighting::Wk.state_space();
    let wk_outputs: Vec<usize> = (0..channels.len())
        .filter(|&o| weighted(&channels[o].name))
        .collect();
    let n0 = aug.a.nrows();
    let nw = wk.order();
    let n = n0 + nw * wk_outputs.len();
    let mut a = DMatrix::<f64>::zeros(n, n);
    a.view_mut((0, 0), (n0, n0)).copy_from(&aug.a);
    let mut b = DMatrix::<f64>::zeros(n, aug.b.ncols());
    b.view_mut((0, 0), (n0, aug.b.ncols())).copy_from(&aug.b);
    // Wk of channel y = C̄_y X: ẋ_w = A_w x_w + B_w C̄_y X, y_w = C_w x_w + D_w C̄_y X.
    let mut wk_rows = Vec::with_capacity(wk_outputs.len());
    for (k, &o) in wk_outputs.iter().enumerate() {
        let off = n0 + k * nw;
        let cy = aug.outputs.row(o);
        a.view_mut((off, off), (nw, nw)).copy_from(&wk.a);
        a.view_mut((off, 0), (nw, n0)).copy_from(&(&wk.b * cy));
        let mut row = RowDVector::<f64>::zeros(n);
        row.columns_mut(0, n0).copy_from(&(cy * wk.d));
        row.columns_mut(off, nw).copy_from(&wk.c);
        wk_rows.push((o, row));
    }
    let q = &b * b.transpose();
    let (pcov, residual) = lyapunov_schur(&a, &q)?;
    let variance = |row: &RowDVector<f64>| (row * &pcov * row.transpose())[0].max(0.0);
    let mut m = Metrics::default();
    for (o, ch) in channels.iter().enumerate() {
        let mut row = RowDVector::<f64>::zeros(n);
        row.columns_mut(0, n0).copy_from(&aug.outputs.row(o));
        m.insert(
            format!("{}.rms", ch.name),
            ch.unit.as_str(),
            variance(&row).sqrt(),
        );
    }
    for (o, row) in &wk_rows {
        let ch = &channels[*o];
        m.insert(
            format!("{}.wk_rms", ch.name),
            ch.unit.as_str(),
            variance(row).sqrt(),
        );
    }
    let loads: Vec<(String, f64)> = model
        .vehicle
        .corners
        .iter()
        .zip(model.static_tire_loads())
        .map(|(c, w)| (c.id.clone(), *w))
        .collect();
    for (id, w) in &loads {
        if let Some(r) = m.get(&format!("{id}.tire_force.rms")) {
            m.insert(format!("{id}.tire_force.rel_rms"), "1", r / w);
        }
    }
    crate::metrics::online::corner_means(&mut m, &loads);
    Ok((m, n, residual))
}

/// The largest relative mismatch between the model and `lin` at a perturbed state and
/// input (positions 1 mm, velocities 1 cm/s scale; every input perturbed).
fn linearity_error(model: &VehicleModel, lin: &LinearModel) -> f64 {
    let nx = lin.a.nrows();
    let nu = lin.b.ncols();
    let x0 = model.initial_state();
    let dx: Vec<f64> = (0..nx)
        .map(|j| 1e-3 * (1.3 * j as f64 + 0.7).sin())
        .collect();
    let dv: Vec<f64> = (0..nu)
        .map(|j| 1e-3 * (0.9 * j as f64 + 0.4).cos())
        .collect();
    let x: Vec<f64> = x0.iter().zip(&dx).map(|(a, b)| a + b).collect();
    let nc = model.vehicle.corners.len();
    let mut road = vec![(0.0, 0.0); nc];
    for (i, (_, zc, rc)) in lin.road_columns.iter().enumerate() {
        road[i] = (dv[*zc], rc.map_or(0.0, |j| dv[j]));
    }
    let cmd0 = lin.inputs.len() - model.n_commands();
    let u = &dv[cmd0..];
    let mut f = vec![0.0; nx];
    let mut y = vec![0.0; lin.c.nrows()];
    model.rhs_explicit(&x, u, &road, [0.0; 3], &mut f);
    model.outputs_explicit(&x, u, &road, [0.0; 3], &mut y);
    let mut f0 = vec![0.0; nx];
    let mut y0 = vec![0.0; lin.c.nrows()];
    let zero_road = vec![(0.0, 0.0); nc];
    let zero_u = vec![0.0; model.n_commands()];
    model.rhs_explicit(&x0, &zero_u, &zero_road, [0.0; 3], &mut f0);
    model.outputs_explicit(&x0, &zero_u, &zero_road, [0.0; 3], &mut y0);
    let dxv = DVector::from_vec(dx);
    let dvv = DVector::from_vec(dv);
    let lf = &lin.a * &dxv + &lin.b * &dvv;
    let ly = &lin.c * &dxv + &lin.d * &dvv;
    let rel = |got: &[f64], base: &[f64], lin: &DVector<f64>| {
        let err: f64 = got
            .iter()
            .zip(base)
            .zip(lin.iter())
            .map(|((g, b), l)| (g - b - l).powi(2))
            .sum::<f64>()
            .sqrt();
        err / lin.norm().max(f64::MIN_POSITIVE)
    };
    rel(&f, &f0, &lf).max(rel(&y, &y0, &ly))
}

/// The stationary r.m.s. of every channel of `model` on `road` (module documentation).
///
/// Errors: a model that is not linear (MR dampers, bilinear dampers, McPherson geometry:
/// path `vehicle`; lift-off is reported as a probability instead), a model with actuators or semi-active commands
/// is analysed with its commands at zero (the caller refuses controllers), a road the
/// filter cannot describe (`road.*`), a Padé order outside 1 ..= 12 (`pade_order`), an
/// unstable model (Lyapunov: no stationary covariance).
pub fn covariance(
    model: &VehicleModel,
    road: &RandomRoad,
    pade_order: usize,
) -> Result<Covariance> {
    if !(1..=MAX_PADE_ORDER).contains(&pade_order) {
        return Err(Error::invalid(
            "pade_order",
            format!("must be 1 to {MAX_PADE_ORDER}, got {pade_order}"),
        ));
    }
    let lin = linearize(model)?;
    let lin_err = linearity_error(model, &lin);
    if lin_err.is_nan() || lin_err > LINEARITY_TOLERANCE {
        return Err(Error::invalid(
            "vehicle",
            format!(
                "the model is not linear (its right-hand side differs from its linearisation by {lin_err:.1e} relative at a 1 mm perturbation; MR or bilinear dampers and McPherson geometry are nonlinear): the covariance analysis needs a linear model; run a Monte Carlo batch instead"
            ),
        ));
    }
    let independent = road.right.is_some();
    let mut filters = vec![RoadFilter::new(&road.left, road.speed)?];
    if let Some(r) = &road.right {
        filters.push(RoadFilter::new(r, road.speed)?);
    }
    let wheels = model.wheel_positions();
    let uses_right = independent && wheels.iter().any(|(_, s)| *s == Side::Right);
    if !uses_right {
        filters.truncate(1);
    }
    let independent = independent && uses_right;
    let (metrics, states, residual) =
        solve(model, &lin, &filters, independent, road.speed, pade_order)?;
    let delays: Vec<(String, f64)> = model
        .vehicle
        .corners
        .iter()
        .map(|c| c.id.clone())
        .zip(wheel_delays(wheels, independent, road.speed))
        .collect();
    // The change to order p + 2, or from p − 2 where p + 2 is beyond the highest order.
    let other_order = if pade_order + 2 <= MAX_PADE_ORDER {
        pade_order + 2
    } else {
        pade_order - 2
    };
    let pade_change = if delays.iter().any(|(_, t)| *t > 0.0) {
        let (finer, _, _) = solve(model, &lin, &filters, independent, road.speed, other_order)?;
        metrics
            .iter()
            .filter(|k| k.name.ends_with("rms"))
            .filter_map(|k| {
                finer
                    .get(&k.name)
                    .map(|f| (k.value - f).abs() / f.abs().max(f64::MIN_POSITIVE))
            })
            .fold(0.0, f64::max)
    } else {
        0.0
    };
    // P(dynamic tyre load < −W) for a Gaussian load of the computed r.m.s., at corners
    // whose tyre can lift off: Φ(−1/rel_rms) = erfc(1/(√2 rel_rms))/2.
    let lift_off_probability: Vec<(String, f64)> = model
        .vehicle
        .corners
        .iter()
        .filter(|c| c.tire.lift_off)
        .filter_map(|c| {
            metrics
                .get(&format!("{}.tire_force.rel_rms", c.id))
                .map(|r| {
                    (
                        c.id.clone(),
                        0.5 * libm::erfc(1.0 / (std::f64::consts::SQRT_2 * r)),
                    )
                })
        })
        .collect();
    Ok(Covariance {
        metrics,
        lift_off_probability,
        compared_order: other_order,
        speed: road.speed,
        states,
        filters,
        delays,
        pade_order,
        pade_change,
        residual,
        linearity_error: lin_err,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    /// The Padé all-pass has |H| = 1 and the phase of e^{−jωτ} to within 1e-6 rad up to
    /// ωτ = 1 for p = 6; odd orders too; τ = 0 is the identity.
    #[test]
    fn pade_is_an_all_pass_close_to_the_delay() {
        for p in [1usize, 3, 6, 9, 12] {
            let tau = 0.09;
            let sys = pade_delay(tau, p).expect("valid");
            assert_eq!(sys.order(), p);
            for f in [0.01, 0.5, 2.0, 10.0, 50.0] {
                let h: Complex64 = sys.response(f).expect("not a pole");
                assert!(
                    (h.norm() - 1.0).abs() < 1e-9,
                    "p {p}, f {f}: |H| = {}",
                    h.norm()
                );
                let wt = 2.0 * PI * f * tau;
                if p == 6 && wt <= 1.0 {
                    let err = (h * Complex64::from_polar(1.0, wt)).arg().abs();
                    assert!(err < 1e-6, "p {p}, ωτ {wt}: phase error {err}");
                }
            }
        }
        assert_eq!(pade_delay(0.0, 6).expect("valid").order(), 0);
        assert!(pade_delay(0.1, 0).is_err());
        assert!(pade_delay(0.1, 13).is_err());
        assert!(pade_delay(-1.0, 4).is_err());
    }

    /// The filter's variances in closed form against the Lyapunov solution of its own two
    /// states, and against the spatial PSD integral π g n0² n_max / (2 n_min (n_min + n_max)).
    #[test]
    fn road_filter_variances() {
        let s = Iso8608Settings::from_class(crate::road::iso8608::RoadClass::C);
        let f = RoadFilter::new(&s, 25.0).expect("valid");
        assert_eq!(f.system.order(), 2);
        let (al, ga, be) = (f.alpha, f.gamma, f.beta);
        let hv = be * be * ga / (2.0 * al * (al + ga));
        let rv = be * be * ga * ga / (2.0 * (al + ga));
        let v = f.variances().expect("stable");
        assert!((v.height / hv - 1.0).abs() < 1e-12);
        assert!((v.rate / rv - 1.0).abs() < 1e-10);
        let spatial = PI * s.gd_n0 * N0 * N0 * s.n_max / (2.0 * s.n_min * (s.n_min + s.n_max));
        assert!((hv / spatial - 1.0).abs() < 1e-12);
        // w = 2.5: the realisation's spatial PSD 2V|H(j2πnV)|² is the road model's.
        let s25 = Iso8608Settings { waviness: 2.5, ..s };
        let f25 = RoadFilter::new(&s25, 25.0).expect("valid");
        assert_eq!(f25.system.order(), 9);
        assert!(f25.fit_error_db < 1.1);
        let model = ShapingFilter::new(&s25);
        for n in [0.005, 0.05, 0.3, 2.0, 10.0] {
            let h = f25.system.response(n * 25.0).expect("not a pole");
            let got = 2.0 * 25.0 * h.norm_sqr();
            assert!(
                (got / model.psd(n) - 1.0).abs() < 1e-9,
                "n = {n}: {got} vs {}",
                model.psd(n)
            );
        }
        let bad = Iso8608Settings { waviness: 4.5, ..s };
        assert!(RoadFilter::new(&bad, 25.0).is_err());
        assert!(RoadFilter::new(&s, 0.0).is_err());
    }
}
