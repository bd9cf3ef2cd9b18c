//! Binding by name: what a plant offers a controller (its states, output channels and
//! commands, each named), and the resolution of a controller's names to the plant's
//! indices.
//!
//! A controller designed on one model (an LQR gain on the linearised car, a PDC law on a
//! T-S model) carries the state and command names of its design. Binding maps each to
//! the plant's index, so the same design runs on a plant that orders its states
//! differently, and a plant that lacks a name is refused with an [`Error::Binding`] that
//! lists what the controller expected and what the model offers: never a silent
//! misapplication of a gain to the wrong states.

use crate::error::{BindingError, Error, Result};
use crate::sim::{Channel, Plant};

/// The names a plant offers a controller, in the plant's order.
#[derive(Debug, Clone, Copy)]
pub struct Signature<'a> {
    /// State names, in state-vector order (`Plant::state_names`).
    pub states: &'a [String],
    /// Output channels, in `Plant::outputs` order.
    pub channels: &'a [Channel],
    /// Command names, in command-vector order (`Plant::command_names`).
    pub commands: &'a [String],
}

fn binding(
    controller: &str,
    kind: &str,
    missing: Vec<String>,
    undriven: Vec<String>,
    expected: &[String],
    offered: Vec<String>,
) -> Error {
    Error::Binding(Box::new(BindingError {
        controller: controller.to_string(),
        kind: kind.to_string(),
        missing,
        undriven,
        expected: expected.to_vec(),
        offered,
    }))
}

/// Index of each of `wanted` in `offered`; a missing or repeated name is an error.
fn resolve(
    controller: &str,
    kind: &str,
    wanted: &[String],
    offered: &[String],
) -> Result<Vec<usize>> {
    for (k, w) in wanted.iter().enumerate() {
        if wanted[..k].contains(w) {
            return Err(Error::invalid(
                "control",
                format!("the `{controller}` controller names the {kind} `{w}` twice"),
            ));
        }
    }
    let missing: Vec<String> = wanted
        .iter()
        .filter(|w| !offered.contains(w))
        .cloned()
        .collect();
    if !missing.is_empty() {
        return Err(binding(
            controller,
            kind,
            missing,
            Vec::new(),
            wanted,
            offered.to_vec(),
        ));
    }
    Ok(wanted
        .iter()
        .filter_map(|w| offered.iter().position(|o| o == w))
        .collect())
}

impl<'a> Signature<'a> {
    /// The signature of a plant.
    pub fn of(plant: &'a dyn Plant) -> Self {
        Self {
            states: plant.state_names(),
            channels: plant.channels(),
            commands: plant.command_names(),
        }
    }

    /// The plant's state index of each name in `names` (the controller's order).
    pub fn states_named(&self, controller: &str, names: &[String]) -> Result<Vec<usize>> {
        resolve(controller, "state", names, self.states)
    }

    /// The plant's channel index of each name in `names`.
    pub fn channels_named(&self, controller: &str, names: &[String]) -> Result<Vec<usize>> {
        let offered: Vec<String> = self.channels.iter().map(|c| c.name.clone()).collect();
        resolve(controller, "channel", names, &offered)
    }

    /// The plant's command index of each name in `names`. The controller must drive
    /// every command of the plant: a command it leaves out would be held at 0 without
    /// anyone having said so.
    pub fn commands_exactly(&self, controller: &str, names: &[String]) -> Result<Vec<usize>> {
        let idx = resolve(controller, "command", names, self.commands)?;
        let undriven: Vec<String> = self
            .commands
            .iter()
            .filter(|c| !names.contains(c))
            .cloned()
            .collect();
        if !undriven.is_empty() {
            return Err(binding(
                controller,
                "command",
                Vec::new(),
                undriven,
                names,
                self.commands.to_vec(),
            ));
        }
        Ok(idx)
    }

    /// Refuses a plant without commands, for controllers that drive every command the
    /// plant has (PID, neural network): `what` says what the controller needs.
    pub fn require_commands(&self, controller: &str, what: &str) -> Result<()> {
        if self.commands.is_empty() {
            return Err(Error::invalid(
                "control.type",
                format!("{controller} needs {what}"),
            ));
        }
        Ok(())
    }
}

/// A state vector gathered from the plant's order into a design's order.
pub fn gather(x: &[f64], index: &[usize], out: &mut [f64]) {
    for (o, &i) in out.iter_mut().zip(index) {
        *o = x[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn names_resolve_in_any_order_and_missing_ones_are_listed() {
        let states = names(&["a", "b", "c"]);
        let commands = names(&["u1", "u2"]);
        let sig = Signature {
            states: &states,
            channels: &[],
            commands: &commands,
        };
        assert_eq!(
            sig.states_named("lqr", &names(&["c", "a"]))
                .unwrap_or_default(),
            vec![2, 0]
        );
        let e = sig
            .states_named("lqr", &names(&["a", "z_f"]))
            .expect_err("missing");
        let text = e.to_string();
        assert!(text.contains("no state `z_f`"), "{text}");
        assert!(
            text.contains("[a, z_f]") && text.contains("[a, b, c]"),
            "{text}"
        );
        assert!(matches!(e, Error::Binding(ref b) if b.missing == names(&["z_f"])));
        assert_eq!(
            sig.commands_exactly("lqr", &names(&["u2", "u1"]))
                .unwrap_or_default(),
            vec![1, 0]
        );
        let e = sig
            .commands_exactly("lqr", &names(&["u1"]))
            .expect_err("undriven");
        assert!(
            e.to_string()
                .contains("does not drive the model's command `u2`"),
            "{e}"
        );
        assert!(sig.states_named("lqr", &names(&["a", "a"])).is_err());
    }
}
