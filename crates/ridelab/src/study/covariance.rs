//! The covariance analysis of a scenario: its linear car on its ISO 8608 road, without a
//! simulation ([`crate::analysis::covariance`]).

use crate::analysis::covariance::{check_rational, covariance as analyse, Covariance, RandomRoad};
use crate::error::{Error, Result};
use crate::road::iso8608::Iso8608Settings;
use crate::scenario::build::iso8608_part;
use crate::scenario::schema::{ControlSpec, ProfileSpec, SpeedSpec, Tracks};
use crate::scenario::Scenario;

/// The one ISO 8608 part of a track's profile list at `path`.
fn track_settings(list: Option<&Vec<ProfileSpec>>, path: &str) -> Result<Iso8608Settings> {
    let need = || {
        Error::invalid(
            path,
            "the covariance analysis needs exactly one `iso8608` profile part on each track \
             (a deterministic part such as a bump or a CSV road has no stationary statistics)",
        )
    };
    match list.map(Vec::as_slice) {
        Some([p @ ProfileSpec::Iso8608 { .. }]) => {
            let part = format!("{path}[0]");
            let set = iso8608_part(p, &part)?;
            check_rational(&set).map_err(|e| e.within(&part))?;
            Ok(set)
        }
        _ => Err(need()),
    }
}

/// The scenario's road as the analysis sees it: constant `road.speed`, one ISO 8608 part
/// per track (`road.profile` with `road.tracks`, or `road.left` and `road.right`). The
/// fade-in is not part of it: the analysis is of the stationary response.
pub fn random_road(s: &Scenario) -> Result<RandomRoad> {
    let spec = &s.spec.road;
    let speed = match &spec.speed {
        SpeedSpec::Constant(v) => *v,
        SpeedSpec::Table(_) => {
            return Err(Error::invalid(
                "road.speed",
                "the covariance analysis needs a constant speed (a number in m/s), not a table",
            ))
        }
    };
    match (&spec.profile, &spec.left, &spec.right) {
        (Some(p), None, None) => {
            let set = track_settings(Some(p), "road.profile")?;
            let independent = spec.tracks == Some(Tracks::Independent);
            Ok(RandomRoad {
                speed,
                left: set,
                right: independent.then_some(set),
            })
        }
        (None, l, r) => Ok(RandomRoad {
            speed,
            left: track_settings(l.as_ref(), "road.left")?,
            right: Some(track_settings(r.as_ref(), "road.right")?),
        }),
        _ => Err(Error::invalid(
            "road.profile",
            "give either road.profile (both tracks) or road.left / road.right, not both",
        )),
    }
}

/// The stationary r.m.s. of every channel of a passive linear scenario on its random road,
/// Padé order `pade_order` for the wheelbase delay.
///
/// Errors (key paths): `control.type` other than passive (a controller's closed loop is
/// not analysed), `loads` given, the road's (see [`random_road`]) and the analysis' own
/// (a nonlinear model: `vehicle`; `pade_order`).
pub fn covariance(s: &Scenario, pade_order: usize) -> Result<Covariance> {
    if !matches!(s.spec.control, ControlSpec::Passive {}) {
        return Err(Error::invalid(
            "control.type",
            "the covariance analysis is of the passive car; allowed: passive (no [control] \
             section). Run a Monte Carlo batch for a controlled car",
        ));
    }
    let loads = &s.spec.loads;
    if loads.heave_force.is_some() || loads.pitch_moment.is_some() || loads.roll_moment.is_some() {
        return Err(Error::invalid(
            "loads",
            "the covariance analysis is of the road excitation alone; remove [loads]",
        ));
    }
    let road = random_road(s)?;
    analyse(&s.model, &road, pade_order)
}
