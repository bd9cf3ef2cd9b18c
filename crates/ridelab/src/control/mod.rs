//! Sampled controllers behind one trait. The Runner calls `update` every `sample_time`
//! seconds and holds the commands (zero-order hold) while the plant is integrated.

pub mod corner_signals;
pub mod force_laws;
pub mod fuzzy_law;
pub mod lqg;
pub mod mpc;
pub mod mpc_qp;
pub mod nn;
pub mod open_loop;
pub mod passive;
pub mod pdc;
pub mod pid;
pub mod semi_active;
pub mod signature;
pub mod state_feedback;

pub use corner_signals::{CornerChannels, CornerSignals};
pub use force_laws::ForceLaw;
pub use fuzzy_law::{FuzzyLaw, Signal};
pub use lqg::Lqg;
pub use mpc::{Mpc, MpcModel};
pub use nn::{MlpSpec, NnController};
pub use open_loop::OpenLoopTable;
pub use passive::Passive;
pub use pdc::PdcController;
pub use pid::Pid;
pub use semi_active::{CommandLaw, Constant, DesiredForce, SemiActive};
pub use signature::Signature;
pub use state_feedback::StateFeedback;

use crate::error::Result;

/// What a controller sees at a sample instant: the time, the plant's channel values
/// (named by `Plant::channels`, resolved in `bind`) and, for controllers that ask for
/// it, the true state.
pub struct Measurement<'a> {
    pub t: f64,
    pub channels: &'a [f64],
    pub state: &'a [f64],
}

/// What a bound controller reads of a plant: channel and state indices, in the plant's
/// order, each once.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Reads {
    pub channels: Vec<usize>,
    pub states: Vec<usize>,
}

impl Reads {
    /// Channels and states, each sorted and listed once.
    pub fn new(mut channels: Vec<usize>, mut states: Vec<usize>) -> Self {
        channels.sort_unstable();
        channels.dedup();
        states.sort_unstable();
        states.dedup();
        Self { channels, states }
    }
}

/// A sampled controller.
pub trait Controller: Send {
    /// Short name for reports.
    fn name(&self) -> &str;
    /// Sample time in s, or `None` for a controller that never acts (passive).
    fn sample_time(&self) -> Option<f64>;
    /// Called once before a run with what the plant offers, by name: resolves every state,
    /// channel and command the controller needs to the plant's indices (so a design made
    /// on another state order still applies), or returns an [`Error::Binding`] listing
    /// what was expected and what the model has (see [`Signature`]).
    ///
    /// [`Error::Binding`]: crate::error::Error::Binding
    fn bind(&mut self, sig: &Signature) -> Result<()>;
    /// Computes the commands to hold until the next sample.
    fn update(&mut self, m: &Measurement, commands: &mut [f64]) -> Result<()>;
    /// The plant's channels and states this controller reads (indices resolved by
    /// [`Controller::bind`]), or `None` when it does not say (then everything is assumed
    /// read). A controller FMU (`cosim`) exposes exactly these as its inputs.
    fn reads(&self) -> Option<Reads> {
        None
    }
    /// What the controller reports about its run (name, value), e.g. an MPC's solve times
    /// and constraint slack; written to metrics.json under `controller`.
    fn report(&self) -> Vec<(String, f64)> {
        Vec::new()
    }
}
