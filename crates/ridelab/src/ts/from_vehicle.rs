//! The Takagi–Sugeno model of a `VehicleModel`: the simulator's own equations, with every
//! nonlinear damper replaced by its sector form (`element::SectorForm`) frozen at the
//! premise values. No second vehicle template: the states, their names and order, the
//! commands and the road inputs are the simulator's.
//!
//! The T-S model is written about an operating point (x*, u*): every state at rest except
//! the coil states, which sit at the operating command u* (e.g. i₀ = 0.965 A, the middle
//! of the current range), so that ẋ = f(x*, u*) = 0 and x̃ = x − x*, ũ = u − u* are the
//! T-S coordinates. With the premises θ frozen, the vehicle is affine in (x, u, w), so
//! A(θ) = A₀ + Σ θ_j A_j (likewise B, E) is read column by column from the vehicle's
//! right-hand side: A e_k = f(x* + e_k, u*, 0) − f(x*, u*, 0). This is exact (to
//! rounding) because the frozen system is affine, not a finite-difference estimate.

use crate::element::{DamperElement, ElementInput};
use crate::error::{Error, Result};
use crate::fuzzy::takagi_sugeno::{OutputRow, Premise, TsModel};
use crate::sim::Plant;
use crate::vehicle::model::Eval;
use crate::vehicle::{Vehicle, VehicleModel};
use nalgebra::DMatrix;
use std::collections::BTreeMap;
use std::sync::Arc;

/// At most this many vehicle states in a vehicle's T-S model, so that the right-hand side
/// works in stack buffers (a 7-DOF car with four MR dampers has 22).
pub const MAX_STATES: usize = 64;
/// At most this many internal states in one damper of a T-S model (Bouc-Wen: z and the
/// coil current).
pub const MAX_ELEMENT_STATES: usize = 8;

/// A damper of the vehicle that brings premises.
#[derive(Debug, Clone)]
struct SectorDamper {
    corner: usize,
    /// Indices of the element's internal states in the vehicle's state vector.
    states: Vec<usize>,
    /// Its premises are `premise0 .. premise0 + n` of the model's.
    premise0: usize,
    n: usize,
    element: Arc<dyn DamperElement>,
}

/// The T-S model of a vehicle (see the module docs).
#[derive(Debug, Clone)]
pub struct VehicleTs {
    model: VehicleModel,
    /// The T-S states: the vehicle's, or without the coil states
    /// ([`VehicleTs::without_coil_lag`]).
    states: Vec<String>,
    /// Index in the vehicle's state vector of each T-S state.
    keep: Vec<usize>,
    inputs: Vec<String>,
    disturbances: Vec<String>,
    premises: Vec<Premise>,
    ranges: Vec<(f64, f64)>,
    dampers: Vec<SectorDamper>,
    /// The operating point, over the vehicle's states (all of them).
    x_star: Vec<f64>,
    u_star: Vec<f64>,
    /// Road inputs (height, rate) per corner, as disturbance columns; rates only where the
    /// tyre is damped.
    road_rate: bool,
    a: Affine,
    b: Affine,
    e: Affine,
    /// Linear outputs that do not depend on θ or u: y = c x̃ + f w.
    outputs: BTreeMap<String, OutputRow>,
    /// Each linear output's value at the operating point (y = y* + c x̃ + f w).
    output_base: BTreeMap<String, f64>,
}

/// M(θ) = M₀ + Σ θ_j M_j.
#[derive(Debug, Clone)]
struct Affine {
    m0: DMatrix<f64>,
    mj: Vec<DMatrix<f64>>,
}

impl Affine {
    fn at(&self, theta: &[f64]) -> DMatrix<f64> {
        let mut m = self.m0.clone();
        for (t, mj) in theta.iter().zip(&self.mj) {
            m += mj * *t;
        }
        m
    }
}

/// A, B, E of the frozen vehicle at one θ, and ẋ at the operating point.
struct Columns {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    e: DMatrix<f64>,
    f0: Vec<f64>,
}

/// Located at the model (callers add the table, e.g. `model`).
fn refuse(message: impl Into<String>) -> Error {
    Error::invalid("", message)
}

impl VehicleTs {
    /// The T-S model of `model` about the operating commands `command0` (one per command,
    /// in the model's command order: e.g. i₀ for an MR damper, 0 N for an actuator).
    /// Every premise starts with the sector [−1, 1]; set the real ones with
    /// [`VehicleTs::with_bounds`] (e.g. from `ts::validate::envelope_bounds`).
    ///
    /// Refused with a typed error: a damper without a sector form (e.g. `mr-spencer`,
    /// `bilinear`), tyre lift-off and McPherson corners (not linear once θ is frozen),
    /// external loads, and an operating point that is not an equilibrium.
    pub fn new(model: &VehicleModel, command0: &[f64]) -> Result<Self> {
        let ncmd = model.n_commands();
        if command0.len() != ncmd || command0.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "operating_command",
                format!(
                    "needs {ncmd} finite commands (one per command of the model), got {command0:?}"
                ),
            ));
        }
        if model.mcpherson().is_some() {
            return Err(refuse("a McPherson corner is not linear once the premises are frozen; T-S models are built for the rigid-body template"));
        }
        let loads = &model.loads;
        if loads.heave_force.is_some()
            || loads.pitch_moment.is_some()
            || loads.roll_moment.is_some()
        {
            return Err(refuse(
                "external loads are not a disturbance of the T-S model; remove [loads]",
            ));
        }
        let names = model.state_names().to_vec();
        if names.len() > MAX_STATES {
            return Err(refuse(format!(
                "{} states; T-S models of a vehicle are built for at most {MAX_STATES}",
                names.len()
            )));
        }
        let mut premises = Vec::new();
        let mut ranges = Vec::new();
        let mut dampers = Vec::new();
        let mut x_star = vec![0.0; names.len()];
        for (i, c) in model.vehicle.corners.iter().enumerate() {
            if c.tire.lift_off {
                return Err(refuse(format!(
                    "corner `{}`: tyre lift-off is not linear; set vehicle.corners.{}.tire.lift_off = false",
                    c.id, c.id
                )));
            }
            if c.actuator.is_some_and(|a| a.max_force.is_finite()) {
                return Err(refuse(format!(
                    "corner `{}`: actuator saturation is not linear; remove vehicle.corners.{}.actuator.max_force for the T-S model",
                    c.id, c.id
                )));
            }
            let Some(d) = &c.damper else { continue };
            let Some(sf) = d.sector_form() else {
                return Err(refuse(format!(
                    "corner `{}`: the `{}` damper has no sector form; allowed for T-S models: linear, mr-bouc-wen",
                    c.id,
                    d.model_name()
                )));
            };
            if d.state_names().len() > MAX_ELEMENT_STATES {
                return Err(refuse(format!(
                    "corner `{}`: a damper with {} internal states; allowed for T-S models: at most {MAX_ELEMENT_STATES}",
                    c.id,
                    d.state_names().len()
                )));
            }
            let states: Vec<usize> = d
                .state_names()
                .iter()
                .map(|s| {
                    let n = format!("{}.damper.{s}", c.id);
                    names.iter().position(|m| *m == n).ok_or_else(|| {
                        Error::invalid("model", format!("no state `{n}` in the vehicle"))
                    })
                })
                .collect::<Result<_>>()?;
            // The coil sits at the corner's operating command.
            if let (Some(k), Some(ci)) = (d.coil_state(), model.command_index()[i]) {
                x_star[states[k]] = command0[ci];
            }
            let pn = sf.premise_names();
            for (j, p) in pn.iter().enumerate() {
                premises.push(Premise {
                    name: format!("{}.{p}", c.id),
                    min: -1.0,
                    max: 1.0,
                });
                ranges.push(sf.premise_range(j));
            }
            if !pn.is_empty() {
                dampers.push(SectorDamper {
                    corner: i,
                    states,
                    premise0: premises.len() - pn.len(),
                    n: pn.len(),
                    element: d.clone(),
                });
            }
        }
        let road_rate = model.vehicle.corners.iter().any(|c| c.tire.damping != 0.0);
        let mut disturbances: Vec<String> = model
            .vehicle
            .corners
            .iter()
            .map(|c| format!("{}.road", c.id))
            .collect();
        if road_rate {
            disturbances.extend(
                model
                    .vehicle
                    .corners
                    .iter()
                    .map(|c| format!("{}.road_rate", c.id)),
            );
        }
        let mut ts = Self {
            model: model.clone(),
            keep: (0..names.len()).collect(),
            states: names,
            inputs: model.command_names().to_vec(),
            disturbances,
            premises,
            ranges,
            dampers,
            x_star,
            u_star: command0.to_vec(),
            road_rate,
            a: Affine {
                m0: DMatrix::zeros(0, 0),
                mj: Vec::new(),
            },
            b: Affine {
                m0: DMatrix::zeros(0, 0),
                mj: Vec::new(),
            },
            e: Affine {
                m0: DMatrix::zeros(0, 0),
                mj: Vec::new(),
            },
            outputs: BTreeMap::new(),
            output_base: BTreeMap::new(),
        };
        ts.read_matrices()?;
        Ok(ts)
    }

    /// The same model with the premise sectors `bounds` (in premise order).
    pub fn with_bounds(mut self, bounds: &[(f64, f64)]) -> Result<Self> {
        if bounds.len() != self.premises.len() {
            return Err(Error::invalid(
                "bounds",
                format!(
                    "needs {} sectors, got {}",
                    self.premises.len(),
                    bounds.len()
                ),
            ));
        }
        for (p, (lo, hi)) in self.premises.iter_mut().zip(bounds) {
            p.min = *lo;
            p.max = *hi;
        }
        Ok(self)
    }

    /// The operating point (x*, u*) the T-S coordinates are measured from, over the
    /// vehicle's states (all of them, also those [`VehicleTs::without_coil_lag`] drops)
    /// and commands.
    pub fn operating_point(&self) -> (&[f64], &[f64]) {
        (&self.x_star, &self.u_star)
    }

    /// The operating point over the T-S states (x* without the dropped states).
    pub fn state_operating_point(&self) -> Vec<f64> {
        self.keep.iter().map(|&k| self.x_star[k]).collect()
    }

    /// Index in the vehicle's state vector of each T-S state.
    pub fn state_indices(&self) -> &[usize] {
        &self.keep
    }

    /// The vehicle state at the T-S state x̃: x* + x̃ on the kept states, the dropped
    /// (coil) states at their operating values, which no premise depends on.
    pub fn vehicle_state(&self, x: &[f64]) -> Vec<f64> {
        let mut full = vec![0.0; self.x_star.len()];
        self.vehicle_state_into(x, &mut full);
        full
    }

    /// The vehicle's channels that are linear outputs of the T-S model (linear in the
    /// state and the road, independent of θ and the commands): name, row (of ỹ = y − y*)
    /// and y*, the channel's value at the operating point.
    pub fn linear_outputs(&self) -> impl Iterator<Item = (&str, &OutputRow, f64)> {
        self.outputs.iter().map(|(k, v)| {
            let base = self.output_base.get(k).copied().unwrap_or(0.0);
            (k.as_str(), v, base)
        })
    }

    /// Source study 000's simplified T-S model (Félix-Herrán et al., §1.5): no coil lag,
    /// the commanded current acts at once. Each coil state i of a commanded damper is
    /// replaced by its command, i = u (so i − i₀ = ũ): with the coil rows dropped,
    /// ẋ_k = A_kk x̃_k + (B_k + A_kc) ũ + E_k w, exactly the model's equations with the
    /// coil settled. Not exact against the vehicle (its coil lags), so `ts validate`
    /// reports it as its own case. The premises must not depend on the coil states
    /// (those of `mr-bouc-wen` do not: ρ and ε are functions of Δ, Δ̇ and z).
    pub fn without_coil_lag(&self) -> Result<Self> {
        if self.keep.len() != self.model.state_names().len() {
            return Err(refuse("the coil lag is already removed"));
        }
        let nx = self.states.len();
        let mut coil: Vec<(usize, usize)> = Vec::new();
        for (i, c) in self.model.vehicle.corners.iter().enumerate() {
            let Some(d) = &c.damper else { continue };
            let (Some(k), Some(ci)) = (d.coil_state(), self.model.command_index()[i]) else {
                continue;
            };
            let name = format!("{}.damper.{}", c.id, d.state_names()[k]);
            let s = self.states.iter().position(|m| *m == name).ok_or_else(|| {
                Error::invalid("model", format!("no state `{name}` in the vehicle"))
            })?;
            coil.push((s, ci));
        }
        if coil.is_empty() {
            return Err(refuse(
                "no commanded damper has a coil state, so there is no coil lag to remove",
            ));
        }
        // The premises must not see the coil: perturb only the coil states.
        let probe: Vec<f64> = self
            .x_star
            .iter()
            .enumerate()
            .map(|(k, v)| v + 0.01 * (1.0 + (k % 3) as f64))
            .collect();
        let mut moved = probe.clone();
        for &(s, _) in &coil {
            moved[s] += 1.0;
        }
        if self.premises_at(&probe) != self.premises_at(&moved) {
            return Err(refuse(
                "a premise depends on a coil state, so the coil lag cannot be removed",
            ));
        }
        let keep: Vec<usize> = (0..nx)
            .filter(|k| !coil.iter().any(|c| c.0 == *k))
            .collect();
        let reduce_a = |a: &DMatrix<f64>| a.select_rows(&keep).select_columns(&keep);
        let reduce_b = |a: &DMatrix<f64>, b: &DMatrix<f64>| {
            let ak = a.select_rows(&keep);
            let mut br = b.select_rows(&keep);
            for &(s, u) in &coil {
                let col = ak.column(s).into_owned();
                let mut target = br.column_mut(u);
                target += col;
            }
            br
        };
        let a = Affine {
            m0: reduce_a(&self.a.m0),
            mj: self.a.mj.iter().map(reduce_a).collect(),
        };
        let b = Affine {
            m0: reduce_b(&self.a.m0, &self.b.m0),
            mj: self
                .a
                .mj
                .iter()
                .zip(&self.b.mj)
                .map(|(aj, bj)| reduce_b(aj, bj))
                .collect(),
        };
        let e = Affine {
            m0: self.e.m0.select_rows(&keep),
            mj: self.e.mj.iter().map(|m| m.select_rows(&keep)).collect(),
        };
        // Outputs that read a coil state are not outputs of the reduced model.
        let outputs = self
            .outputs
            .iter()
            .filter(|(_, r)| coil.iter().all(|&(s, _)| r.x[s] == 0.0 && r.dx[s] == 0.0))
            .map(|(n, r)| {
                let mut row = OutputRow::zeros(keep.len(), r.w.len());
                row.x = keep.iter().map(|&k| r.x[k]).collect();
                row.dx = keep.iter().map(|&k| r.dx[k]).collect();
                row.w = r.w.clone();
                (n.clone(), row)
            })
            .collect();
        Ok(Self {
            states: keep.iter().map(|&k| self.states[k].clone()).collect(),
            keep,
            a,
            b,
            e,
            outputs,
            ..self.clone()
        })
    }

    /// The same T-S model on the road of `other` (the vehicle's road drives a `TsPlant`;
    /// the matrices do not depend on it).
    pub fn on_road_of(&self, other: &VehicleModel) -> Result<Self> {
        let model = VehicleModel::new(
            self.model.vehicle.clone(),
            other.road.clone(),
            self.model.loads.clone(),
        )?;
        Ok(Self {
            model,
            ..self.clone()
        })
    }

    /// The nonlinear vehicle this model was derived from.
    pub fn vehicle(&self) -> &VehicleModel {
        &self.model
    }

    /// The vehicle with every sector damper frozen at `theta`.
    fn frozen(&self, theta: &[f64]) -> Result<VehicleModel> {
        let mut v: Vehicle = self.model.vehicle.clone();
        for d in &self.dampers {
            let c = &mut v.corners[d.corner];
            let command0 = self.model.command_index()[d.corner].map_or(0.0, |k| self.u_star[k]);
            if let Some(sf) = d.element.sector_form() {
                c.damper = Some(sf.frozen(&theta[d.premise0..d.premise0 + d.n], command0));
            }
        }
        VehicleModel::new(v, self.model.road.clone(), self.model.loads.clone())
    }

    /// ẋ of the frozen vehicle at (x* + x̃, u* + ũ) with road inputs `w` (heights, then
    /// rates when the tyres are damped).
    fn rhs_frozen(fm: &VehicleModel, x: &[f64], u: &[f64], w: &[(f64, f64)]) -> Vec<f64> {
        let mut dx = vec![0.0; x.len()];
        fm.rhs_explicit(x, u, w, [0.0; 3], &mut dx);
        dx
    }

    /// Reads A, B, E as affine functions of θ, and the linear outputs.
    fn read_matrices(&mut self) -> Result<()> {
        let (nx, nu, nc) = (
            self.states.len(),
            self.inputs.len(),
            self.model.vehicle.corners.len(),
        );
        let nw = self.disturbances.len();
        let zero_road = vec![(0.0, 0.0); nc];
        let read = |theta: &[f64]| -> Result<Columns> {
            let fm = self.frozen(theta)?;
            let f0 = Self::rhs_frozen(&fm, &self.x_star, &self.u_star, &zero_road);
            let mut a = DMatrix::zeros(nx, nx);
            for k in 0..nx {
                let mut x = self.x_star.clone();
                x[k] += 1.0;
                let f = Self::rhs_frozen(&fm, &x, &self.u_star, &zero_road);
                for r in 0..nx {
                    a[(r, k)] = f[r] - f0[r];
                }
            }
            let mut b = DMatrix::zeros(nx, nu);
            for k in 0..nu {
                let mut u = self.u_star.clone();
                u[k] += 1.0;
                let f = Self::rhs_frozen(&fm, &self.x_star, &u, &zero_road);
                for r in 0..nx {
                    b[(r, k)] = f[r] - f0[r];
                }
            }
            let mut e = DMatrix::zeros(nx, nw);
            for k in 0..nw {
                let mut w = zero_road.clone();
                if k < nc {
                    w[k].0 = 1.0;
                } else {
                    w[k - nc].1 = 1.0;
                }
                let f = Self::rhs_frozen(&fm, &self.x_star, &self.u_star, &w);
                for r in 0..nx {
                    e[(r, k)] = f[r] - f0[r];
                }
            }
            Ok(Columns { a, b, e, f0 })
        };
        let np = self.premises.len();
        let Columns {
            a: a0,
            b: b0,
            e: e0,
            f0,
        } = read(&vec![0.0; np])?;
        if let Some(r) = f0.iter().position(|v| v.abs() > 1e-9) {
            return Err(Error::invalid(
                "operating_command",
                format!(
                    "the operating point is not an equilibrium: d/dt {} = {} (an actuator's operating force must be 0)",
                    self.states[r], f0[r]
                ),
            ));
        }
        let (mut aj, mut bj, mut ej) = (Vec::new(), Vec::new(), Vec::new());
        for j in 0..np {
            let mut th = vec![0.0; np];
            th[j] = 1.0;
            let c = read(&th)?;
            aj.push(c.a - &a0);
            bj.push(c.b - &b0);
            ej.push(c.e - &e0);
        }
        self.a = Affine { m0: a0, mj: aj };
        self.b = Affine { m0: b0, mj: bj };
        self.e = Affine { m0: e0, mj: ej };
        self.read_outputs(&zero_road)
    }

    /// Channels of the vehicle that are linear in x̃ and w, independent of θ and u (e.g.
    /// `<c>.travel`, `<c>.tire_force`), as output rows.
    fn read_outputs(&mut self, zero_road: &[(f64, f64)]) -> Result<()> {
        let np = self.premises.len();
        let (nx, nu, nc) = (self.states.len(), self.inputs.len(), zero_road.len());
        let nw = self.disturbances.len();
        let channels: Vec<String> = self
            .model
            .channels()
            .iter()
            .map(|c| c.name.clone())
            .collect();
        let ny = channels.len();
        let y_at = |fm: &VehicleModel, x: &[f64], u: &[f64], w: &[(f64, f64)]| {
            let mut y = vec![0.0; ny];
            fm.outputs_explicit(x, u, w, [0.0; 3], &mut y);
            y
        };
        // Rows at θ = 0 and at each unit θ_j; a channel qualifies if they all agree and it
        // does not move with u.
        let mut rows: Vec<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> = Vec::new();
        for j in 0..=np {
            let mut th = vec![0.0; np];
            if j > 0 {
                th[j - 1] = 1.0;
            }
            let fm = self.frozen(&th)?;
            let y0 = y_at(&fm, &self.x_star, &self.u_star, zero_road);
            let mut c = DMatrix::zeros(ny, nx);
            for k in 0..nx {
                let mut x = self.x_star.clone();
                x[k] += 1.0;
                let y = y_at(&fm, &x, &self.u_star, zero_road);
                for r in 0..ny {
                    c[(r, k)] = y[r] - y0[r];
                }
            }
            let mut d = DMatrix::zeros(ny, nu);
            for k in 0..nu {
                let mut u = self.u_star.clone();
                u[k] += 1.0;
                let y = y_at(&fm, &self.x_star, &u, zero_road);
                for r in 0..ny {
                    d[(r, k)] = y[r] - y0[r];
                }
            }
            let mut f = DMatrix::zeros(ny, nw);
            for k in 0..nw {
                let mut w = zero_road.to_vec();
                if k < nc {
                    w[k].0 = 1.0;
                } else {
                    w[k - nc].1 = 1.0;
                }
                let y = y_at(&fm, &self.x_star, &self.u_star, &w);
                for r in 0..ny {
                    f[(r, k)] = y[r] - y0[r];
                }
            }
            rows.push((c, d, f));
        }
        let (c0, d0, f0) = &rows[0];
        // One combined perturbation as well: a channel bilinear in two states (e.g. an
        // actuator's power F·Δ̇) has zero unit-perturbation rows but is not linear.
        let weights: Vec<f64> = (0..nx).map(|k| 0.5 + 0.25 * (k % 3) as f64).collect();
        let fm0 = self.frozen(&vec![0.0; np])?;
        let y_base = y_at(&fm0, &self.x_star, &self.u_star, zero_road);
        let x_comb: Vec<f64> = self
            .x_star
            .iter()
            .zip(&weights)
            .map(|(x, w)| x + w)
            .collect();
        let y_comb = y_at(&fm0, &x_comb, &self.u_star, zero_road);
        for (r, name) in channels.iter().enumerate() {
            let predicted: f64 = y_base[r] + (0..nx).map(|k| c0[(r, k)] * weights[k]).sum::<f64>();
            if (y_comb[r] - predicted).abs() > 1e-9 * y_comb[r].abs().max(predicted.abs()).max(1.0)
            {
                continue;
            }
            let scale = c0.row(r).amax().max(f0.row(r).amax()).max(1.0);
            let same = rows.iter().skip(1).all(|(c, _, f)| {
                (c.row(r) - c0.row(r)).amax() <= 1e-12 * scale
                    && (f.row(r) - f0.row(r)).amax() <= 1e-12 * scale
            });
            if same && d0.row(r).amax() <= 1e-12 * scale {
                let mut row = OutputRow::zeros(nx, nw);
                row.x = c0.row(r).iter().copied().collect();
                row.w = f0.row(r).iter().copied().collect();
                self.outputs.insert(name.clone(), row);
                self.output_base.insert(name.clone(), y_base[r]);
            }
        }
        Ok(())
    }

    /// Premise values at the vehicle state x (absolute, the simulator's).
    pub fn premises_at(&self, x: &[f64]) -> Vec<f64> {
        let mut theta = vec![0.0; self.premises.len()];
        self.premises_into(x, &mut theta);
        theta
    }

    /// θ at the vehicle state `x` (all the vehicle's states) into `theta`, allocating
    /// nothing: the form the T-S plant calls at every right-hand-side evaluation.
    pub fn premises_into(&self, x: &[f64], theta: &mut [f64]) {
        // The premises read each damper's travel and rate, and its own states: the
        // travel alone (`VehicleModel::travel_at`, the same bits as `evaluate`), not the
        // whole model, except on a corner that has no such shortcut.
        let mut ev: Option<Eval> = None;
        for d in &self.dampers {
            let (travel, travel_vel) = match self.model.travel_at(d.corner, x) {
                Some(t) => t,
                None => {
                    let ce = &ev.get_or_insert_with(|| self.evaluated(x)).corner[d.corner];
                    (ce.travel, ce.travel_vel)
                }
            };
            let input = ElementInput {
                travel,
                travel_vel,
                command: 0.0,
            };
            let mut s = [0.0; MAX_ELEMENT_STATES];
            for (v, &k) in s.iter_mut().zip(&d.states) {
                *v = x[k];
            }
            if let Some(sf) = d.element.sector_form() {
                sf.premise_values_into(
                    &input,
                    &s[..d.states.len()],
                    &mut theta[d.premise0..d.premise0 + d.n],
                );
            }
        }
    }

    /// The whole vehicle evaluated at state `x` with no command, road or load.
    fn evaluated(&self, x: &[f64]) -> Eval {
        let mut ev = Eval::default();
        let nc = self.model.vehicle.corners.len();
        // One command at most per corner (`VehicleModel`).
        let u = [0.0; crate::vehicle::model::MAX_CORNERS];
        let road = [(0.0, 0.0); crate::vehicle::model::MAX_CORNERS];
        self.model.evaluate(
            x,
            &u[..self.inputs.len()],
            &road[..nc],
            [0.0; 3],
            &mut ev,
            None,
        );
        ev
    }

    /// The vehicle state at the T-S state x̃ into `full` (as [`VehicleTs::vehicle_state`],
    /// allocating nothing).
    pub fn vehicle_state_into(&self, x: &[f64], full: &mut [f64]) {
        full.copy_from_slice(&self.x_star);
        for (&k, v) in self.keep.iter().zip(x) {
            full[k] += v;
        }
    }

    /// Whether tyre damping makes the road rate a disturbance (then the disturbances are
    /// the heights, then the rates, per corner).
    pub fn has_road_rate(&self) -> bool {
        self.road_rate
    }
}

impl TsModel for VehicleTs {
    fn states(&self) -> Vec<String> {
        self.states.clone()
    }
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }
    fn disturbances(&self) -> Vec<String> {
        self.disturbances.clone()
    }
    fn premises(&self) -> Vec<Premise> {
        self.premises.clone()
    }
    /// θ at the T-S state x̃ (offset from x*).
    fn premise_values(&self, x: &[f64], _u: &[f64]) -> Vec<f64> {
        self.premises_at(&self.vehicle_state(x))
    }
    /// As `premise_values`, with the vehicle state on the stack (at most [`MAX_STATES`]).
    fn premise_values_into(&self, x: &[f64], _u: &[f64], theta: &mut [f64]) {
        let mut full = [0.0; MAX_STATES];
        let full = &mut full[..self.x_star.len()];
        self.vehicle_state_into(x, full);
        self.premises_into(full, theta);
    }
    fn matrices(&self, theta: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        (self.a.at(theta), self.b.at(theta), self.e.at(theta))
    }
    fn premise_range(&self, j: usize) -> (f64, f64) {
        self.ranges
            .get(j)
            .copied()
            .unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
    }
    /// States by name; `<q>_acc` as the derivative of the state `<q>_vel` (e.g.
    /// `body.heave_acc`); and every channel of the vehicle that is linear in the state and
    /// the road, independent of θ and the commands (e.g. `<c>.travel`, `<c>.tire_force`).
    fn output(&self, name: &str) -> Option<OutputRow> {
        let (nx, nw) = (self.states.len(), self.disturbances.len());
        if let Some(k) = self.states.iter().position(|s| s == name) {
            let mut row = OutputRow::zeros(nx, nw);
            row.x[k] = 1.0;
            return Some(row);
        }
        if let Some(q) = name.strip_suffix("_acc") {
            if let Some(k) = self.states.iter().position(|s| *s == format!("{q}_vel")) {
                let mut row = OutputRow::zeros(nx, nw);
                row.dx[k] = 1.0;
                return Some(row);
            }
        }
        self.outputs.get(name).cloned()
    }
}
