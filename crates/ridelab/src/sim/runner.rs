//! The Runner: integrates a plant between controller samples (zero-order hold), lands
//! steps on breakpoints, locates events, samples outputs at a fixed rate.

use super::dopri5::{Dopri5, Dopri5Settings};
use super::rk4::Rk4;
use super::sink::{Columns, SampleSink};
use super::stepper::Stepper;
use super::{Plant, Recording, SolverStats};
use crate::control::{Controller, Measurement};
use crate::error::{Error, Result};

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Classical RK4 with at most `step` s per step.
    Rk4 { step: f64 },
    /// Adaptive Dormand–Prince 5(4).
    Dopri5(Dopri5Settings),
    /// Linearly implicit Rosenbrock-W ROS34PW2 (stiff models), same tolerance settings.
    Rosenbrock(Dopri5Settings),
}

/// What to simulate for how long and how to sample it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSettings {
    /// Simulated time in s (> 0).
    pub duration: f64,
    /// Output samples per second (Hz); outputs are independent of the step size.
    pub output_rate: f64,
    pub method: Method,
}

/// Two times closer than this (s, relative to max(1, |t|)) are the same instant.
const SAME_TIME: f64 = 1e-9;

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= SAME_TIME * a.abs().max(1.0)
}

/// Steps a plant with a controller. `advance(t_target)` is what an FMI `doStep` needs;
/// `run` drives it over a whole scenario and records the outputs.
pub struct Runner<'a> {
    plant: &'a dyn Plant,
    controller: &'a mut dyn Controller,
    stepper: Box<dyn Stepper>,
    t: f64,
    x: Vec<f64>,
    u: Vec<f64>,
    stats: SolverStats,
    sample_time: Option<f64>,
    /// Whether the controller reads any output channel (`Controller::reads`); when it
    /// declares it reads none (a constant command, an open-loop table, a law on the
    /// states), the channels are not evaluated for it at its samples.
    reads_channels: bool,
    next_sample: u64,
    breakpoints: Vec<f64>,
    next_break: usize,
    /// Times where an input jumps (`Plant::jumps`), and the next one to apply.
    jumps: Vec<f64>,
    next_jump: usize,
    g_old: Vec<f64>,
    g_new: Vec<f64>,
    y: Vec<f64>,
    xs: Vec<f64>,
}

/// The stepper of `method` for `n` states.
pub fn stepper_for(method: Method, n: usize) -> Box<dyn Stepper> {
    match method {
        Method::Rk4 { step } => Box::new(Rk4::new(step, n)),
        Method::Dopri5(set) => Box::new(Dopri5::new(set, n)),
        Method::Rosenbrock(set) => Box::new(super::rosenbrock::Ros34pw2::new(set, n)),
    }
}

/// Output sampler: the fixed output grid t_k = k / rate, k < n, and where the samples go.
struct Sampler<'s> {
    rate: f64,
    n: usize,
    k: usize,
    sink: &'s mut dyn SampleSink,
    /// When every channel the sink reads equals a state (`Plant::channel_state`): the
    /// (channel, state) pairs to copy instead of evaluating the plant's outputs.
    copy: Option<Vec<(usize, usize)>>,
}

impl<'s> Sampler<'s> {
    fn new(rate: f64, n: usize, plant: &dyn Plant, sink: &'s mut dyn SampleSink) -> Self {
        let copy = sink.reads().and_then(|read| {
            read.iter()
                .map(|&k| plant.channel_state(k).map(|j| (k, j)))
                .collect()
        });
        Sampler {
            rate,
            n,
            k: 0,
            sink,
            copy,
        }
    }
    fn time(&self, k: usize) -> f64 {
        k as f64 / self.rate
    }
    /// The channels at (t, x, u) into `y`: copied from x when the sink reads states only,
    /// else evaluated (counted as a right-hand-side evaluation).
    fn fill(
        &self,
        plant: &dyn Plant,
        (t, x, u): (f64, &[f64], &[f64]),
        y: &mut [f64],
        stats: &mut SolverStats,
    ) {
        match &self.copy {
            Some(copy) => {
                for &(k, j) in copy {
                    y[k] = x[j];
                }
            }
            None => {
                plant.outputs(t, x, u, y);
                stats.rhs_evals += 1;
            }
        }
    }
    fn record(&mut self, t: f64, y: &[f64], names: &[super::Channel]) -> Result<()> {
        let bad = match &self.copy {
            Some(copy) => copy.iter().map(|&(k, _)| k).find(|&k| !y[k].is_finite()),
            None => y.iter().position(|v| !v.is_finite()),
        };
        if let Some(j) = bad {
            return Err(Error::Diverged {
                t,
                state: names[j].name.clone(),
                value: y[j],
            });
        }
        self.sink.sample(t, y)?;
        self.k += 1;
        Ok(())
    }
}

impl<'a> Runner<'a> {
    /// Prepares a run over [0, horizon]: binds the controller, collects breakpoints,
    /// takes the first controller sample at t = 0.
    pub fn new(
        plant: &'a dyn Plant,
        controller: &'a mut dyn Controller,
        method: Method,
        horizon: f64,
    ) -> Result<Self> {
        let n = plant.state_names().len();
        let stepper = stepper_for(method, n);
        controller.bind(&crate::control::Signature::of(plant))?;
        let sample_time = controller.sample_time();
        if let Some(ts) = sample_time {
            controller_samples(ts, horizon)?;
        }
        let mut r = Self::assemble(
            plant,
            controller,
            stepper,
            (0.0, plant.initial_state(), vec![0.0; plant.n_commands()]),
            sample_time,
            plant.breakpoints(0.0, horizon),
            // A jump exactly at the horizon is landed on like any other.
            plant.jumps(0.0, horizon + SAME_TIME * horizon.abs().max(1.0)),
        );
        r.sample_controller()?;
        Ok(r)
    }

    /// A runner at time t with state x and commands u (`start`), its breakpoints and
    /// jumps still ahead, statistics at zero and scratch sized for the plant.
    fn assemble(
        plant: &'a dyn Plant,
        controller: &'a mut dyn Controller,
        stepper: Box<dyn Stepper>,
        start: (f64, Vec<f64>, Vec<f64>),
        sample_time: Option<f64>,
        breakpoints: Vec<f64>,
        jumps: Vec<f64>,
    ) -> Self {
        let (t, x, u) = start;
        let reads_channels = controller.reads().is_none_or(|r| !r.channels.is_empty());
        Self {
            plant,
            reads_channels,
            controller,
            stepper,
            t,
            xs: vec![0.0; x.len()],
            x,
            u,
            stats: SolverStats::default(),
            sample_time,
            next_sample: 0,
            breakpoints,
            next_break: 0,
            jumps,
            next_jump: 0,
            g_old: vec![0.0; plant.n_events()],
            g_new: vec![0.0; plant.n_events()],
            y: vec![0.0; plant.channels().len()],
        }
    }

    /// A runner that continues from time `t` and state `x` with the commands `u` held and
    /// no controller: the inputs come from outside, as in an FMU's `doStep` between two
    /// communication points (`cosim`). Breakpoints and jumps are those in (t, until],
    /// `until` included; a jump (or a group of crossings within one instant) that begins
    /// within the same instant as `t` belongs to the call that reached `t`, which applied
    /// it. Solver statistics start at zero.
    pub fn continue_from(
        plant: &'a dyn Plant,
        method: Method,
        t: f64,
        x: Vec<f64>,
        u: Vec<f64>,
        until: f64,
    ) -> Result<Self> {
        let stepper = stepper_for(method, plant.state_names().len());
        Self::continue_with(plant, stepper, t, x, u, until)
    }

    /// [`Runner::continue_from`] with a stepper kept from the previous call
    /// ([`Runner::into_parts`]): an adaptive method keeps its step-size controller's
    /// memory across calls instead of choosing an initial step again (which doubled the
    /// cost of 1 ms communication steps).
    pub fn continue_with(
        plant: &'a dyn Plant,
        stepper: Box<dyn Stepper>,
        t: f64,
        x: Vec<f64>,
        u: Vec<f64>,
        until: f64,
    ) -> Result<Self> {
        let n = plant.state_names().len();
        if x.len() != n || u.len() != plant.n_commands() {
            return Err(Error::invalid(
                "state",
                format!(
                    "{} states and {} commands given; the model has {n} and {}",
                    x.len(),
                    u.len(),
                    plant.n_commands()
                ),
            ));
        }
        let w = |s: f64| SAME_TIME * s.abs().max(1.0);
        // From before t, so that a group of crossings within one instant is seen from its
        // first member: a group that begins within the instant of t began in the call
        // that reached t, which applied all of it.
        let jumps = plant
            .jumps(t - 2.0 * w(t), until + w(until))
            .into_iter()
            .filter(|&j| j > t + w(t))
            .collect();
        Ok(Self::assemble(
            plant,
            // Passive is a zero-sized type: leaking its box allocates nothing.
            Box::leak(Box::new(crate::control::Passive)),
            stepper,
            (t, x, u),
            None,
            plant.breakpoints(t, until),
            jumps,
        ))
    }

    /// The state reached and the stepper (for the next [`Runner::continue_with`] or
    /// [`Runner::continue_from`]).
    pub fn into_parts(self) -> (Vec<f64>, Box<dyn Stepper>) {
        (self.x, self.stepper)
    }

    /// Current time (s), state and held commands.
    pub fn time(&self) -> f64 {
        self.t
    }
    pub fn state(&self) -> &[f64] {
        &self.x
    }
    pub fn commands(&self) -> &[f64] {
        &self.u
    }
    pub fn stats(&self) -> SolverStats {
        self.stats
    }

    /// Runs the controller if a sample is due at the current time.
    fn sample_controller(&mut self) -> Result<()> {
        let Some(ts) = self.sample_time else {
            return Ok(());
        };
        if !same(self.t, self.next_sample as f64 * ts) {
            return Ok(());
        }
        if self.reads_channels {
            self.plant.outputs(self.t, &self.x, &self.u, &mut self.y);
            self.stats.rhs_evals += 1;
        }
        let m = Measurement {
            t: self.t,
            channels: &self.y,
            state: &self.x,
        };
        self.controller.update(&m, &mut self.u)?;
        if let Some((k, v)) = self.u.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::Diverged {
                t: self.t,
                state: format!("command {k}"),
                value: *v,
            });
        }
        self.next_sample += 1;
        Ok(())
    }

    /// End of the current smooth segment: next controller sample, breakpoint or target.
    fn segment_end(&mut self, target: f64) -> f64 {
        while self.next_break < self.breakpoints.len()
            && self.breakpoints[self.next_break] <= self.t + SAME_TIME * self.t.abs().max(1.0)
        {
            self.next_break += 1;
        }
        let mut end = target;
        if let Some(ts) = self.sample_time {
            end = end.min(self.next_sample as f64 * ts);
        }
        if let Some(&b) = self.breakpoints.get(self.next_break) {
            end = end.min(b);
        }
        end
    }

    /// Advances to `target` (s), sampling the controller on its grid. Calls `sample`
    /// for every output time strictly inside the span it covers.
    pub fn advance(&mut self, target: f64) -> Result<()> {
        self.advance_sampled(target, &mut None)
    }

    fn advance_sampled(
        &mut self,
        target: f64,
        sampler: &mut Option<&mut Sampler<'_>>,
    ) -> Result<()> {
        while !same(self.t, target) && self.t < target {
            let end = self.segment_end(target);
            // An input jumps at the end of this segment (an abrupt road edge): integrate to
            // one ulp before it, on the input's left limit, then apply the jump's state
            // change and restart at the jump time itself, on the right limit. Landing on
            // it any other way puts the jump inside a step, which no error control passes.
            let jump = self
                .jumps
                .get(self.next_jump)
                .copied()
                .filter(|&j| j <= end || same(j, end));
            match jump {
                None => {
                    self.integrate_segment(end, sampler)?;
                    self.t = end;
                }
                Some(j) => {
                    // Never before now: a jump within the "same instant" of the current
                    // time is applied here, without integrating.
                    let stop = end.min(j.next_down()).max(self.t);
                    self.integrate_segment(stop, sampler)?;
                    self.plant.apply_jump(j, &mut self.x);
                    self.next_jump += 1;
                    self.t = j.max(stop);
                }
            }
            self.sample_controller()?;
            if let Some(s) = sampler.as_deref_mut() {
                while s.k < s.n && same(s.time(s.k), self.t) {
                    let at = (self.t, &self.x[..], &self.u[..]);
                    s.fill(self.plant, at, &mut self.y, &mut self.stats);
                    s.record(self.t, &self.y, self.plant.channels())?;
                }
            }
        }
        Ok(())
    }

    /// Integrates one smooth segment [t, end]: no breakpoint or sample inside.
    fn integrate_segment(
        &mut self,
        end: f64,
        sampler: &mut Option<&mut Sampler<'_>>,
    ) -> Result<()> {
        let plant = self.plant;
        let mut t = self.t;
        self.stepper
            .start(plant, t, &self.x, &self.u, &mut self.stats);
        let ne = plant.n_events();
        if ne > 0 {
            plant.events(t, &self.x, &self.u, &mut self.g_old);
        }
        let mut cap = end; // shortened to an event time while landing on it
        let mut guard: u64 = 0;
        let mut rejected = false;
        while t < end && !same(t, end) {
            guard += 1;
            if guard > 50_000_000 {
                return Err(Error::Integrator(format!(
                    "more than 5e7 steps in one segment at t = {t} s"
                )));
            }
            let mut h = self
                .stepper
                .propose(plant, t, &self.x, &self.u, cap, &mut self.stats);
            // A step ending within the same instant as the segment end is stretched onto
            // it, except right after a rejected attempt: the shrunk step would be
            // stretched back to the one just rejected, and the loop would never end (a
            // 1 cm sawtooth road at 20 m/s did exactly that, issue 9). Unstretched, the
            // shrunk step lands short of the end, within the same instant, which ends the
            // segment.
            if t + h > cap || (same(t + h, cap) && !rejected) {
                h = cap - t;
            }
            if h.is_nan() || h <= 0.0 || h < 1e-14 * t.abs().max(1.0) {
                return Err(Error::Integrator(format!(
                    "step size underflow (h = {h:e} s) at t = {t} s"
                )));
            }
            let att = self
                .stepper
                .attempt(plant, t, &self.x, &self.u, h, &mut self.stats);
            rejected = !att.accepted;
            if rejected {
                self.stats.rejected_steps += 1;
                continue;
            }
            let t1 = t + h;
            let landing = cap < end && same(t1, cap);
            if ne > 0 && !landing {
                plant.events(t1, self.stepper.x1(), &self.u, &mut self.g_new);
                if let Some(te) = self.locate_event(t, t1) {
                    // Retake the step so that it ends exactly on the event.
                    self.stats.rejected_steps += 1;
                    cap = te;
                    continue;
                }
            }
            // Outputs strictly inside the segment.
            if let Some(s) = sampler.as_deref_mut() {
                while s.k < s.n {
                    let ts = s.time(s.k);
                    if ts > t1 || same(ts, end) || ts > end {
                        break;
                    }
                    self.stepper.dense().eval(ts, &mut self.xs);
                    s.fill(plant, (ts, &self.xs, &self.u), &mut self.y, &mut self.stats);
                    s.record(ts, &self.y, plant.channels())?;
                }
            }
            self.stepper.commit();
            self.stats.steps += 1;
            t = t1;
            self.x.copy_from_slice(self.stepper.x1());
            if let Some((k, v)) = self.x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(Error::Diverged {
                    t,
                    state: plant.state_names()[k].clone(),
                    value: *v,
                });
            }
            if landing {
                // A switching surface was crossed: restart the method from here.
                self.stats.events += 1;
                cap = end;
                self.stepper
                    .start(plant, t, &self.x, &self.u, &mut self.stats);
            }
            if ne > 0 {
                plant.events(t, &self.x, &self.u, &mut self.g_old);
            }
        }
        Ok(())
    }

    /// If an event function changed sign over [t0, t1], the earliest crossing time,
    /// found by bisection on the dense output to ~1e-13 s. `g_old`/`g_new` hold the
    /// values at the ends.
    fn locate_event(&mut self, t0: f64, t1: f64) -> Option<f64> {
        let crossed: Vec<usize> = (0..self.g_old.len())
            .filter(|&e| (self.g_old[e] > 0.0) != (self.g_new[e] > 0.0))
            .collect();
        if crossed.is_empty() {
            return None;
        }
        let mut lo = t0;
        let mut hi = t1;
        let mut g = vec![0.0; self.g_old.len()];
        for _ in 0..80 {
            if hi - lo <= 1e-13 * hi.abs().max(1.0) {
                break;
            }
            let mid = 0.5 * (lo + hi);
            self.stepper.dense().eval(mid, &mut self.xs);
            self.plant.events(mid, &self.xs, &self.u, &mut g);
            if crossed
                .iter()
                .any(|&e| (g[e] > 0.0) != (self.g_old[e] > 0.0))
            {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        // Land just past the crossing so the new side is the one integrated next.
        if hi - t0 <= 1e-12 * t0.abs().max(1.0) || same(hi, t1) {
            None
        } else {
            Some(hi)
        }
    }

    /// Runs from t = 0 to `settings.duration` and records every channel at
    /// `settings.output_rate` in memory (refused beyond [`MAX_RECORDED_SAMPLES`] or
    /// [`MAX_RECORDED_VALUES`]; [`Runner::run_into`] streams instead).
    pub fn run(
        plant: &'a dyn Plant,
        controller: &'a mut dyn Controller,
        settings: &RunSettings,
    ) -> Result<Recording> {
        validate_settings(settings)?;
        let n_ch = plant.channels().len();
        let n_out = recorded_samples(settings, n_ch)?;
        let mut columns = Columns::with_capacity(n_ch, n_out);
        let stats = Self::run_into(plant, controller, settings, &mut columns)?;
        Ok(Recording {
            channels: plant.channels().to_vec(),
            t: columns.t,
            data: columns.columns,
            stats,
            duration: settings.duration,
        })
    }

    /// Runs from t = 0 to `settings.duration` and hands every output sample (all
    /// channels at `settings.output_rate`, t = 0 included) to `sink` as it is produced:
    /// memory does not grow with the duration. When every channel the sink reads
    /// ([`SampleSink::reads`]) equals a state ([`Plant::channel_state`]), the samples are
    /// copied from the state and the plant's outputs are never evaluated for them (the
    /// unread entries are unspecified). Returns the solver statistics.
    pub fn run_into(
        plant: &'a dyn Plant,
        controller: &'a mut dyn Controller,
        settings: &RunSettings,
        sink: &mut dyn SampleSink,
    ) -> Result<SolverStats> {
        validate_settings(settings)?;
        let n_out = output_samples(settings)?;
        let mut r = Runner::new(plant, controller, settings.method, settings.duration)?;
        let mut sampler = Sampler::new(settings.output_rate, n_out, plant, sink);
        sampler.fill(plant, (0.0, &r.x, &r.u), &mut r.y, &mut r.stats);
        sampler.record(0.0, &r.y, plant.channels())?;
        let last = sampler.time(n_out - 1);
        r.advance_sampled(last, &mut Some(&mut sampler))?;
        if last < settings.duration && !same(last, settings.duration) {
            r.advance(settings.duration)?;
        }
        Ok(r.stats)
    }
}

/// The most output samples a streamed run may produce (each is an output evaluation):
/// 10¹¹, about three years of driving at 1 kHz. Beyond that the count itself stops being
/// exact in f64 arithmetic of the sample times.
pub const MAX_OUTPUT_SAMPLES: f64 = 1e11;

/// The number of output samples of a run, t = 0 and t = duration included when on the
/// grid: floor(duration · output_rate) + 1. Refused (path `duration`) beyond
/// [`MAX_OUTPUT_SAMPLES`].
pub fn output_samples(s: &RunSettings) -> Result<usize> {
    let n = (s.duration * s.output_rate + 1e-9).floor() + 1.0;
    if n.is_nan() || n > MAX_OUTPUT_SAMPLES {
        return Err(Error::invalid(
            "duration",
            format!(
                "{} s at {} Hz is {n:.3e} output samples; allowed: at most {MAX_OUTPUT_SAMPLES:.0e}: lower output_rate or duration",
                compact(s.duration),
                compact(s.output_rate),
            ),
        ));
    }
    Ok(n as usize)
}

/// The most samples (times) a recording holds, and the most values (samples × channels):
/// 4 GB of f64. A run that would record more is refused before anything is allocated,
/// instead of aborting on a failed allocation (lower the output rate or the duration).
pub const MAX_RECORDED_SAMPLES: f64 = 1e8;
pub const MAX_RECORDED_VALUES: f64 = 5e8;

/// The number of output samples of a run, refused (path `duration`, a field of
/// [`RunSettings`]; a scenario adds `simulation.`) when the recording would exceed
/// [`MAX_RECORDED_SAMPLES`] or [`MAX_RECORDED_VALUES`].
pub fn recorded_samples(s: &RunSettings, n_channels: usize) -> Result<usize> {
    let n = output_samples(s)? as f64;
    let values = n * n_channels as f64;
    if !(n <= MAX_RECORDED_SAMPLES && values <= MAX_RECORDED_VALUES) {
        return Err(Error::invalid(
            "duration",
            format!(
                "{} s at {} Hz records {n:.3e} samples of {n_channels} channels ({:.3e} values, {:.3e} GB); allowed: at most {MAX_RECORDED_SAMPLES:.0e} samples and {MAX_RECORDED_VALUES:.0e} values: lower output_rate or duration",
                compact(s.duration),
                compact(s.output_rate),
                values,
                values * 8.0 / 1e9
            ),
        ));
    }
    Ok(n as usize)
}

/// A number for a message: plain in the usual range, in exponent form when huge or tiny
/// (a rate of 1e300 Hz is not written out in 301 digits).
fn compact(v: f64) -> String {
    if v != 0.0 && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The most controller samples a run may take: each is a controller update and a
/// restart of the integrator, so beyond this a run cannot finish in reasonable time.
pub const MAX_CONTROLLER_SAMPLES: f64 = 1e8;

/// The number of controller samples over `duration` at `sample_time`, refused (path
/// `sample_time`; a scenario adds `control.`) when the sample time is not a finite
/// positive number or the count exceeds [`MAX_CONTROLLER_SAMPLES`] (a 1e-300 s sample
/// time used to hang).
pub fn controller_samples(sample_time: f64, duration: f64) -> Result<u64> {
    if !(sample_time.is_finite() && sample_time > 0.0) {
        return Err(Error::invalid(
            "sample_time",
            format!("must be a finite number > 0 s, got {sample_time}"),
        ));
    }
    let n = (duration / sample_time).ceil();
    if n.is_nan() || n > MAX_CONTROLLER_SAMPLES {
        return Err(Error::invalid(
            "sample_time",
            format!(
                "{} s over {} s is {} controller samples; allowed: at most 1e8 (raise the sample time or shorten the run)",
                crate::number::format(sample_time),
                crate::number::format(duration),
                crate::number::format(n)
            ),
        ));
    }
    Ok(n as u64)
}

/// Checks duration, output rate and method settings; errors name the field (`duration`,
/// `output_rate`, `step`, `rtol`, `atol`, `max_step`; a scenario adds `simulation.`).
pub fn validate_settings(s: &RunSettings) -> Result<()> {
    crate::error::require_positive("duration", s.duration)?;
    crate::error::require_positive("output_rate", s.output_rate)?;
    match s.method {
        Method::Rk4 { step } => {
            crate::error::require_positive("step", step)?;
            if s.output_rate > 1.0 / step * (1.0 + 1e-12) {
                return Err(Error::invalid(
                    "output_rate",
                    format!(
                        "output rate {} Hz is above the step rate {} Hz (1/step); allowed: output_rate <= 1/step",
                        s.output_rate,
                        1.0 / step
                    ),
                ));
            }
        }
        Method::Dopri5(d) | Method::Rosenbrock(d) => {
            crate::error::require_positive("rtol", d.rtol)?;
            crate::error::require_positive("atol", d.atol)?;
            crate::error::require_positive("max_step", d.max_step)?;
        }
    }
    Ok(())
}
