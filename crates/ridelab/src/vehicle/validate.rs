//! A vehicle validates itself: every physical value finite and in its range, so that a
//! `VehicleModel` built from Rust is refused exactly as one from a scenario file is.
//! Errors name the value by its scenario path (`vehicle.body.mass`,
//! `vehicle.corners.<id>.tire.stiffness`), which is also how a Rust user finds it.

use super::spec::{Body, Corner, Seat, Tire, Topology, Vehicle};
use crate::error::{require_finite, require_non_negative, require_positive, Error, Result};

impl Body {
    /// m > 0; I_yy > 0 where the topology pitches and I_xx > 0 where it rolls (otherwise
    /// unused, and ≥ 0).
    pub fn validate(&self, topology: Topology, path: &str) -> Result<()> {
        require_positive(&format!("{path}.mass"), self.mass)?;
        let inertia = |name: &str, v: f64, used: bool| {
            let at = format!("{path}.{name}");
            if used {
                require_positive(&at, v).map(|_| ())
            } else {
                require_non_negative(&at, v).map(|_| ())
            }
        };
        inertia("pitch_inertia", self.pitch_inertia, topology.has_pitch())?;
        inertia("roll_inertia", self.roll_inertia, topology.has_roll())
    }
}

impl Tire {
    /// k_t > 0, c_t ≥ 0.
    pub fn validate(&self, path: &str) -> Result<()> {
        require_positive(&format!("{path}.stiffness"), self.stiffness)?;
        require_non_negative(&format!("{path}.damping"), self.damping)?;
        Ok(())
    }
}

impl Corner {
    /// Position finite, unsprung mass > 0, and every element valid.
    pub fn validate(&self, path: &str) -> Result<()> {
        require_finite(&format!("{path}.x"), self.x)?;
        require_finite(&format!("{path}.y"), self.y)?;
        require_positive(&format!("{path}.unsprung_mass"), self.unsprung_mass)?;
        self.tire.validate(&format!("{path}.tire"))?;
        if let Some(s) = &self.spring {
            s.validate(&format!("{path}.spring"))?;
        }
        if let Some(d) = &self.damper {
            d.validate(&format!("{path}.damper"))?;
        }
        if let Some(a) = &self.actuator {
            a.validate(&format!("{path}.actuator"))?;
        }
        Ok(())
    }
}

impl Seat {
    /// m > 0, k > 0, c ≥ 0, position finite.
    pub fn validate(&self, path: &str) -> Result<()> {
        require_positive(&format!("{path}.mass"), self.mass)?;
        require_positive(&format!("{path}.stiffness"), self.stiffness)?;
        require_non_negative(&format!("{path}.damping"), self.damping)?;
        require_finite(&format!("{path}.x"), self.x)?;
        require_finite(&format!("{path}.y"), self.y)?;
        Ok(())
    }
}

impl Vehicle {
    /// Checks every value; the first invalid one is returned as [`Error::Invalid`] with
    /// its path under `vehicle.`.
    pub fn validate(&self) -> Result<()> {
        self.body.validate(self.topology, "vehicle.body")?;
        for c in &self.corners {
            c.validate(&format!("vehicle.corners.{}", c.id))?;
        }
        if let Some(s) = &self.seat {
            s.validate("vehicle.seat")?;
        }
        for bar in &self.anti_roll_bars {
            let at = bar.key.as_str();
            require_non_negative(at, bar.stiffness)?;
            let n = self.corners.len();
            if bar.left >= n || bar.right >= n || bar.left == bar.right {
                return Err(Error::invalid(
                    at,
                    format!(
                        "joins corners {} and {}: must be two different corners of the {n}",
                        bar.left, bar.right
                    ),
                ));
            }
        }
        require_positive("vehicle.gravity", self.gravity)?;
        Ok(())
    }
}
