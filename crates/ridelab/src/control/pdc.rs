//! The PDC state-feedback law of a T-S model, u = Σ_j h_j(θ) K_j x (Tanaka & Wang 2001,
//! §2.3), as a sampled controller on the true state, with optional clipping of each command
//! to its range (the MR damper's current range). It counts how often the law left the
//! range (clipped or not).

use super::signature::gather;
use super::{Controller, Measurement, Reads, Signature};
use crate::error::{Error, Result};
use crate::fuzzy::takagi_sugeno::{TsModel, TsSystem};
use crate::fuzzy::ts_blend::VertexBlend;
use nalgebra::DMatrix;

pub struct PdcController<M: TsModel + Send> {
    name: String,
    model: M,
    ts: TsSystem,
    /// Σ h_j K_j over the gains K_j (`fuzzy::ts_blend`).
    blend: VertexBlend,
    sample_time: f64,
    /// Per-command [lo, hi] the commands are counted against, or `None`.
    range: Option<Vec<(f64, f64)>>,
    /// Clamp the commands to `range` (the semi-active damper), or only count.
    clip: bool,
    samples: usize,
    clipped: usize,
    /// The plant's index of each T-S state and input, by name.
    state_index: Vec<usize>,
    command_index: Vec<usize>,
    x: Vec<f64>,
    /// Buffers of θ and u for `update` (sized at `bind`).
    theta: Vec<f64>,
    u: Vec<f64>,
    /// The operating point (x*, u*) of a T-S model written about one (`ts::VehicleTs`):
    /// the law acts on x − x* and adds u*; `None` for a model written about the origin.
    operating_point: Option<(Vec<f64>, Vec<f64>)>,
}

impl<M: TsModel + Send> PdcController<M> {
    /// `gains` in rule order (as `lmi::synthesize` returns them).
    pub fn new(
        name: &str,
        model: M,
        ts: TsSystem,
        gains: Vec<DMatrix<f64>>,
        sample_time: f64,
        range: Option<Vec<(f64, f64)>>,
        clip: bool,
    ) -> Result<Self> {
        let (n, m) = (ts.states.len(), ts.inputs.len());
        if gains.len() != ts.rules.len() || gains.iter().any(|k| k.shape() != (m, n)) {
            return Err(Error::invalid(
                "gains",
                format!("need {} gains of {m}×{n}", ts.rules.len()),
            ));
        }
        crate::error::require_positive("sample_time", sample_time)?;
        if range.as_ref().is_some_and(|r| {
            r.len() != m
                || r.iter()
                    .any(|(lo, hi)| lo.is_nan() || hi.is_nan() || lo > hi)
        }) {
            return Err(Error::invalid(
                "range",
                format!("needs {m} intervals [lo, hi] with lo ≤ hi"),
            ));
        }
        let vertices: Vec<Vec<u8>> = ts.rules.iter().map(|r| r.vertex.clone()).collect();
        let blocks: Vec<Vec<&DMatrix<f64>>> = gains.iter().map(|k| vec![k]).collect();
        let blend = VertexBlend::new(&ts.premises, &vertices, &blocks);
        Ok(PdcController {
            name: name.to_string(),
            model,
            ts,
            blend,
            sample_time,
            range,
            clip,
            samples: 0,
            clipped: 0,
            state_index: Vec::new(),
            command_index: Vec::new(),
            x: Vec::new(),
            theta: Vec::new(),
            u: Vec::new(),
            operating_point: None,
        })
    }
    /// The same law about an operating point (x*, u*), in the T-S model's state and input
    /// order (e.g. `VehicleTs::operating_point`): the plant's absolute state x gives
    /// u = u* + clip(Σ h_j(θ(x − x*)) K_j (x − x*)), the range applying to the offset.
    pub fn with_operating_point(mut self, x_star: &[f64], u_star: &[f64]) -> Result<Self> {
        let (n, m) = (self.ts.states.len(), self.ts.inputs.len());
        if x_star.len() != n
            || u_star.len() != m
            || x_star.iter().chain(u_star).any(|v| !v.is_finite())
        {
            return Err(Error::invalid(
                "operating_point",
                format!("needs {n} finite states and {m} finite inputs"),
            ));
        }
        self.operating_point = Some((x_star.to_vec(), u_star.to_vec()));
        Ok(self)
    }

    /// u = Σ h_j K_j x, unclipped.
    pub fn law(&self, x: &[f64]) -> Vec<f64> {
        let mut theta = vec![0.0; self.ts.premises.len()];
        let mut u = vec![0.0; self.ts.inputs.len()];
        self.law_into(x, &mut theta, &mut u);
        u
    }

    /// u = Σ h_j K_j x into `u`, with θ(x) formed in `theta` (one per premise); allocates
    /// nothing where the model's `premise_values_into` does not. The gains are blended as
    /// a sparse multilinear polynomial in the grades (`fuzzy::ts_blend`).
    pub fn law_into(&self, x: &[f64], theta: &mut [f64], u: &mut [f64]) {
        self.model.premise_values_into(x, &[], theta);
        self.blend.apply(theta, &[x], u);
    }
    /// Fraction of samples at which some command of the law left its range (and was
    /// clamped, when clipping).
    pub fn clip_fraction(&self) -> f64 {
        self.clipped as f64 / self.samples.max(1) as f64
    }
}

impl<M: TsModel + Send> Controller for PdcController<M> {
    fn name(&self) -> &str {
        &self.name
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time)
    }
    fn reads(&self) -> Option<Reads> {
        Some(Reads::new(Vec::new(), self.state_index.clone()))
    }
    fn bind(&mut self, sig: &Signature) -> Result<()> {
        self.state_index = sig.states_named(&self.name, &self.ts.states)?;
        self.command_index = sig.commands_exactly(&self.name, &self.ts.inputs)?;
        self.x = vec![0.0; self.state_index.len()];
        self.theta = vec![0.0; self.ts.premises.len()];
        self.u = vec![0.0; self.ts.inputs.len()];
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        gather(m.state, &self.state_index, &mut self.x);
        if let Some((xs, _)) = &self.operating_point {
            for (x, s) in self.x.iter_mut().zip(xs) {
                *x -= s;
            }
        }
        // The buffers are taken out for the call and put back: no allocation per sample.
        let (mut theta, mut u) = (std::mem::take(&mut self.theta), std::mem::take(&mut self.u));
        self.law_into(&self.x, &mut theta, &mut u);
        let u0 = |k: usize| self.operating_point.as_ref().map_or(0.0, |(_, us)| us[k]);
        self.samples += 1;
        let mut hit = false;
        for (k, &v) in u.iter().enumerate() {
            commands[self.command_index[k]] = u0(k)
                + match &self.range {
                    Some(r) => {
                        let (lo, hi) = r[k];
                        hit |= v < lo || v > hi;
                        if self.clip {
                            v.clamp(lo, hi)
                        } else {
                            v
                        }
                    }
                    None => v,
                };
        }
        self.clipped += usize::from(hit);
        (self.theta, self.u) = (theta, u);
        Ok(())
    }
    fn report(&self) -> Vec<(String, f64)> {
        vec![("clip_fraction".into(), self.clip_fraction())]
    }
}
