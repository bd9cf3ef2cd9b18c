//! The PDC state-feedback law of a T-S model, u = Σ_j h_j(θ) K_j x (Tanaka & Wang 2001,
//! §2.3), as a sampled controller on the true state, with optional clipping of each command
//! to its range (the MR damper's current range). It counts how often the law left the
//! range (clipped or not).

use super::{Controller, Measurement};
use crate::error::{Error, Result};
use crate::fuzzy::takagi_sugeno::{TsModel, TsSystem};
use crate::sim::Channel;
use nalgebra::{DMatrix, DVector};

pub struct PdcController<M: TsModel + Send> {
    name: String,
    model: M,
    ts: TsSystem,
    gains: Vec<DMatrix<f64>>,
    sample_time: f64,
    /// Per-command [lo, hi] the commands are counted against, or `None`.
    range: Option<Vec<(f64, f64)>>,
    /// Clamp the commands to `range` (the semi-active damper), or only count.
    clip: bool,
    samples: usize,
    clipped: usize,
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
        Ok(PdcController {
            name: name.to_string(),
            model,
            ts,
            gains,
            sample_time,
            range,
            clip,
            samples: 0,
            clipped: 0,
        })
    }
    /// u = Σ h_j K_j x, unclipped.
    pub fn law(&self, x: &[f64]) -> Vec<f64> {
        let theta = self.model.premise_values(x, &[]);
        let (h, _) = self.ts.memberships(&theta);
        let xv = DVector::from_column_slice(x);
        let mut u = DVector::zeros(self.ts.inputs.len());
        for (hj, k) in h.iter().zip(&self.gains) {
            if *hj != 0.0 {
                u += k * &xv * *hj;
            }
        }
        u.iter().copied().collect()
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
    fn bind(&mut self, _channels: &[Channel], n_commands: usize) -> Result<()> {
        if n_commands != self.ts.inputs.len() {
            return Err(Error::invalid(
                "control",
                format!(
                    "the PDC law has {} inputs, the plant {n_commands} commands",
                    self.ts.inputs.len()
                ),
            ));
        }
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        let u = self.law(m.state);
        self.samples += 1;
        let mut hit = false;
        for (k, (c, v)) in commands.iter_mut().zip(u).enumerate() {
            *c = match &self.range {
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
        Ok(())
    }
    fn report(&self) -> Vec<(String, f64)> {
        vec![("clip_fraction".into(), self.clip_fraction())]
    }
}
