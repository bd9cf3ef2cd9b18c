//! Suspension force elements. Each element owns its physics: parameters, internal
//! states, force law and documented equation. Elements act in parallel between the body
//! mount and the wheel of one corner.
//!
//! Sign convention (docs/models.md): travel Δ = z_body − z_wheel (m, positive in
//! extension, measured from static equilibrium), Δ̇ its rate; an element returns the force
//! it exerts ON THE BODY (N, up positive); the wheel receives the opposite force.

pub mod actuator;
pub mod affine;
pub mod coil;
pub mod damper;
pub mod mr_bingham;
pub mod mr_bouc_wen;
pub mod mr_spencer;
pub mod params;
pub mod sector;
pub mod spring;
#[cfg(test)]
pub mod test_only;

pub use actuator::Actuator;
pub use affine::Affine;
pub use coil::Coil;
pub use damper::{BilinearDamper, LinearDamper};
pub use mr_bingham::BinghamMr;
pub use mr_bouc_wen::BoucWenMr;
pub use mr_spencer::SpencerMr;
pub use params::{AffineParams, DamperParams};
pub use sector::SectorForm;
pub use spring::LinearSpring;

/// The unit of a command an element accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandUnit {
    /// Force in N (ideal actuator).
    Newton,
    /// Current in A (MR damper coil).
    Ampere,
    /// Voltage in V (MR damper driver).
    Volt,
}

impl CommandUnit {
    pub fn symbol(&self) -> &'static str {
        match self {
            CommandUnit::Newton => "N",
            CommandUnit::Ampere => "A",
            CommandUnit::Volt => "V",
        }
    }
}

/// Kinematic input to an element at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementInput {
    /// Travel Δ (m), extension positive.
    pub travel: f64,
    /// Travel rate Δ̇ (m/s).
    pub travel_vel: f64,
    /// Held command in the element's unit (0 if it takes none).
    pub command: f64,
}

/// A damper-like element with optional internal states (hysteresis, coil current).
/// Springs and ideal actuators are handled directly by the corner (they are linear and
/// stateless); everything that goes in the `damper` slot implements this.
pub trait DamperElement: Send + Sync + std::fmt::Debug {
    /// Short name of the model (for reports).
    fn model_name(&self) -> &'static str;
    /// Number of internal states.
    fn n_states(&self) -> usize {
        0
    }
    /// Names of the internal states (suffixes, e.g. "z"), SI units in their docs.
    fn state_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// SI units of the internal states, in state order.
    fn state_units(&self) -> Vec<&'static str> {
        vec![""; self.n_states()]
    }
    /// Initial internal states.
    fn initial_states(&self) -> Vec<f64> {
        vec![0.0; self.n_states()]
    }
    /// The command this element takes, if any.
    fn command_unit(&self) -> Option<CommandUnit> {
        None
    }
    /// Checks the parameters: finite and in their physical range (a damping coefficient
    /// ≥ 0 over the whole command range, a coil rate > 0, …). `path` names the element in
    /// errors (e.g. `vehicle.corners.front.damper`); `VehicleModel::new` calls it, so a
    /// damper built from Rust with a negative coefficient is refused like one from a
    /// scenario file.
    fn validate(&self, path: &str) -> crate::Result<()>;
    /// Force on the body (N, up positive).
    fn force(&self, input: &ElementInput, states: &[f64]) -> f64;
    /// Internal state rates.
    fn state_rates(&self, _input: &ElementInput, _states: &[f64], _rates: &mut [f64]) {}
    /// Whether the force law switches at Δ̇ = 0 (then the Runner locates the switch).
    fn switches_at_zero_velocity(&self) -> bool {
        false
    }
    /// The force as written in the model's source equation (N), for characterisation:
    /// the force the damper resists with, including static offsets such as an
    /// accumulator preload. Default: the opposite of the force on the body.
    fn source_force(&self, input: &ElementInput, states: &[f64]) -> f64 {
        -self.force(input, states)
    }
    /// The element's sector form, if it has one (the T-S construction refuses a damper
    /// without): a linear element is its own sector form with no premises.
    fn sector_form(&self) -> Option<&dyn SectorForm> {
        None
    }
    /// The command range [min, max] the element's driver accepts, if it takes a command.
    fn command_range(&self) -> Option<(f64, f64)> {
        None
    }
    /// Index (within this element's states) of the coil state — the filtered command,
    /// recorded as `<c>.current` — if the element has coil dynamics.
    fn coil_state(&self) -> Option<usize> {
        None
    }
    /// Internal states at rest with the coil already at `command` (characterisation
    /// starts every command level this way).
    fn initial_states_at(&self, command: f64) -> Vec<f64> {
        let mut x = self.initial_states();
        if let Some(k) = self.coil_state() {
            x[k] = command;
        }
        x
    }
}
