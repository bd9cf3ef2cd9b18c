//! A small multilayer perceptron as a sampled controller, weights in JSON.

use super::{Controller, Measurement, Reads, Signature};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// One dense layer y = act(W x + b), W stored row by row (outputs × inputs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layer {
    pub weights: Vec<Vec<f64>>,
    pub bias: Vec<f64>,
    /// "tanh" or "linear".
    pub activation: String,
}

/// A network input: a channel (or the running integral of one), divided by `scale`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NnInput {
    pub channel: String,
    /// Divides the signal (its unit), so that inputs are O(1).
    pub scale: f64,
    /// Feed ∫ channel dt instead of the channel (integral action, as a PID's).
    #[serde(default)]
    pub integral: bool,
}

/// The weights file (`control.weights`, written by `ridelab train nn`): inputs, layers,
/// the output scale (N per unit of network output) and whether the output is centred.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MlpSpec {
    pub inputs: Vec<NnInput>,
    pub layers: Vec<Layer>,
    pub output_scale: f64,
    /// The force is output_scale · (MLP(x) − MLP(0)): no force at rest (x = 0: the car in
    /// static equilibrium with every integral at zero). Without it the biases give a
    /// constant force at rest (738 N for the weights trained before 2026-12-22), which
    /// lifts the car at t = 0 until the integral input cancels it. Default false, so that
    /// older weight files keep their meaning; `ridelab train nn` writes true.
    #[serde(default)]
    pub centred: bool,
}

impl MlpSpec {
    /// Checks shapes, activations and finiteness; `path` names the file in errors.
    pub fn validate(&self, path: &str) -> Result<()> {
        let mut n = self.inputs.len();
        if n == 0 || self.layers.is_empty() {
            return Err(Error::invalid(
                path,
                "needs at least one input and one layer",
            ));
        }
        for (k, inp) in self.inputs.iter().enumerate() {
            if !(inp.scale.is_finite() && inp.scale > 0.0) {
                return Err(Error::invalid(
                    format!("{path}: inputs[{k}].scale"),
                    "must be a finite number > 0",
                ));
            }
        }
        for (k, l) in self.layers.iter().enumerate() {
            let at = format!("{path}: layers[{k}]");
            if l.weights.len() != l.bias.len() || l.weights.iter().any(|r| r.len() != n) {
                return Err(Error::invalid(
                    at,
                    format!(
                        "weights must be {} x {n} with {} biases",
                        l.bias.len(),
                        l.bias.len()
                    ),
                ));
            }
            if l.weights
                .iter()
                .flatten()
                .chain(&l.bias)
                .any(|v| !v.is_finite())
            {
                return Err(Error::invalid(at, "non-finite weight"));
            }
            if l.activation != "tanh" && l.activation != "linear" {
                return Err(Error::invalid(
                    format!("{at}.activation"),
                    format!("unknown `{}`; allowed: tanh, linear", l.activation),
                ));
            }
            n = l.bias.len();
        }
        if n != 1 {
            return Err(Error::invalid(
                path,
                format!("the last layer must have 1 output (the force), has {n}"),
            ));
        }
        if !(self.output_scale.is_finite() && self.output_scale > 0.0) {
            return Err(Error::invalid(
                format!("{path}: output_scale"),
                "must be a finite number > 0",
            ));
        }
        Ok(())
    }

    /// The network output for normalised inputs (uses `a`, `b` as scratch).
    pub fn forward(&self, x: &[f64], a: &mut Vec<f64>, b: &mut Vec<f64>) -> f64 {
        a.clear();
        a.extend_from_slice(x);
        for l in &self.layers {
            b.clear();
            for (row, bias) in l.weights.iter().zip(&l.bias) {
                let s: f64 = row.iter().zip(a.iter()).map(|(w, v)| w * v).sum::<f64>() + bias;
                b.push(if l.activation == "tanh" { s.tanh() } else { s });
            }
            std::mem::swap(a, b);
        }
        a[0]
    }

    /// The network output at rest (all inputs 0) that a centred network subtracts; 0 for
    /// one that is not centred.
    pub fn rest_output(&self) -> f64 {
        if self.centred {
            let n = self.inputs.len();
            self.forward(&vec![0.0; n], &mut Vec::new(), &mut Vec::new())
        } else {
            0.0
        }
    }

    /// Every weight and bias in one vector (the training parameterisation).
    pub fn parameters(&self) -> Vec<f64> {
        self.layers
            .iter()
            .flat_map(|l| l.weights.iter().flatten().chain(&l.bias).copied())
            .collect()
    }

    /// The inverse of `parameters`.
    pub fn set_parameters(&mut self, p: &[f64]) {
        let mut k = 0;
        for l in &mut self.layers {
            for v in l.weights.iter_mut().flatten().chain(l.bias.iter_mut()) {
                *v = p[k];
                k += 1;
            }
        }
    }
}

/// u = output_scale · (MLP(inputs) − MLP(0) if centred), clamped to ±max_force, the same
/// on every actuator.
#[derive(Debug, Clone)]
pub struct NnController {
    pub sample_time: f64,
    pub spec: MlpSpec,
    pub max_force: f64,
    /// MLP(0) of a centred network, else 0.
    rest: f64,
    index: Vec<usize>,
    integrals: Vec<f64>,
    x: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl NnController {
    pub fn new(sample_time: f64, spec: MlpSpec, max_force: f64) -> Self {
        let n = spec.inputs.len();
        Self {
            sample_time,
            rest: spec.rest_output(),
            spec,
            max_force,
            index: Vec::new(),
            integrals: vec![0.0; n],
            x: vec![0.0; n],
            a: Vec::new(),
            b: Vec::new(),
        }
    }
}

impl Controller for NnController {
    fn name(&self) -> &str {
        "nn"
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time)
    }
    fn reads(&self) -> Option<Reads> {
        Some(Reads::new(self.index.clone(), Vec::new()))
    }
    fn bind(&mut self, sig: &Signature) -> Result<()> {
        sig.require_commands("nn", "an actuator (vehicle.corners.<id>.actuator)")?;
        let channels = sig.channels;
        self.index = self
            .spec
            .inputs
            .iter()
            .map(|i| {
                channels
                    .iter()
                    .position(|c| c.name == i.channel)
                    .ok_or_else(|| {
                        Error::invalid(
                            "control.weights",
                            format!(
                                "the network reads channel `{}`, which this vehicle does not have",
                                i.channel
                            ),
                        )
                    })
            })
            .collect::<Result<_>>()?;
        self.integrals.iter_mut().for_each(|v| *v = 0.0);
        // `spec` is public: take MLP(0) of the network as it is at the start of the run.
        self.rest = self.spec.rest_output();
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        for (k, inp) in self.spec.inputs.iter().enumerate() {
            let y = m.channels[self.index[k]];
            self.x[k] = if inp.integral { self.integrals[k] } else { y } / inp.scale;
            if inp.integral {
                self.integrals[k] += self.sample_time * y;
            }
        }
        let out = self.spec.forward(&self.x, &mut self.a, &mut self.b) - self.rest;
        let u = (self.spec.output_scale * out).clamp(-self.max_force, self.max_force);
        commands.iter_mut().for_each(|c| *c = u);
        Ok(())
    }
}
