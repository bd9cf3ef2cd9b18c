//! The Plant trait: what an integrator and the Runner need from a model.

/// A recorded signal: name (see docs/outputs.md), SI unit, one-line description.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Channel {
    pub name: String,
    pub unit: String,
    pub description: String,
}

impl Channel {
    pub fn new(name: impl Into<String>, unit: &str, description: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            unit: unit.to_string(),
            description: description.into(),
        }
    }
}

/// A continuous-time model ẋ = f(t, x, u) with held commands `u` (zero-order hold from a
/// sampled controller), named states, named output channels, breakpoints (times where f
/// is not smooth in t) and event functions (state-dependent switching surfaces, such as
/// tyre lift-off, located by the integrator).
pub trait Plant: Sync {
    /// State names, in state-vector order.
    fn state_names(&self) -> &[String];
    /// Names of the command inputs (held between controller samples), in command-vector
    /// order; a controller binds to them by name (`control::Signature`).
    fn command_names(&self) -> &[String];
    /// Number of command inputs.
    fn n_commands(&self) -> usize {
        self.command_names().len()
    }
    /// Initial state x(0).
    fn initial_state(&self) -> Vec<f64>;
    /// Right-hand side: writes ẋ = f(t, x, u) into `dx`.
    fn rhs(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]);
    /// Output channels, in the order `outputs` writes them.
    fn channels(&self) -> &[Channel];
    /// Writes the channel values at (t, x, u) into `y`.
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]);
    /// The state index whose value channel `k` always equals (a displacement or velocity
    /// channel), or `None` (the default: the channel must be evaluated). A run whose
    /// sinks read only such channels copies them from the state at each output sample
    /// instead of calling [`Plant::outputs`].
    fn channel_state(&self, _k: usize) -> Option<usize> {
        None
    }
    /// Times in (t0, t1) where f is not smooth in t (road edges, load-table knots).
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64>;
    /// The breakpoints in (t0, t1) where an input of f jumps (an abrupt road edge): the
    /// Runner ends the step before one a ulp early, so that it integrates the input's
    /// left limit, applies [`Plant::apply_jump`] and restarts the method on the right.
    fn jumps(&self, _t0: f64, _t1: f64) -> Vec<f64> {
        Vec::new()
    }
    /// The state change at a jump time `t` (an impulse), applied once by the Runner when
    /// it reaches `t`. Default: none.
    fn apply_jump(&self, _t: f64, _x: &mut [f64]) {}
    /// Number of event functions.
    fn n_events(&self) -> usize {
        0
    }
    /// Event functions g(t, x, u); an event is a sign change of one of them.
    fn events(&self, _t: f64, _x: &[f64], _u: &[f64], _g: &mut [f64]) {}
}
