//! A fuzzy inference system as a desired-force law (source study 001's controller).

use super::corner_signals::CornerSignals;
use super::semi_active::DesiredForce;
use crate::error::{Error, Result};
use crate::fuzzy::Fis;

/// Which corner signal feeds a FIS input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    Travel,
    TravelVel,
    BodyVel,
    WheelVel,
    BodyAcc,
}

impl Signal {
    pub const NAMES: [&'static str; 5] =
        ["travel", "travel_vel", "body_vel", "wheel_vel", "body_acc"];

    pub fn from_name(s: &str) -> Option<Self> {
        Some(match s {
            "travel" => Signal::Travel,
            "travel_vel" => Signal::TravelVel,
            "body_vel" => Signal::BodyVel,
            "wheel_vel" => Signal::WheelVel,
            "body_acc" => Signal::BodyAcc,
            _ => return None,
        })
    }

    fn read(&self, s: &CornerSignals) -> f64 {
        match self {
            Signal::Travel => s.travel,
            Signal::TravelVel => s.travel_vel,
            Signal::BodyVel => s.body_vel,
            Signal::WheelVel => s.wheel_vel,
            Signal::BodyAcc => s.body_acc,
        }
    }
}

/// f_d = FIS(signals)[0]: the FIS's first output is the desired damper force (N, with the
/// sign of a passive damper's c·Δ̇, as study 001's rule table has it). Each corner gets
/// its own copy of the FIS (its evaluation buffers).
#[derive(Debug, Clone)]
pub struct FuzzyLaw {
    fis: Fis,
    feeds: Vec<Signal>,
    /// Input gains (the FIS sees gain × signal) and the output gain, the scaling gains
    /// of a conventional fuzzy controller (K_e, K_ec, K_u).
    gains: Vec<f64>,
    output_gain: f64,
    x: Vec<f64>,
    y: Vec<f64>,
}

impl FuzzyLaw {
    /// `feeds[k]` is the signal for the FIS's k-th input, `gains[k]` its gain.
    pub fn new(
        fis: Fis,
        feeds: Vec<Signal>,
        gains: Vec<f64>,
        output_gain: f64,
        path: &str,
    ) -> Result<Self> {
        if gains.len() != feeds.len() {
            return Err(Error::invalid(path, "one gain per FIS input"));
        }
        let (ni, no) = (fis.input_names().len(), fis.output_names().len());
        if feeds.len() != ni {
            return Err(Error::invalid(
                path,
                format!(
                    "the FIS has {ni} inputs but {} signals are mapped",
                    feeds.len()
                ),
            ));
        }
        if no == 0 {
            return Err(Error::invalid(path, "the FIS has no output"));
        }
        Ok(Self {
            fis,
            x: vec![0.0; ni],
            y: vec![0.0; no],
            feeds,
            gains,
            output_gain,
        })
    }
}

impl DesiredForce for FuzzyLaw {
    fn desired(&mut self, s: &CornerSignals) -> f64 {
        for ((x, f), g) in self.x.iter_mut().zip(&self.feeds).zip(&self.gains) {
            *x = g * f.read(s);
        }
        // Inputs are finite (the Runner stops on non-finite outputs first), so the FIS
        // cannot fail here; a failure would leave the damper at its lowest command.
        match self.fis.eval(&self.x, &mut self.y) {
            Ok(()) => self.output_gain * self.y[0],
            Err(_) => 0.0,
        }
    }
}
