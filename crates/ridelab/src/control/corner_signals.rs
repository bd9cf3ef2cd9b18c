//! The per-corner measurements semi-active laws use, resolved by channel name.

use crate::error::{Error, Result};
use crate::sim::Channel;

/// Channel indices of one corner's measurements.
#[derive(Debug, Clone)]
pub struct CornerChannels {
    pub id: String,
    travel: usize,
    travel_vel: usize,
    body_vel: usize,
    wheel_vel: usize,
    body_acc: usize,
    damper_force: usize,
    /// Internal damper states `<c>.damper.<s>`, in element order (for inverse models).
    pub damper_states: Vec<usize>,
}

/// What a semi-active law sees at one corner, SI units. `damper_force` has the sign of a
/// passive damper's c·Δ̇ (it is the negative of the recorded `<c>.damper_force`, which is
/// the force on the body), so a dissipative damper has `damper_force · travel_vel ≥ 0`.
#[derive(Debug, Clone, Copy, Default)]
pub struct CornerSignals {
    pub travel: f64,
    pub travel_vel: f64,
    pub body_vel: f64,
    pub wheel_vel: f64,
    pub body_acc: f64,
    pub damper_force: f64,
}

fn find(channels: &[Channel], name: &str, by: &str) -> Result<usize> {
    channels.iter().position(|c| c.name == name).ok_or_else(|| {
        Error::invalid(
            "control",
            format!("the {by} controller needs channel `{name}`, which this vehicle does not have (does the corner have a damper?)"),
        )
    })
}

impl CornerChannels {
    /// Resolves the channels of corner `id`; `by` names the controller in errors.
    pub fn bind(channels: &[Channel], id: &str, by: &str) -> Result<Self> {
        let prefix = format!("{id}.damper.");
        Ok(Self {
            id: id.to_string(),
            travel: find(channels, &format!("{id}.travel"), by)?,
            travel_vel: find(channels, &format!("{id}.travel_vel"), by)?,
            body_vel: find(channels, &format!("{id}.body_vel"), by)?,
            wheel_vel: find(channels, &format!("{id}.wheel_vel"), by)?,
            body_acc: find(channels, &format!("{id}.body_acc"), by)?,
            damper_force: find(channels, &format!("{id}.damper_force"), by)?,
            damper_states: channels
                .iter()
                .enumerate()
                .filter(|(_, c)| c.name.starts_with(&prefix))
                .map(|(k, _)| k)
                .collect(),
        })
    }

    /// Every channel index this corner reads: its signals, and with `damper_states` the
    /// damper's internal states (read only by an inverse damper model).
    pub fn indices(&self, damper_states: bool) -> Vec<usize> {
        let mut v = vec![
            self.travel,
            self.travel_vel,
            self.body_vel,
            self.wheel_vel,
            self.body_acc,
            self.damper_force,
        ];
        if damper_states {
            v.extend(&self.damper_states);
        }
        v
    }

    pub fn read(&self, y: &[f64]) -> CornerSignals {
        CornerSignals {
            travel: y[self.travel],
            travel_vel: y[self.travel_vel],
            body_vel: y[self.body_vel],
            wheel_vel: y[self.wheel_vel],
            body_acc: y[self.body_acc],
            damper_force: -y[self.damper_force],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damper_force_is_read_with_the_sign_of_c_times_velocity() {
        let names = [
            "q.travel",
            "q.travel_vel",
            "q.body_vel",
            "q.wheel_vel",
            "q.body_acc",
            "q.damper_force",
        ];
        let ch: Vec<Channel> = names.iter().map(|n| Channel::new(*n, "", "")).collect();
        let b = CornerChannels::bind(&ch, "q", "test").expect("bind");
        // A passive damper c = 1000 N·s/m extending at 0.2 m/s pulls the body down:
        // the recorded force on the body is −200 N, the law sees +200 N (c·Δ̇).
        let s = b.read(&[0.01, 0.2, 0.3, 0.1, 0.0, -200.0]);
        assert_eq!(s.damper_force, 200.0);
        assert!(s.damper_force * s.travel_vel > 0.0);
        assert!(CornerChannels::bind(&ch, "x", "test").is_err());
    }
}
