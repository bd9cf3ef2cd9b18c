//! The scenario file schema (docs/scenarios.md documents every key). Types here mirror
//! the TOML one to one; `build.rs` validates values and turns them into models.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Current scenario schema version.
pub const SCHEMA_VERSION: i64 = 1;

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    pub schema_version: i64,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    /// Master seed for random roads (non-negative integer).
    #[serde(default)]
    pub seed: Option<i64>,
    pub vehicle: VehicleSpec,
    pub road: RoadSpec,
    #[serde(default)]
    pub loads: LoadsSpec,
    #[serde(default)]
    pub control: ControlSpec,
    pub simulation: SimulationSpec,
    /// Controller design settings (`ridelab design lqr`, `control.type = "lqr"`).
    #[serde(default)]
    pub design: Option<DesignSpec>,
    /// What `ridelab run` writes to its time-series files (`sim::OutputSelection`).
    #[serde(default)]
    pub output: OutputSpec,
}

/// `[output]`: which channels the time-series files hold and how densely, and whether the
/// metrics cover every channel (the default) or the selected ones, at every output
/// sample (`simulation.output_rate`).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Channel name patterns, `*` matching any run of characters (`body.*`,
    /// `*.tire_force`, `fl.*`); the files hold the channels any pattern matches, in the
    /// model's channel order. Default: every channel.
    #[serde(default)]
    pub channels: Option<Vec<String>>,
    /// Write every n-th output sample (integer ≥ 1; default 1, every sample).
    #[serde(default)]
    pub decimation: Option<i64>,
    /// The most bytes the time-series files may take (default: no limit besides the free
    /// disk space); a run whose files would be larger is refused before it starts.
    #[serde(default)]
    pub max_bytes: Option<f64>,
    /// Which channels get metrics (metrics.json), plots and PSDs: `"all"` (default) or
    /// `"selected"`, the channels of `channels`. A selection of states only (displacements,
    /// velocities, element states) then costs no model evaluation per output sample.
    #[serde(default)]
    pub metrics: Option<MetricsScope>,
}

/// `output.metrics`: which channels the metrics, plots and PSDs of a run cover.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MetricsScope {
    /// Every channel of the model (the output contract of docs/outputs.md).
    #[default]
    All,
    /// The channels `[output] channels` selects.
    Selected,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    #[serde(default)]
    pub lqr: Option<LqrSpec>,
    #[serde(default)]
    pub lqg: Option<LqgSpec>,
}

/// Kalman filter of the LQG (control/lqg.rs): measured channels with their noise standard
/// deviations (channel units), and the intensity of the road-height disturbance (m²·s).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LqgSpec {
    pub measured: BTreeMap<String, f64>,
    pub road_noise: f64,
    #[serde(default)]
    pub seed: Option<i64>,
}

/// LQR weights (analysis/lqr.rs): J = ∫ Σ w_o y_o² + Σ w_s x_s² + ρ Σ u² dt.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LqrSpec {
    /// Output channel → weight (1 / unit²).
    #[serde(default)]
    pub outputs: BTreeMap<String, f64>,
    /// State name → weight.
    #[serde(default)]
    pub states: BTreeMap<String, f64>,
    /// ρ on every actuator force (N⁻²).
    #[serde(default)]
    pub input_weight: f64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Name of the preset this vehicle was expanded from (informational once expanded).
    #[serde(default)]
    pub preset: Option<String>,
    #[serde(default)]
    pub source: Option<String>,
    pub topology: crate::vehicle::Topology,
    #[serde(default)]
    pub gravity: Option<f64>,
    pub body: BodySpec,
    #[serde(default)]
    pub geometry: GeometrySpec,
    /// Merged under every corner (corner keys win) before `corners` is read.
    #[serde(default)]
    pub corner_defaults: Option<CornerPartial>,
    #[serde(default)]
    pub corners: BTreeMap<String, toml::Table>,
    #[serde(default)]
    pub seat: Option<SeatSpec>,
    #[serde(default)]
    pub anti_roll_bar: Option<AntiRollBarSpec>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    pub mass: f64,
    #[serde(default)]
    pub pitch_inertia: Option<f64>,
    #[serde(default)]
    pub roll_inertia: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GeometrySpec {
    /// CG to front axle (m).
    #[serde(default)]
    pub a: Option<f64>,
    /// CG to rear axle (m).
    #[serde(default)]
    pub b: Option<f64>,
    /// Track width (m), both axles.
    #[serde(default)]
    pub track: Option<f64>,
    #[serde(default)]
    pub track_front: Option<f64>,
    #[serde(default)]
    pub track_rear: Option<f64>,
}

/// A corner as written in `corner_defaults` (every key optional).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CornerPartial {
    #[serde(default)]
    pub unsprung_mass: Option<f64>,
    #[serde(default)]
    pub tire: Option<TirePartial>,
    #[serde(default)]
    pub spring: Option<SpringSpec>,
    #[serde(default)]
    pub damper: Option<DamperSpec>,
    #[serde(default)]
    pub actuator: Option<ActuatorSpec>,
    /// McPherson strut geometry (quarter car only).
    #[serde(default)]
    pub mcpherson: Option<McPhersonSpec>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TirePartial {
    #[serde(default)]
    pub stiffness: Option<f64>,
    #[serde(default)]
    pub damping: Option<f64>,
    #[serde(default)]
    pub lift_off: Option<bool>,
}

/// A corner after `corner_defaults` were merged in.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CornerSpec {
    pub unsprung_mass: f64,
    pub tire: TireSpec,
    #[serde(default)]
    pub spring: Option<SpringSpec>,
    #[serde(default)]
    pub damper: Option<DamperSpec>,
    #[serde(default)]
    pub actuator: Option<ActuatorSpec>,
    /// McPherson strut geometry (quarter car only).
    #[serde(default)]
    pub mcpherson: Option<McPhersonSpec>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TireSpec {
    pub stiffness: f64,
    #[serde(default)]
    pub damping: f64,
    #[serde(default)]
    pub lift_off: bool,
}

/// Planar McPherson geometry (vehicle/mcpherson.rs), m and degrees.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct McPhersonSpec {
    /// Angle of the body link P2→P1 from the horizontal (degrees).
    pub alpha_deg: f64,
    /// Body link, arm to strut joint, arm to wheel point (m).
    pub l12: f64,
    pub l23: f64,
    pub l24: f64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SpringSpec {
    pub stiffness: f64,
}

/// Declares every damper model a scenario can name: `type = "<name>"` → the model's
/// parameter table (its `element::DamperParams`, in the element's own file). Adding a
/// damper model is that file plus one line in the invocation below.
macro_rules! damper_types {
    ($($(#[doc = $doc:literal])* $(#[cfg($cfg:meta)])? $variant:ident = $name:literal => $params:ty,)*) => {
        /// A damper table: `type` names the model, the other keys are its parameters.
        #[derive(Debug, Clone, Deserialize, Serialize)]
        #[serde(tag = "type")]
        pub enum DamperSpec {
            $($(#[doc = $doc])* $(#[cfg($cfg)])? #[serde(rename = $name)] $variant($params),)*
        }

        impl DamperSpec {
            /// The element, every value checked and named under `path`.
            pub fn build(&self, path: &str) -> crate::Result<std::sync::Arc<dyn crate::element::DamperElement>> {
                use crate::element::DamperParams as _;
                match self {
                    $($(#[cfg($cfg)])? DamperSpec::$variant(p) => p.build(path),)*
                }
            }
        }
    };
}

damper_types! {
    Linear = "linear" => crate::element::damper::LinearParams,
    Bilinear = "bilinear" => crate::element::damper::BilinearParams,
    /// Spencer et al. 1997 modified Bouc-Wen (element/mr_spencer.rs).
    MrSpencer = "mr-spencer" => crate::element::mr_spencer::SpencerParams,
    /// Bouc-Wen with current-dependent c, k, α (element/mr_bouc_wen.rs).
    MrBoucWen = "mr-bouc-wen" => crate::element::mr_bouc_wen::BoucWenParams,
    /// Smoothed Bingham model (element/mr_bingham.rs).
    MrBingham = "mr-bingham" => crate::element::mr_bingham::BinghamParams,
    /// A test-only element registered the same way (element/test_only.rs): proves the
    /// registration path end to end.
    #[cfg(test)]
    TestQuadratic = "test-quadratic" => crate::element::test_only::QuadraticParams,
}

/// p(u) = a + b·u; `b` defaults to 0 (a constant).
pub use crate::element::AffineParams as AffineSpec;

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    /// Saturation (N); omitted = unlimited.
    #[serde(default)]
    pub max_force: Option<f64>,
    /// Force-loop bandwidth (Hz) of a first-order lag; omitted = ideal.
    #[serde(default)]
    pub bandwidth: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SeatSpec {
    pub mass: f64,
    pub stiffness: f64,
    pub damping: f64,
    #[serde(default)]
    pub x: f64,
    #[serde(default)]
    pub y: f64,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AntiRollBarSpec {
    /// Equivalent vertical rate at the wheels (N/m).
    #[serde(default)]
    pub front: Option<f64>,
    #[serde(default)]
    pub rear: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RoadSpec {
    /// Constant speed (m/s) or a table `{ t = [...], value = [...] }`.
    pub speed: SpeedSpec,
    /// Distance of the front axle at t = 0 (m).
    #[serde(default)]
    pub start: f64,
    /// Whether random parts of `profile` are the same on both tracks (default) or drawn
    /// separately.
    /// Absent = identical; refused with `road.left` / `road.right`.
    #[serde(default)]
    pub tracks: Option<Tracks>,
    /// Profile for both tracks: one table, or an array of tables whose heights add up
    /// (a single table is read as a one-element array).
    #[serde(default)]
    pub profile: Option<Vec<ProfileSpec>>,
    #[serde(default)]
    pub left: Option<Vec<ProfileSpec>>,
    #[serde(default)]
    pub right: Option<Vec<ProfileSpec>>,
}

impl RoadSpec {
    /// Whether any profile on either track draws random numbers (an ISO 8608 road), so
    /// that the run's seed matters.
    pub fn uses_random(&self) -> bool {
        [&self.profile, &self.left, &self.right]
            .into_iter()
            .flatten()
            .flatten()
            .any(|p| matches!(p, ProfileSpec::Iso8608 { .. }))
    }
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum SpeedSpec {
    Constant(f64),
    Table(TableSpec),
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    pub t: Vec<f64>,
    pub value: Vec<f64>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ProfileSpec {
    Flat {},
    Step {
        at: f64,
        height: f64,
        #[serde(default)]
        rise_length: f64,
    },
    Bump {
        start: f64,
        length: f64,
        height: f64,
    },
    BumpHole {
        start: f64,
        #[serde(default)]
        edge: f64,
        height: f64,
        bump_length: f64,
        #[serde(default)]
        gap: f64,
        depth: f64,
        hole_length: f64,
    },
    Sine {
        #[serde(default)]
        start: f64,
        #[serde(default)]
        length: Option<f64>,
        amplitude: f64,
        wavelength: f64,
        #[serde(default)]
        phase: f64,
    },
    Chirp {
        #[serde(default)]
        start: f64,
        length: f64,
        amplitude: f64,
        n_start: f64,
        n_end: f64,
    },
    Iso8608 {
        class: String,
        #[serde(default)]
        gd_n0: Option<f64>,
        #[serde(default)]
        waviness: Option<f64>,
        #[serde(default)]
        n_min: Option<f64>,
        #[serde(default)]
        n_max: Option<f64>,
        /// PSD shape: `band` (the ISO law on [n_min, n_max], default) or `filter` (the
        /// covariance analysis' shaping filter, road/iso8608.rs `Spectrum`).
        #[serde(default)]
        spectrum: Option<String>,
        /// Distance (m) from `road.start` over which the profile fades in from 0
        /// (half-cosine window); default 10 m, 0 to disable.
        #[serde(default)]
        fade_in: Option<f64>,
    },
    Csv {
        file: String,
        /// "left" (2nd column) or "right" (3rd column); default: the track's own.
        #[serde(default)]
        column: Option<String>,
    },
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LoadsSpec {
    #[serde(default)]
    pub heave_force: Option<TableSpec>,
    #[serde(default)]
    pub pitch_moment: Option<TableSpec>,
    #[serde(default)]
    pub roll_moment: Option<TableSpec>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ControlSpec {
    Passive {},
    OpenLoop {
        sample_time: f64,
        /// Command tables by corner id.
        commands: BTreeMap<String, TableSpec>,
    },
    /// A fixed command for every commanded damper ("passive-off" / "passive-on"):
    /// `command` for all, or `"min"`/`"max"` of each damper's range; `corners` overrides.
    Constant {
        sample_time: f64,
        command: toml::Value,
        #[serde(default)]
        corners: BTreeMap<String, f64>,
    },
    /// PID on one measured channel driving every actuator (control/pid.rs).
    Pid {
        sample_time: f64,
        kp: f64,
        ki: f64,
        kd: f64,
        /// Derivative filter bandwidth N (rad/s); omitted = unfiltered.
        #[serde(default)]
        derivative_filter: Option<f64>,
        /// Output limit (N); omitted = the actuators' own saturation only.
        #[serde(default)]
        max_force: Option<f64>,
        /// Channel regulated to `setpoint` (e.g. "body.heave").
        measured: String,
        #[serde(default)]
        setpoint: f64,
        /// Conditional-integration anti-windup (default true).
        #[serde(default)]
        anti_windup: Option<bool>,
    },
    /// A multilayer perceptron (control/nn.rs) from a weights file (`ridelab train nn`).
    Nn {
        sample_time: f64,
        /// Weights JSON, relative to the scenario file.
        weights: String,
        /// Output limit (N); omitted = the actuators' own.
        #[serde(default)]
        max_force: Option<f64>,
    },
    /// LQG: the `[design.lqr]` gain on a Kalman estimate from `[design.lqg]`.
    Lqg {
        sample_time: f64,
    },
    /// MPC (control/mpc.rs) with the `[design.lqr]` weights as stage cost.
    Mpc {
        sample_time: f64,
        /// Prediction horizon in samples.
        horizon: i64,
        /// Soft limit on |travel| of every corner (m).
        travel_max: f64,
        /// Weight on the squared travel slack (1/m²).
        slack_weight: f64,
        /// Hard actuator limit (N).
        max_force: f64,
        /// Road preview: the road under each wheel over the horizon enters the
        /// prediction as a known disturbance (default false: unmeasured).
        #[serde(default)]
        preview: Option<bool>,
    },
    /// Full-state LQR u = −K x designed from `[design.lqr]` when the scenario is built.
    Lqr {
        sample_time: f64,
    },
    /// Semi-active: a desired-force law and a force-to-command law.
    SemiActive {
        sample_time: f64,
        law: LawSpec,
        /// How the desired force becomes the damper's command.
        command: CommandLawName,
    },
}

impl ControlSpec {
    /// The controller's sample time (s) as written, for the checks that must come before
    /// its design (an LQG's filter is discretised at it); `None` for the passive car.
    pub fn sample_time(&self) -> Option<f64> {
        match self {
            ControlSpec::Passive {} => None,
            ControlSpec::OpenLoop { sample_time, .. }
            | ControlSpec::Constant { sample_time, .. }
            | ControlSpec::Pid { sample_time, .. }
            | ControlSpec::Nn { sample_time, .. }
            | ControlSpec::Lqg { sample_time, .. }
            | ControlSpec::Mpc { sample_time, .. }
            | ControlSpec::Lqr { sample_time }
            | ControlSpec::SemiActive { sample_time, .. } => Some(*sample_time),
        }
    }
}

/// Desired-force laws (control/force_laws.rs, control/fuzzy_law.rs).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LawSpec {
    Skyhook {
        c_sky: f64,
    },
    Groundhook {
        c_gnd: f64,
    },
    Hybrid {
        c_sky: f64,
        c_gnd: f64,
        alpha: f64,
    },
    Add {
        c_min: f64,
        c_max: f64,
    },
    /// A Mamdani FIS file (relative to the scenario) and which corner signal feeds each
    /// of its inputs, by input name.
    Fuzzy {
        file: String,
        inputs: BTreeMap<String, String>,
        /// Input scaling gains by FIS input name (the FIS sees gain × signal); default 1.
        #[serde(default)]
        input_gains: BTreeMap<String, f64>,
        /// Output gain: f_d = output_gain × FIS output (default 1).
        #[serde(default)]
        output_gain: Option<f64>,
    },
}

impl Default for ControlSpec {
    fn default() -> Self {
        ControlSpec::Passive {}
    }
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Simulated time (s).
    pub duration: f64,
    /// Output samples per second (Hz). Default 1000.
    #[serde(default)]
    pub output_rate: Option<f64>,
    /// The integrator (default DOPRI5).
    #[serde(default)]
    pub integrator: Integrator,
    /// RK4 step (s). Default 1e-4.
    #[serde(default)]
    pub step: Option<f64>,
    #[serde(default)]
    pub rtol: Option<f64>,
    #[serde(default)]
    pub atol: Option<f64>,
    #[serde(default)]
    pub max_step: Option<f64>,
}

/// `road.tracks`: whether the random parts of a two-track `profile` are the same on both
/// tracks (`identical`, the default) or drawn separately (`independent`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Tracks {
    #[default]
    Identical,
    Independent,
}

/// `control.command` of a semi-active controller (`control::CommandLaw`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CommandLawName {
    /// Clipped-optimal (Dyke et al. 1996).
    ClippedOptimal,
    /// Two-state on-off.
    OnOff,
    /// Inverse damper model, by bisection over the command range.
    InverseModel,
}

impl CommandLawName {
    /// The name scenario files use (and the controller's name shows).
    pub fn as_str(self) -> &'static str {
        match self {
            CommandLawName::ClippedOptimal => "clipped-optimal",
            CommandLawName::OnOff => "on-off",
            CommandLawName::InverseModel => "inverse-model",
        }
    }
}

/// `simulation.integrator` (docs/scenarios.md, "Integrators").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Dormand–Prince 5(4), adaptive (default).
    #[default]
    Dopri5,
    /// ROS34PW2, linearly implicit, for stiff models.
    Rosenbrock,
    /// Classical RK4 at a fixed `step`.
    Rk4,
}
