//! The variables a co-simulation unit (an FMU) exposes, numbered once: what
//! `modelDescription.xml` lists and what an instance's get and set calls address by value
//! reference. Built from a scenario the same way when the FMU is written and when it is
//! instantiated, so the two agree by construction (and the GUID checks it).

use crate::control::{Controller, Reads};
use crate::error::{Error, Result};
use crate::scenario::{path, Scenario};
use crate::sim::Plant;
use toml::Value;

/// What a unit is: the vehicle without its controller, or a controller alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnitKind {
    Plant,
    Controller,
}

impl UnitKind {
    pub fn as_str(self) -> &'static str {
        match self {
            UnitKind::Plant => "plant",
            UnitKind::Controller => "controller",
        }
    }
}

/// FMI causality of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Settable before initialisation (`initial = "exact"`, `variability = "fixed"`).
    Parameter,
    /// Set by the master between communication points.
    Input,
    /// Computed by the unit.
    Output,
}

/// FMI type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueType {
    Real,
    Integer,
    Boolean,
}

/// What a variable is to the unit.
#[derive(Debug, Clone, PartialEq)]
pub enum Role {
    /// Plant output / controller input: the plant channel with this index.
    Channel(usize),
    /// Plant output / controller input: the plant state with this index.
    State(usize),
    /// Plant input: road height (m) under the wheel of this corner index.
    RoadHeight(usize),
    /// Plant input: road height rate (m/s) under the wheel of this corner index.
    RoadRate(usize),
    /// Plant input / controller output: the plant command with this index.
    Command(usize),
    /// A scenario value by parameter path (`vehicle.body.mass`).
    Parameter(String),
    /// Plant parameter `road.embedded`: drive on the scenario's own road, not the inputs.
    RoadEmbedded,
}

/// One variable. Its value reference is its index in [`Interface::variables`].
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub causality: Causality,
    pub value_type: ValueType,
    /// SI unit ("" for none).
    pub unit: String,
    pub description: String,
    /// Start value of inputs and parameters (Booleans as 0 / 1).
    pub start: f64,
    pub role: Role,
}

impl Variable {
    /// Whether this is a command (a plant input or a controller output).
    pub fn role_is_command(&self) -> bool {
        matches!(self.role, Role::Command(_))
    }
}

/// Every variable of a unit, with the GUID that identifies this interface.
#[derive(Debug, Clone)]
pub struct Interface {
    pub kind: UnitKind,
    pub variables: Vec<Variable>,
    pub guid: String,
}

/// The name of state `s` among a unit's variables: `state.<name>` (channel names and
/// state names overlap, e.g. `fl.damper.z`).
pub fn state_variable_name(s: &str) -> String {
    format!("state.{s}")
}

impl Interface {
    /// The plant unit of a scenario: every channel and every state as outputs; road
    /// height and rate under each wheel and every command as inputs (`input.<name>`);
    /// every number of the scenario's `vehicle`, `road` and `loads` tables as a parameter
    /// by its path; the integrator's tolerances and step limits that the scenario gives
    /// (`simulation.rtol`, `atol`, `max_step`, `step`); and `road.embedded`.
    pub fn plant(s: &Scenario, tree: &Value) -> Self {
        let model = &s.model;
        let mut v = Vec::new();
        push_plant_outputs(&mut v, model);
        for (i, c) in model.vehicle.corners.iter().enumerate() {
            v.push(input(
                format!("input.{}.road", c.id),
                "m",
                format!("road height under the {} tyre, up positive", c.id),
                Role::RoadHeight(i),
            ));
            v.push(input(
                format!("input.{}.road_rate", c.id),
                "m/s",
                format!(
                    "road height rate under the {} tyre (between communication points the height follows height + rate (t - t_c))",
                    c.id
                ),
                Role::RoadRate(i),
            ));
        }
        for (k, name) in model.command_names().iter().enumerate() {
            let unit = channel_unit(model, name);
            v.push(input(
                format!("input.{name}"),
                &unit,
                format!("{name}, held between communication points"),
                Role::Command(k),
            ));
        }
        push_parameters(&mut v, tree, &["vehicle", "road", "loads", "seed"]);
        push_integrator_parameters(&mut v, tree);
        v.push(Variable {
            name: "road.embedded".into(),
            causality: Causality::Parameter,
            value_type: ValueType::Boolean,
            unit: String::new(),
            description: "drive on the scenario's own road instead of the road inputs".into(),
            start: 0.0,
            role: Role::RoadEmbedded,
        });
        Self::finish(UnitKind::Plant, v, tree)
    }

    /// The controller unit of a scenario with its bound controller: the channels and
    /// states it reads as inputs (named as the plant unit's outputs, so that a master
    /// connects them by name; everything when the controller does not say what it
    /// reads), its commands as outputs, and every number of `control` and `design` as a
    /// parameter.
    pub fn controller(s: &Scenario, c: &dyn Controller, tree: &Value) -> Self {
        let model = &s.model;
        let reads = c.reads().unwrap_or_else(|| {
            Reads::new(
                (0..model.channels().len()).collect(),
                (0..model.state_names().len()).collect(),
            )
        });
        let mut v = Vec::new();
        for &j in &reads.channels {
            let ch = &model.channels()[j];
            v.push(input(
                ch.name.clone(),
                &ch.unit,
                ch.description.clone(),
                Role::Channel(j),
            ));
        }
        for &j in &reads.states {
            let name = &model.state_names()[j];
            v.push(input(
                state_variable_name(name),
                &state_unit(model, j),
                format!("state {name}"),
                Role::State(j),
            ));
        }
        for (k, name) in model.command_names().iter().enumerate() {
            v.push(Variable {
                name: name.clone(),
                causality: Causality::Output,
                value_type: ValueType::Real,
                unit: channel_unit(model, name),
                description: format!("{name} to hold until the next sample"),
                start: 0.0,
                role: Role::Command(k),
            });
        }
        push_parameters(&mut v, tree, &["control", "design"]);
        Self::finish(UnitKind::Controller, v, tree)
    }

    fn finish(kind: UnitKind, variables: Vec<Variable>, tree: &Value) -> Self {
        let mut text = format!("ridelab {}\n{}\n", env!("CARGO_PKG_VERSION"), kind.as_str());
        for x in &variables {
            text.push_str(&format!(
                "{}|{:?}|{:?}|{}|{:?}\n",
                x.name, x.causality, x.value_type, x.unit, x.role
            ));
        }
        text.push_str(&toml::to_string(tree).unwrap_or_default());
        Self {
            kind,
            variables,
            guid: guid(&text),
        }
    }

    /// The variable with value reference `vr`, or an error naming it.
    pub fn variable(&self, vr: u32) -> Result<&Variable> {
        self.variables.get(vr as usize).ok_or_else(|| {
            Error::invalid(
                "value reference",
                format!(
                    "{vr} is not a variable of this unit; allowed: 0 to {}",
                    self.variables.len().saturating_sub(1)
                ),
            )
        })
    }

    /// The variable named `name`.
    pub fn find(&self, name: &str) -> Option<(u32, &Variable)> {
        self.variables
            .iter()
            .enumerate()
            .find(|(_, v)| v.name == name)
            .map(|(k, v)| (k as u32, v))
    }
}

fn input(name: String, unit: &str, description: String, role: Role) -> Variable {
    Variable {
        name,
        causality: Causality::Input,
        value_type: ValueType::Real,
        unit: unit.to_string(),
        description,
        start: 0.0,
        role,
    }
}

/// Every channel, then every state, as outputs.
fn push_plant_outputs(v: &mut Vec<Variable>, model: &crate::vehicle::VehicleModel) {
    for (j, ch) in model.channels().iter().enumerate() {
        v.push(Variable {
            name: ch.name.clone(),
            causality: Causality::Output,
            value_type: ValueType::Real,
            unit: ch.unit.clone(),
            description: ch.description.clone(),
            start: 0.0,
            role: Role::Channel(j),
        });
    }
    for (j, name) in model.state_names().iter().enumerate() {
        v.push(Variable {
            name: state_variable_name(name),
            causality: Causality::Output,
            value_type: ValueType::Real,
            unit: state_unit(model, j),
            description: format!("state {name}"),
            start: 0.0,
            role: Role::State(j),
        });
    }
}

/// The unit of channel `name` ("" if the model has no such channel).
fn channel_unit(model: &crate::vehicle::VehicleModel, name: &str) -> String {
    model
        .channels()
        .iter()
        .find(|c| c.name == name)
        .map_or_else(String::new, |c| c.unit.clone())
}

/// The unit of state `j`: that of the channel of the same name (every state is also
/// recorded as a channel: positions, velocities, element states), else "".
fn state_unit(model: &crate::vehicle::VehicleModel, j: usize) -> String {
    channel_unit(model, &model.state_names()[j])
}

/// Every number under the top-level keys `tops` (floats as Real, integers as Integer),
/// by parameter path, in the tree's (sorted) order. Numbers inside arrays of numbers
/// (tables of time and value) are not parameters; tables inside arrays are
/// (`road.profile[0].height`).
fn push_parameters(v: &mut Vec<Variable>, tree: &Value, tops: &[&str]) {
    let Value::Table(t) = tree else {
        return;
    };
    for (k, child) in t {
        if tops.contains(&k.as_str()) {
            leaves(child, k, v);
        }
    }
}

/// The integrator settings a plant unit exposes as parameters, where the scenario gives
/// them (`simulation.duration` and `output_rate` are the experiment's, not the unit's).
const INTEGRATOR_KEYS: [&str; 4] = ["rtol", "atol", "max_step", "step"];

fn push_integrator_parameters(v: &mut Vec<Variable>, tree: &Value) {
    let Some(Value::Table(sim)) = tree.get("simulation") else {
        return;
    };
    for k in INTEGRATOR_KEYS {
        if let Some(x) = sim.get(k) {
            leaves(x, &format!("simulation.{k}"), v);
        }
    }
}

fn leaves(node: &Value, at: &str, v: &mut Vec<Variable>) {
    let param = |value_type, start| Variable {
        name: at.to_string(),
        causality: Causality::Parameter,
        value_type,
        unit: String::new(),
        description: format!("scenario value {at}"),
        start,
        role: Role::Parameter(at.to_string()),
    };
    match node {
        Value::Float(x) if x.is_finite() => v.push(param(ValueType::Real, *x)),
        // fmi2Integer is 32-bit: a larger integer (a seed above 2^31) is not a parameter.
        Value::Integer(i) if i32::try_from(*i).is_ok() => {
            v.push(param(ValueType::Integer, *i as f64))
        }
        Value::Table(t) => {
            for (k, child) in t {
                let p = format!("{at}.{k}");
                if path::parse(&p).is_ok() {
                    leaves(child, &p, v);
                }
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate() {
                if child.is_table() {
                    leaves(child, &format!("{at}[{i}]"), v);
                }
            }
        }
        _ => {}
    }
}

/// A GUID-shaped digest of `text`: two 64-bit FNV-1a hashes (different offset bases),
/// formatted as {8-4-4-4-12} hex digits.
fn guid(text: &str) -> String {
    let fnv = |basis: u64| {
        let mut h = basis;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        h
    };
    let (a, b) = (fnv(0xcbf2_9ce4_8422_2325), fnv(0x84222325_cbf29ce4));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}
