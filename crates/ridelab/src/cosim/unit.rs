//! A co-simulation unit: the life cycle, values and stepping of one FMU instance, in
//! safe Rust (the FFI crate `ridelab-fmu` only translates calls).
//!
//! Life cycle (FMI 2.0 co-simulation, §4.2.4 of the standard): instantiated →
//! (setup experiment) → initialisation mode → step mode → terminated; `reset` returns to
//! instantiated with the start values. Parameters are settable until initialisation
//! ends; inputs at any time before termination. The scenario is rebuilt with the
//! parameters' values when initialisation ends (or earlier, when an output is read in
//! initialisation mode).

use super::controller_run::ControllerRun;
use super::plant_run::PlantRun;
use super::variables::{Causality, Interface, Role, UnitKind, ValueType};
use crate::error::{Error, Result};
use crate::scenario::{path, Scenario};
use std::path::{Path, PathBuf};
use toml::Value;

/// Where a unit is in its life cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    Stepping,
    Terminated,
    /// A step failed (or the library caught a panic): the state is no longer one a step
    /// can continue from; only reads and `reset` are allowed (FMI 2.0.4 §4.2.4).
    Error,
}

enum Engine {
    Plant(Box<PlantRun>),
    Controller(ControllerRun),
}

/// One instance of a plant or controller unit.
pub struct Unit {
    pub interface: Interface,
    tree: Value,
    base_dir: PathBuf,
    name: String,
    /// Current value of every variable's input or parameter (outputs unused).
    values: Vec<f64>,
    /// First derivatives of road inputs given for the current communication step.
    derivs: Vec<Option<f64>>,
    phase: Phase,
    start_time: f64,
    stop_time: Option<f64>,
    /// The master's relative tolerance (`fmi2SetupExperiment`), if it gave one.
    tolerance: Option<f64>,
    engine: Option<Engine>,
}

/// The scenario tree a plant unit runs: the vehicle, road and loads of `tree` with its
/// controller replaced by none (the controller is outside) and its design removed.
pub fn plant_tree(tree: &Value) -> Result<Value> {
    let mut t = tree.clone();
    if let Value::Table(m) = &mut t {
        m.remove("design");
    }
    let mut passive = toml::Table::new();
    passive.insert("type".into(), Value::String("passive".into()));
    path::set(&mut t, "control", Value::Table(passive))?;
    Ok(t)
}

fn sequence(call: &str, message: impl Into<String>) -> Error {
    Error::invalid(call, message)
}

impl Unit {
    /// A unit of `kind` on the scenario tree `tree` (as run: presets merged), whose file
    /// names resolve against `base_dir`. Builds the scenario once to number the
    /// variables.
    pub fn new(kind: UnitKind, tree: &Value, base_dir: &Path, name: &str) -> Result<Self> {
        let tree = match kind {
            UnitKind::Plant => plant_tree(tree)?,
            UnitKind::Controller => tree.clone(),
        };
        let s = Scenario::from_tree(tree.clone(), base_dir, name, &[], 0)?;
        let interface = match kind {
            UnitKind::Plant => Interface::plant(&s, &tree),
            UnitKind::Controller => {
                let mut c = s.controller()?;
                c.bind(&crate::control::Signature::of(&s.model))?;
                Interface::controller(&s, c.as_ref(), &tree)
            }
        };
        let values = interface.variables.iter().map(|v| v.start).collect();
        let derivs = vec![None; interface.variables.len()];
        Ok(Self {
            derivs,
            interface,
            tree,
            base_dir: base_dir.to_path_buf(),
            name: name.to_string(),
            values,
            phase: Phase::Instantiated,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            engine: None,
        })
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The communication time reached (s).
    pub fn time(&self) -> f64 {
        match &self.engine {
            Some(Engine::Plant(p)) => p.t,
            Some(Engine::Controller(c)) => c.t,
            None => self.start_time,
        }
    }

    /// `fmi2SetupExperiment`: the start time and, if given, the stop time (s) and the
    /// relative tolerance. A plant unit builds its road up to the stop time (else the
    /// scenario's duration) and integrates with the master's tolerance as
    /// `simulation.rtol` when it gives one (an adaptive integrator's; RK4 has none).
    pub fn setup_experiment(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<()> {
        if self.phase != Phase::Instantiated {
            return Err(sequence(
                "fmi2SetupExperiment",
                "allowed only after instantiation, before initialisation",
            ));
        }
        if !start.is_finite() {
            return Err(sequence(
                "startTime",
                format!("must be finite, got {start}"),
            ));
        }
        if let Some(t) = stop {
            if !(t.is_finite() && t > start) {
                return Err(sequence(
                    "stopTime",
                    format!("must be finite and after startTime = {start} s, got {t}"),
                ));
            }
        }
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && tol > 0.0 && tol < 1.0) {
                return Err(sequence(
                    "tolerance",
                    format!("must be a number in (0, 1), got {tol}"),
                ));
            }
        }
        self.start_time = start;
        self.stop_time = stop;
        self.tolerance = tolerance;
        self.engine = None;
        Ok(())
    }

    pub fn enter_initialization(&mut self) -> Result<()> {
        if self.phase != Phase::Instantiated {
            return Err(sequence(
                "fmi2EnterInitializationMode",
                "allowed once, after instantiation (call fmi2Reset to start again)",
            ));
        }
        self.phase = Phase::Initialization;
        Ok(())
    }

    pub fn exit_initialization(&mut self) -> Result<()> {
        if self.phase != Phase::Initialization {
            return Err(sequence(
                "fmi2ExitInitializationMode",
                "allowed only in initialisation mode",
            ));
        }
        if self.engine.is_none() {
            self.engine = Some(self.build()?);
        }
        self.phase = Phase::Stepping;
        Ok(())
    }

    pub fn terminate(&mut self) -> Result<()> {
        if self.phase != Phase::Stepping {
            return Err(sequence("fmi2Terminate", "allowed only in step mode"));
        }
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to the state after instantiation, start values restored.
    pub fn reset(&mut self) {
        self.values = self.interface.variables.iter().map(|v| v.start).collect();
        self.derivs.iter_mut().for_each(|d| *d = None);
        self.phase = Phase::Instantiated;
        self.start_time = 0.0;
        self.stop_time = None;
        self.tolerance = None;
        self.engine = None;
    }

    /// Sets variable `vr` (of type `ty`): a parameter before initialisation ends, an input
    /// before termination. Non-finite values are refused.
    pub fn set(&mut self, vr: u32, ty: ValueType, value: f64) -> Result<()> {
        let var = self.interface.variable(vr)?;
        if var.value_type != ty {
            return Err(Error::invalid(
                &var.name,
                format!("is a {:?} variable, set as {ty:?}", var.value_type),
            ));
        }
        if !value.is_finite() {
            return Err(Error::invalid(
                &var.name,
                format!("must be a finite number, got {value}"),
            ));
        }
        match var.causality {
            Causality::Output => {
                return Err(Error::invalid(&var.name, "is an output: it cannot be set"))
            }
            Causality::Parameter => {
                if !matches!(self.phase, Phase::Instantiated | Phase::Initialization) {
                    return Err(Error::invalid(
                        &var.name,
                        "is a parameter: settable only before initialisation ends",
                    ));
                }
                // The scenario is rebuilt with it.
                self.engine = None;
            }
            Causality::Input => {
                if self.phase == Phase::Terminated {
                    return Err(Error::invalid(&var.name, "the unit has terminated"));
                }
                if self.phase == Phase::Error {
                    return Err(Error::invalid(
                        &var.name,
                        "an earlier step failed: only reading values, fmi2Reset and fmi2FreeInstance are allowed",
                    ));
                }
                if let Some(Engine::Plant(p)) = &mut self.engine {
                    p.inputs_changed();
                }
            }
        }
        self.values[vr as usize] = value;
        Ok(())
    }

    /// The value of variable `vr` (of type `ty`). Outputs need the built scenario:
    /// readable from initialisation mode on.
    pub fn get(&mut self, vr: u32, ty: ValueType) -> Result<f64> {
        let var = self.interface.variable(vr)?;
        if var.value_type != ty {
            return Err(Error::invalid(
                &var.name,
                format!("is a {:?} variable, read as {ty:?}", var.value_type),
            ));
        }
        if var.causality != Causality::Output {
            return Ok(self.values[vr as usize]);
        }
        let role = var.role.clone();
        if self.phase == Phase::Instantiated {
            return Err(Error::invalid(
                &self.interface.variables[vr as usize].name,
                "outputs are available from initialisation mode on",
            ));
        }
        if self.engine.is_none() {
            self.engine = Some(self.build()?);
        }
        match &mut self.engine {
            Some(Engine::Plant(p)) => p.output(&role, &self.values, &self.derivs),
            Some(Engine::Controller(c)) => c.output(&role),
            None => Err(sequence("fmi2GetReal", "no model")),
        }
    }

    /// `fmi2DoStep(t, h)`: advances from the communication point `t` (which must be the
    /// time reached) by `h` > 0 s.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        if self.phase == Phase::Error {
            return Err(sequence(
                "fmi2DoStep",
                "an earlier step failed: only reading values, fmi2Reset and fmi2FreeInstance are allowed",
            ));
        }
        if self.phase != Phase::Stepping {
            return Err(sequence(
                "fmi2DoStep",
                "allowed only in step mode (after fmi2ExitInitializationMode)",
            ));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(sequence(
                "communicationStepSize",
                format!("must be a finite number > 0 s, got {h}"),
            ));
        }
        let now = self.time();
        if (t - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(sequence(
                "currentCommunicationPoint",
                format!("is {t} s but the unit is at {now} s"),
            ));
        }
        // The master's time is the clock: steps go from its t to its t + h, so that the
        // unit's time does not drift from a sum of many small steps.
        let r = match &mut self.engine {
            Some(Engine::Plant(p)) => p.step(&mut self.values, &self.derivs, t, h, self.stop_time),
            Some(Engine::Controller(c)) => c.step(&self.values, t, h),
            None => Err(sequence("fmi2DoStep", "no model")),
        };
        // Derivatives belong to the communication point they were given at.
        self.derivs.iter_mut().for_each(|d| *d = None);
        if r.is_err() {
            self.phase = Phase::Error;
        }
        r
    }

    /// Puts the unit in the error phase (the FFI layer calls it after catching a panic).
    pub fn fail(&mut self) {
        self.phase = Phase::Error;
    }

    /// `fmi2SetRealInputDerivatives` of order 1 for a plant unit's road inputs (see
    /// [`super::road_inputs`]). A command's derivative is accepted and not used: commands
    /// are held (a sampled controller's output is piecewise constant, and a master that
    /// interpolates its recorded commands would smear their steps). Any other input, and
    /// any other order, is refused.
    pub fn set_input_derivative(&mut self, vr: u32, order: i32, value: f64) -> Result<()> {
        let var = self.interface.variable(vr)?;
        let road = matches!(var.role, Role::RoadHeight(_) | Role::RoadRate(_));
        let command = var.role_is_command() && self.interface.kind == UnitKind::Plant;
        if !(road || command) {
            return Err(Error::invalid(
                &var.name,
                "takes no input derivative: only a plant unit's inputs are interpolated",
            ));
        }
        if order != 1 {
            return Err(Error::invalid(
                &var.name,
                format!("derivative of order {order}; allowed: 1"),
            ));
        }
        if !value.is_finite() {
            return Err(Error::invalid(
                &var.name,
                format!("derivative must be a finite number, got {value}"),
            ));
        }
        if !matches!(self.phase, Phase::Initialization | Phase::Stepping) {
            return Err(sequence(
                "fmi2SetRealInputDerivatives",
                "allowed in initialisation and step mode",
            ));
        }
        if road {
            self.derivs[vr as usize] = Some(value);
        }
        if let Some(Engine::Plant(p)) = &mut self.engine {
            p.inputs_changed();
        }
        Ok(())
    }

    /// The scenario with the parameters' current values, checked to have the structure
    /// the variables were numbered for, and its engine.
    fn build(&self) -> Result<Engine> {
        let mut overrides = Vec::new();
        let mut embedded = false;
        for (v, &x) in self.interface.variables.iter().zip(&self.values) {
            match &v.role {
                Role::Parameter(p) if x != v.start => {
                    let value = match v.value_type {
                        ValueType::Integer => Value::Integer(x as i64),
                        _ => Value::Float(x),
                    };
                    overrides.push((p.clone(), value));
                }
                Role::RoadEmbedded => embedded = x != 0.0,
                _ => {}
            }
        }
        if self.interface.kind == UnitKind::Plant {
            // The road is built to the stop time; the unit records nothing, so the output
            // rate only has to pass the scenario's checks (two samples).
            // The road over the scenario's duration, so that its random realisation is
            // the native run's; longer only when the experiment goes on beyond it.
            let scenario_duration = match path::get(&self.tree, "simulation.duration")? {
                Some(Value::Float(d)) => *d,
                Some(Value::Integer(d)) => *d as f64,
                _ => 1.0,
            };
            let duration = self
                .stop_time
                .map_or(scenario_duration, |stop| stop.max(scenario_duration));
            overrides.push(("simulation.duration".into(), Value::Float(duration)));
            overrides.push((
                "simulation.output_rate".into(),
                Value::Float(1.0 / duration.max(1e-300)),
            ));
            let rk4 = matches!(
                path::get(&self.tree, "simulation.integrator")?,
                Some(Value::String(m)) if m == "rk4"
            );
            if let (Some(tol), false) = (self.tolerance, rk4) {
                overrides.push(("simulation.rtol".into(), Value::Float(tol)));
            }
        }
        let s = Scenario::from_tree(self.tree.clone(), &self.base_dir, &self.name, &overrides, 0)?;
        let rebuilt = match self.interface.kind {
            UnitKind::Plant => Interface::plant(&s, &plant_tree(&s.tree)?),
            UnitKind::Controller => {
                let mut c = s.controller()?;
                c.bind(&crate::control::Signature::of(&s.model))?;
                Interface::controller(&s, c.as_ref(), &s.tree)
            }
        };
        let names = |i: &Interface| -> Vec<String> {
            i.variables
                .iter()
                .filter(|v| v.causality != Causality::Parameter)
                .map(|v| v.name.clone())
                .collect()
        };
        if names(&rebuilt) != names(&self.interface) {
            return Err(Error::invalid(
                "parameters",
                "the values set change the model's structure (its channels, states or commands): rebuild the FMU from a scenario with them",
            ));
        }
        Ok(match self.interface.kind {
            UnitKind::Plant => Engine::Plant(Box::new(PlantRun::new(
                s,
                &self.interface,
                embedded,
                self.start_time,
            )?)),
            UnitKind::Controller => {
                Engine::Controller(ControllerRun::new(s, &self.interface, self.start_time)?)
            }
        })
    }
}
