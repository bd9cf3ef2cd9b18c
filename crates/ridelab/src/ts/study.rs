//! A T-S study on a vehicle scenario (`[model] type = "vehicle"`,
//! docs/takagi-sugeno.md, "T-S models of a scenario's vehicle"): the vehicle comes from an
//! ordinary scenario file, the test inputs are ordinary road profiles (each replaces the
//! scenario's `road.profile`), and the T-S model is derived from the simulator's own
//! plant (`ts::VehicleTs`), in its state names and order.

use super::validate::envelope;
use super::VehicleTs;
use crate::error::{Error, Result};
use crate::fuzzy::takagi_sugeno::{build, TsModel, TsSystem};
use crate::fuzzy::ts_spec::{
    check_test_name, override_bounds, BoundsSpec, SynthesisSpec, ValidationSpec,
};
use crate::scenario::{read_tree, Scenario};
use crate::sim::Plant;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The study file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleTsSpec {
    pub schema_version: i64,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    pub model: VehicleModelSpec,
    #[serde(default)]
    pub bounds: BoundsSpec,
    pub tests: Vec<VehicleTestSpec>,
    #[serde(default)]
    pub validation: ValidationSpec,
    /// Source study 000's simplified T-S model, validated as its own cases
    /// (`<test>-paper`).
    #[serde(default)]
    pub paper_variant: Option<PaperVariantSpec>,
    /// `ts synthesize`: the PDC design (`study::ts_synthesize`).
    #[serde(default)]
    pub synthesis: Option<SynthesisSpec>,
}

/// `[paper_variant]`: the T-S model of a variant of the scenario's vehicle, as source
/// study 000 simplified it (Félix-Herrán et al., §1.5): no coil lag (the commanded
/// current acts at once, `VehicleTs::without_coil_lag`) and changed Bouc-Wen constants,
/// given as scenario overrides. Its sectors come from the envelope of its premises along
/// the nonlinear vehicle's motion.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperVariantSpec {
    /// Keep the coil lag (default false: the paper's model has none).
    #[serde(default)]
    pub coil_lag: bool,
    /// Scenario overrides for the variant's vehicle, key path → value (e.g.
    /// `"vehicle.corner_defaults.damper.gamma" = 1.5e5`).
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
}

/// The paper variant loaded: its T-S model (sectors set) and vertex systems.
pub struct PaperVariant {
    pub model: VehicleTs,
    pub system: TsSystem,
}

/// `[model]`: `type = "vehicle"`, the scenario file (relative to the study file) and
/// the operating command the T-S model is written about: one value for every command,
/// or one per command name (`{ "front.command" = 0.965, … }`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleModelSpec {
    #[serde(rename = "type")]
    pub kind: String,
    pub scenario: String,
    pub operating_command: OperatingCommand,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum OperatingCommand {
    All(f64),
    ByName(BTreeMap<String, f64>),
}

/// `[[tests]]`: a name and the road profile of that test (any `road.profile` table).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleTestSpec {
    pub name: String,
    pub profile: toml::Value,
}

/// The study loaded: one scenario per test (the vehicle on that test's road), the
/// operating command, the sectors from the envelope (then `bounds.given`), and the T-S
/// model with its vertex systems.
pub struct VehicleTsStudy {
    pub spec: VehicleTsSpec,
    pub cases: Vec<(String, Scenario)>,
    pub command0: Vec<f64>,
    pub bounds: Vec<(f64, f64)>,
    pub model: VehicleTs,
    pub system: TsSystem,
    /// `[paper_variant]`, when the file has one.
    pub paper: Option<PaperVariant>,
    /// Per vehicle state, max |x − x*| along the nonlinear test runs (the envelope's).
    pub state_peaks: Vec<f64>,
    /// The study tree as read (overrides applied): where a failed validation run looks
    /// for its likely cause ([`crate::scenario::suspect`]).
    pub tree: toml::Value,
}

/// Whether a study tree is a vehicle study (`[model] type = "vehicle"`).
pub fn is_vehicle_study(tree: &toml::Value) -> bool {
    tree.get("model")
        .and_then(|m| m.get("type"))
        .and_then(|t| t.as_str())
        == Some("vehicle")
}

impl VehicleTsStudy {
    /// Reads the study tree of `file`: every error names its key path (scenario errors
    /// are located in the scenario file, under the test that set the road).
    pub fn load(tree: toml::Value, file: &Path) -> Result<Self> {
        let spec: VehicleTsSpec = crate::scenario::deserialize_located(tree.clone())?;
        if spec.schema_version != 1 {
            return Err(Error::invalid("schema_version", "unsupported; allowed: 1"));
        }
        if let Some(syn) = &spec.synthesis {
            syn.validate()?;
        }
        if spec.tests.is_empty() {
            return Err(Error::invalid("tests", "needs at least one test input"));
        }
        let v = &spec.validation;
        v.check()?;
        let scen_file = crate::study::beside(file, &spec.model.scenario);
        let sf = scen_file.display().to_string();
        let base_tree = read_tree(&scen_file).map_err(|e| e.in_file(&sf))?;
        let base_dir = scen_file
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let mut cases = Vec::new();
        let mut seen: Vec<(String, ())> = Vec::new();
        for (k, t) in spec.tests.iter().enumerate() {
            let p = format!("tests[{k}]");
            check_test_name(&p, &t.name, &seen)?;
            seen.push((t.name.clone(), ()));
            let overrides = vec![("road.profile".to_string(), t.profile.clone())];
            let s = Scenario::from_tree(base_tree.clone(), &base_dir, &t.name, &overrides, 0)
                .map_err(|e| e.in_file(&format!("{sf} (test `{}`)", t.name)))?;
            cases.push((t.name.clone(), s));
        }
        let model0 = &cases[0].1.model;
        let command0: Vec<f64> = match &spec.model.operating_command {
            OperatingCommand::All(v) => vec![*v; model0.n_commands()],
            OperatingCommand::ByName(m) => {
                for name in m.keys() {
                    if !model0.command_names().contains(name) {
                        return Err(Error::invalid(
                            format!("model.operating_command.\"{name}\""),
                            format!(
                                "unknown command; allowed: {}",
                                model0.command_names().join(", ")
                            ),
                        ));
                    }
                }
                model0
                    .command_names()
                    .iter()
                    .map(|c| {
                        m.get(c).copied().ok_or_else(|| {
                            Error::invalid("model.operating_command", format!("missing `{c}`"))
                        })
                    })
                    .collect::<Result<_>>()?
            }
        };
        let models: Vec<&crate::vehicle::VehicleModel> =
            cases.iter().map(|(_, s)| &s.model).collect();
        let model = VehicleTs::new(model0, &command0).map_err(|e| e.within("model"))?;
        // The paper variant's model (its sectors come from the same runs below).
        let paper = match &spec.paper_variant {
            None => None,
            Some(p) => {
                let mut overrides: Vec<(String, toml::Value)> =
                    p.set.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
                overrides.push(("road.profile".into(), spec.tests[0].profile.clone()));
                let s = Scenario::from_tree(base_tree.clone(), &base_dir, "paper", &overrides, 0)
                    .map_err(|e| e.in_file(&format!("{sf} (paper_variant.set)")))?;
                let mut ts =
                    VehicleTs::new(&s.model, &command0).map_err(|e| e.within("paper_variant"))?;
                if !p.coil_lag {
                    ts = ts
                        .without_coil_lag()
                        .map_err(|e| e.within("paper_variant"))?;
                }
                Some(ts)
            }
        };
        let mut ts_models = vec![&model];
        ts_models.extend(paper.as_ref());
        let env = envelope(
            &models,
            &ts_models,
            &command0,
            v.duration,
            spec.bounds.margin,
        )
        .map_err(|e| crate::scenario::suspect::likely_cause(e, &[&tree]))?;
        let mut bounds = env.bounds[0].clone();
        let names: Vec<String> = model.premises().into_iter().map(|p| p.name).collect();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        override_bounds(&refs, &mut bounds, &spec.bounds.given, "bounds.given")?;
        let model = model.with_bounds(&bounds)?;
        let system = build(&model)?;
        let paper = match paper {
            None => None,
            Some(ts) => {
                let model = ts.with_bounds(&env.bounds[1])?;
                let system = build(&model)?;
                Some(PaperVariant { model, system })
            }
        };
        Ok(Self {
            spec,
            cases,
            command0,
            bounds,
            model,
            system,
            paper,
            state_peaks: env.state_peaks,
            tree,
        })
    }
}
