//! The description of a vehicle: topology, body, corners, seat, anti-roll bars.

use crate::element::{Actuator, DamperElement, LinearSpring};
use crate::road::Side;
use crate::TimeTable;
use std::sync::Arc;

/// Standard gravity g_n in m/s² (ISO 80000-3).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Which rigid-body motions and corners a model has (one template: a rigid body on N
/// corners with small-angle kinematics). Scenario files name it in kebab case
/// (`vehicle.topology = "half-pitch"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Topology {
    /// 2 DOF: body heave + one wheel (corner `wheel`).
    Quarter,
    /// 4 DOF: heave, pitch + front and rear wheels (the "bicycle" model).
    HalfPitch,
    /// 4 DOF: heave, roll + left and right wheels of one axle.
    HalfRoll,
    /// 7 DOF: heave, pitch, roll + four wheels `fl fr rl rr`.
    Full,
    /// 8 DOF: the full car plus a driver seat (seat heave).
    FullSeat,
}

impl Topology {
    /// Name used in scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            Topology::Quarter => "quarter",
            Topology::HalfPitch => "half-pitch",
            Topology::HalfRoll => "half-roll",
            Topology::Full => "full",
            Topology::FullSeat => "full-seat",
        }
    }
    /// All names, for error messages.
    pub const NAMES: [&'static str; 5] =
        ["quarter", "half-pitch", "half-roll", "full", "full-seat"];

    pub fn from_name(s: &str) -> Option<Self> {
        Some(match s {
            "quarter" => Topology::Quarter,
            "half-pitch" => Topology::HalfPitch,
            "half-roll" => Topology::HalfRoll,
            "full" => Topology::Full,
            "full-seat" => Topology::FullSeat,
            _ => return None,
        })
    }
    /// Corner ids in model order (docs/outputs.md).
    pub fn corner_ids(&self) -> &'static [&'static str] {
        match self {
            Topology::Quarter => &["wheel"],
            Topology::HalfPitch => &["front", "rear"],
            Topology::HalfRoll => &["left", "right"],
            Topology::Full | Topology::FullSeat => &["fl", "fr", "rl", "rr"],
        }
    }
    pub fn has_pitch(&self) -> bool {
        matches!(
            self,
            Topology::HalfPitch | Topology::Full | Topology::FullSeat
        )
    }
    pub fn has_roll(&self) -> bool {
        matches!(
            self,
            Topology::HalfRoll | Topology::Full | Topology::FullSeat
        )
    }
    pub fn has_seat(&self) -> bool {
        matches!(self, Topology::FullSeat)
    }
}

/// Sprung mass (kg) and its principal inertias about the CG (kg·m²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub mass: f64,
    /// I_yy about the lateral axis through the CG (used when the model pitches).
    pub pitch_inertia: f64,
    /// I_xx about the longitudinal axis through the CG (used when the model rolls).
    pub roll_inertia: f64,
}

/// Tyre as a point-contact linear spring k_t (N/m) and damper c_t (N·s/m). With
/// `lift_off` the contact force cannot pull: F_contact = max(0, F_static + F_dyn).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tire {
    pub stiffness: f64,
    pub damping: f64,
    pub lift_off: bool,
}

/// One corner: unsprung mass, tyre and suspension elements in parallel, at (x, y) from
/// the CG (m; x forward, y left).
#[derive(Debug, Clone)]
pub struct Corner {
    pub id: String,
    pub x: f64,
    pub y: f64,
    pub unsprung_mass: f64,
    pub tire: Tire,
    pub spring: Option<LinearSpring>,
    pub damper: Option<Arc<dyn DamperElement>>,
    pub actuator: Option<Actuator>,
    /// McPherson kinematics (quarter car only): the spring and damper act along the
    /// strut and the wheel moves on the control arm (vehicle/mcpherson.rs).
    pub mcpherson: Option<super::mcpherson::McPherson>,
}

impl Corner {
    /// The road track this corner's wheel runs on (y > 0 left, y < 0 right, y = 0 left).
    pub fn side(&self) -> Side {
        if self.y < 0.0 {
            Side::Right
        } else {
            Side::Left
        }
    }
}

/// Driver seat: mass (kg) on a spring (N/m) and damper (N·s/m) mounted on the body at
/// (x, y) from the CG (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seat {
    pub mass: f64,
    pub stiffness: f64,
    pub damping: f64,
    pub x: f64,
    pub y: f64,
}

/// Anti-roll bar between two corners of an axle, as an equivalent vertical rate at the
/// wheels k_arb (N/m): F_body,left = −k_arb (Δ_left − Δ_right), F_body,right = −F_body,left.
/// A bar of torsional rate k_φ (N·m/rad) on a track t has k_arb = k_φ / t².
#[derive(Debug, Clone, PartialEq)]
pub struct AntiRollBar {
    pub left: usize,
    pub right: usize,
    pub stiffness: f64,
    /// The key it was given at (e.g. `vehicle.anti_roll_bar.front`), named by errors.
    pub key: String,
}

/// External loads on the body (time tables): heave force (N, up positive), pitch moment
/// (N·m, nose-up positive), roll moment (N·m, left-side-up positive). Braking at
/// deceleration a gives a nose-down moment −m·a·h_cg, cornering a roll moment.
#[derive(Debug, Clone, Default)]
pub struct Loads {
    pub heave_force: Option<TimeTable>,
    pub pitch_moment: Option<TimeTable>,
    pub roll_moment: Option<TimeTable>,
}

/// A whole vehicle.
#[derive(Debug, Clone)]
pub struct Vehicle {
    pub topology: Topology,
    pub body: Body,
    pub corners: Vec<Corner>,
    pub seat: Option<Seat>,
    pub anti_roll_bars: Vec<AntiRollBar>,
    /// Gravitational acceleration in m/s² (for static loads only).
    pub gravity: f64,
}
