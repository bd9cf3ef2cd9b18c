//! Damper characterisation: force loops under a prescribed sinusoidal stroke.

use crate::control::Passive;
use crate::element::{DamperElement, ElementInput};
use crate::error::{require_positive, Error, Result};
use crate::number::format as fmt;
use crate::sim::{Channel, Method, Plant, RunSettings, Runner, SolverStats};
use std::f64::consts::PI;

/// Sinusoidal displacement x(t) = X sin(2π f t) (m), run for `cycles` cycles and sampled
/// at `sample_rate` Hz (source study 001: 5 Hz, 10 mm; Spencer 1997: 2.5 Hz, 1.5 cm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineTest {
    pub frequency: f64,
    pub amplitude: f64,
    pub cycles: f64,
    pub sample_rate: f64,
}

/// One command level's loop, every sample, and its last-cycle summary.
#[derive(Debug, Clone)]
pub struct Loop {
    pub command: f64,
    pub t: Vec<f64>,
    pub displacement: Vec<f64>,
    pub velocity: Vec<f64>,
    /// Force as in the model's source equation (N).
    pub force: Vec<f64>,
    /// max |f| over the last full cycle (N).
    pub peak_force: f64,
    /// ∮ f dx over the last full cycle: energy dissipated per cycle (J).
    pub loop_area: f64,
    /// Equivalent viscous coefficient E / (π ω X²) (N·s/m): the linear damper that
    /// dissipates the same energy per cycle.
    pub equivalent_damping: f64,
    pub stats: SolverStats,
}

/// The damper alone, its stroke prescribed: states are the element's states.
struct StrokePlant<'a> {
    damper: &'a dyn DamperElement,
    test: SineTest,
    command: f64,
    names: Vec<String>,
    channels: Vec<Channel>,
    x0: Vec<f64>,
}

impl StrokePlant<'_> {
    fn input(&self, t: f64) -> ElementInput {
        let w = 2.0 * PI * self.test.frequency;
        ElementInput {
            travel: self.test.amplitude * (w * t).sin(),
            travel_vel: self.test.amplitude * w * (w * t).cos(),
            command: self.command,
        }
    }
}

impl Plant for StrokePlant<'_> {
    fn state_names(&self) -> &[String] {
        &self.names
    }
    fn command_names(&self) -> &[String] {
        &[]
    }
    fn initial_state(&self) -> Vec<f64> {
        self.x0.clone()
    }
    fn rhs(&self, t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
        self.damper.state_rates(&self.input(t), x, dx);
    }
    fn channels(&self) -> &[Channel] {
        &self.channels
    }
    fn outputs(&self, t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        let i = self.input(t);
        y[0] = i.travel;
        y[1] = i.travel_vel;
        y[2] = self.damper.source_force(&i, x);
    }
    fn breakpoints(&self, _t0: f64, _t1: f64) -> Vec<f64> {
        Vec::new()
    }
}

impl SineTest {
    /// Checks the test before anything is built from it (the default `max_step` is
    /// 1/(50 f)): every value positive, and sizes a test can resolve and finish.
    pub fn check(&self, commands: &[f64]) -> Result<()> {
        let test = self;
        require_positive("test.frequency", test.frequency)?;
        require_positive("test.amplitude", test.amplitude)?;
        require_positive("test.cycles", test.cycles)?;
        require_positive("test.sample_rate", test.sample_rate)?;
        // Sizes a test can resolve and finish: the equivalent damping divides by A², so an
        // amplitude of 1e-300 m wrote "inf"; and every sample is held in memory.
        if !(1e-9..=10.0).contains(&test.amplitude) {
            return Err(Error::invalid(
                "test.amplitude",
                format!("{} m; allowed: 1e-9 to 10 m", fmt(test.amplitude)),
            ));
        }
        // A stroke faster than 10 kHz resolves no damper physics (MR fluid responds in
        // milliseconds); the bound keeps `sample_rate >= 20 f` a number a user can give.
        if test.frequency > 1e4 {
            return Err(Error::invalid(
                "test.frequency",
                format!(
                    "{} Hz; allowed: above 0 and at most 1e4 Hz",
                    fmt(test.frequency)
                ),
            ));
        }
        let samples = test.cycles / test.frequency * test.sample_rate;
        if samples > 1e7 || test.cycles > 1e5 {
            // Named: the cycles when there are too many of them or the sampling is
            // ordinary (at most 1e4 per cycle), else the sample rate.
            let key = if test.cycles > 1e5 || test.sample_rate / test.frequency <= 1e4 {
                "test.cycles"
            } else {
                "test.sample_rate"
            };
            return Err(Error::invalid(
            key,
            format!(
                "test.cycles = {} at test.frequency = {} Hz sampled at test.sample_rate = {} Hz is about {} samples per command level; allowed: at most 1e7 samples and 1e5 cycles",
                fmt(test.cycles),
                fmt(test.frequency),
                fmt(test.sample_rate),
                crate::number::format_approx(samples)
            ),
        ));
        }
        if test.cycles < 1.0 {
            return Err(Error::invalid(
                "test.cycles",
                format!(
                    "must be at least 1 (the summary is of the last full cycle), got {}",
                    test.cycles
                ),
            ));
        }
        if test.sample_rate < 20.0 * test.frequency {
            return Err(Error::invalid(
                "test.sample_rate",
                format!(
                    "must be at least 20 samples per cycle of test.frequency ({} Hz), got {}",
                    fmt(20.0 * test.frequency),
                    fmt(test.sample_rate)
                ),
            ));
        }
        if commands.is_empty() {
            return Err(Error::invalid(
                "test.commands",
                "needs at least one command level",
            ));
        }
        Ok(())
    }
}

/// Runs the test at each command level from rest (zero internal states, the coil state
/// at the commanded level, per OUTPUTS.md) and returns every sample.
pub fn characterize(
    damper: &dyn DamperElement,
    test: &SineTest,
    commands: &[f64],
    method: Method,
) -> Result<Vec<Loop>> {
    test.check(commands)?;
    let n = damper.n_states();
    let range = damper.command_range();
    let mut out = Vec::new();
    for (k, &c) in commands.iter().enumerate() {
        if !c.is_finite() {
            return Err(Error::invalid(
                format!("test.commands[{k}]"),
                "must be a finite number",
            ));
        }
        match range {
            Some((lo, hi)) if c < lo || c > hi => {
                return Err(Error::invalid(
                    format!("test.commands[{k}]"),
                    format!("{c} is outside the damper's command range [{lo}, {hi}]"),
                ))
            }
            None if c != 0.0 => {
                return Err(Error::invalid(
                    format!("test.commands[{k}]"),
                    format!("this damper takes no command; allowed: 0, got {c}"),
                ))
            }
            _ => {}
        }
        let plant = StrokePlant {
            damper,
            test: *test,
            command: c,
            names: damper.state_names().into_iter().take(n).collect(),
            channels: vec![
                Channel::new("displacement", "m", "prescribed stroke"),
                Channel::new("velocity", "m/s", "prescribed stroke rate"),
                Channel::new("force", "N", "damper force as in the source equation"),
            ],
            x0: damper.initial_states_at(c),
        };
        let settings = RunSettings {
            duration: test.cycles / test.frequency,
            output_rate: test.sample_rate,
            method,
        };
        let rec = Runner::run(&plant, &mut Passive, &settings).map_err(|e| match e {
            Error::Diverged { t, state, value } => Error::Diverged {
                t,
                state: format!("{state} (command {c})"),
                value,
            },
            other => other,
        })?;
        let (x, v, f) = (
            rec.data[0].clone(),
            rec.data[1].clone(),
            rec.data[2].clone(),
        );
        // Last full cycle: samples with t ≥ T − 1/f.
        let t_end = rec.t[rec.t.len() - 1];
        let start = rec
            .t
            .iter()
            .position(|t| *t >= t_end - 1.0 / test.frequency - 1e-9)
            .unwrap_or(0);
        let peak_force = f[start..].iter().fold(0.0f64, |m, y| m.max(y.abs()));
        let mut area = 0.0;
        for j in start + 1..f.len() {
            area += 0.5 * (f[j] + f[j - 1]) * (x[j] - x[j - 1]);
        }
        let w = 2.0 * PI * test.frequency;
        out.push(Loop {
            command: c,
            t: rec.t,
            displacement: x,
            velocity: v,
            force: f,
            peak_force,
            loop_area: area,
            equivalent_damping: area / (PI * w * test.amplitude * test.amplitude),
            stats: rec.stats,
        });
    }
    Ok(out)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn key_of(t: SineTest) -> String {
        match t.check(&[0.0]) {
            Err(Error::Invalid { path, .. }) => path,
            other => panic!("accepted or not Invalid: {other:?}"),
        }
    }

    /// Each size a test cannot resolve or finish is refused at the key to change.
    #[test]
    fn a_test_too_large_is_refused_at_the_key_to_change() {
        let ok = SineTest {
            frequency: 2.5,
            amplitude: 0.015,
            cycles: 3.0,
            sample_rate: 500.0,
        };
        assert!(ok.check(&[0.0]).is_ok());
        let with = |f: fn(&mut SineTest)| {
            let mut t = ok;
            f(&mut t);
            key_of(t)
        };
        assert_eq!(with(|t| t.frequency = f64::INFINITY), "test.frequency");
        assert_eq!(with(|t| t.frequency = 1e300), "test.frequency");
        assert_eq!(with(|t| t.sample_rate = 1e300), "test.sample_rate");
        assert_eq!(with(|t| t.cycles = 1e6), "test.cycles");
        // 1e5 cycles at 200 samples each (2e7): the cycles, not the (ordinary) sampling.
        assert_eq!(with(|t| t.cycles = 1e5), "test.cycles");
        assert_eq!(with(|t| t.sample_rate = 10.0), "test.sample_rate");
        assert_eq!(with(|t| t.amplitude = 1e-300), "test.amplitude");
        assert!(
            matches!(ok.check(&[]), Err(Error::Invalid { path, .. }) if path == "test.commands")
        );
    }
}
