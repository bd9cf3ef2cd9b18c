//! Sampled PID with a filtered derivative and anti-windup, for actuator corners.

use super::{Controller, Measurement, Reads, Signature};
use crate::error::{Error, Result};

/// u = K_p e + K_i ∫e dt + K_d ė_f on e = r − y (y a measured channel, r the set point;
/// source study 002 regulates the body displacement to r = 0), the same u on every
/// actuator command. The derivative is filtered, D(s) = K_d s / (1 + s/N) (N in rad/s),
/// discretised by backward Euler: d_k = (d_{k−1} + K_d N (e_k − e_{k−1})) / (1 + N T_s).
/// The output is clamped to ±u_max and the integrator uses conditional integration
/// (anti-windup: it does not integrate while the output is saturated and the error would
/// drive it further into saturation). Integration by forward Euler, I_{k+1} = I_k + T_s e_k.
#[derive(Debug, Clone)]
pub struct Pid {
    pub sample_time: f64,
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    /// Derivative filter bandwidth N (rad/s); ∞ for an unfiltered difference.
    pub n_filter: f64,
    pub u_max: f64,
    pub setpoint: f64,
    pub measured: String,
    pub anti_windup: bool,
    index: usize,
    integral: f64,
    d: f64,
    e_prev: Option<f64>,
}

impl Pid {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        sample_time: f64,
        kp: f64,
        ki: f64,
        kd: f64,
        n_filter: f64,
        u_max: f64,
        setpoint: f64,
        measured: String,
        anti_windup: bool,
    ) -> Self {
        Self {
            sample_time,
            kp,
            ki,
            kd,
            n_filter,
            u_max,
            setpoint,
            measured,
            anti_windup,
            index: 0,
            integral: 0.0,
            d: 0.0,
            e_prev: None,
        }
    }
}

impl Controller for Pid {
    fn name(&self) -> &str {
        "pid"
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time)
    }
    fn reads(&self) -> Option<Reads> {
        Some(Reads::new(vec![self.index], Vec::new()))
    }
    fn bind(&mut self, sig: &Signature) -> Result<()> {
        sig.require_commands("pid", "an actuator (vehicle.corners.<id>.actuator)")?;
        self.index = sig
            .channels
            .iter()
            .position(|c| c.name == self.measured)
            .ok_or_else(|| {
                Error::invalid(
                    "control.measured",
                    format!(
                        "unknown channel `{}` (see channels.json of a run for the names)",
                        self.measured
                    ),
                )
            })?;
        self.integral = 0.0;
        self.d = 0.0;
        self.e_prev = None;
        Ok(())
    }
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()> {
        let e = self.setpoint - m.channels[self.index];
        let ts = self.sample_time;
        let de = e - self.e_prev.unwrap_or(e);
        self.d = if self.n_filter.is_finite() {
            (self.d + self.kd * self.n_filter * de) / (1.0 + self.n_filter * ts)
        } else {
            self.kd * de / ts
        };
        self.e_prev = Some(e);
        let u_raw = self.kp * e + self.ki * self.integral + self.d;
        let u = u_raw.clamp(-self.u_max, self.u_max);
        let saturated = u != u_raw;
        if !(self.anti_windup && saturated && u_raw.signum() == e.signum()) {
            self.integral += ts * e;
        }
        commands.iter_mut().for_each(|c| *c = u);
        Ok(())
    }
}
