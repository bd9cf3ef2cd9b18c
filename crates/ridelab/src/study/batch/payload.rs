//! A batch plan that travels: everything a worker on another machine needs to run any of
//! the batch's runs, as one JSON text, without the batch file or the scenario file.
//!
//! It holds the batch spec and the base scenario tree (after presets, `set` and the
//! master seed) as TOML text, so every number goes through TOML's shortest round-trip
//! form and comes back as the same `f64`; the plan is rebuilt and checked as
//! [`BatchPlan::new`] checks it. The plan's fingerprint travels with it: a worker whose
//! ridelab differs (another version gives other results) refuses the payload rather than
//! mixing its rows into the batch. Files the scenario reads at run time (a CSV road)
//! are read on the worker at the path the driver had (docs/distributed.md).

use super::plan::{BatchPlan, BatchSpec};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The payload format's name and version.
pub const FORMAT: &str = "ridelab batch payload 1";

#[derive(Debug, Serialize, Deserialize)]
struct Payload {
    format: String,
    fingerprint: String,
    file: PathBuf,
    scenario_file: PathBuf,
    seed: u64,
    spec: String,
    tree: String,
}

fn bad(message: impl Into<String>) -> Error {
    Error::invalid("payload", message)
}

impl BatchPlan {
    /// This plan as a self-contained JSON text ([`BatchPlan::from_payload`] reads it).
    pub fn to_payload(&self) -> Result<String> {
        let spec = toml::to_string(&self.spec).map_err(|e| bad(e.to_string()))?;
        let tree = toml::to_string(&self.base_tree).map_err(|e| bad(e.to_string()))?;
        serde_json::to_string(&Payload {
            format: FORMAT.into(),
            fingerprint: self.fingerprint(),
            // Absolute, so that a worker with another working directory finds a CSV
            // road where the driver has it (on a shared filesystem).
            file: std::path::absolute(&self.file).unwrap_or_else(|_| self.file.clone()),
            scenario_file: std::path::absolute(&self.scenario_file)
                .unwrap_or_else(|_| self.scenario_file.clone()),
            seed: self.seed,
            spec,
            tree,
        })
        .map_err(|e| bad(e.to_string()))
    }

    /// The plan of a payload, checked as [`BatchPlan::new`] checks a batch file; refused
    /// when its fingerprint is not this build's (another ridelab version or a changed
    /// payload).
    pub fn from_payload(text: &str) -> Result<Self> {
        let p: Payload = serde_json::from_str(text)
            .map_err(|e| bad(format!("not a ridelab batch payload ({e})")))?;
        if p.format != FORMAT {
            return Err(bad(format!(
                "format `{}`; this ridelab reads `{FORMAT}`",
                p.format
            )));
        }
        let spec: BatchSpec = toml::from_str(&p.spec).map_err(|e| bad(e.to_string()))?;
        let tree: toml::Value = toml::from_str(&p.tree).map_err(|e| bad(e.to_string()))?;
        let plan = Self::assemble(spec, &p.file, p.scenario_file, tree, p.seed)?;
        let here = plan.fingerprint();
        if here != p.fingerprint {
            return Err(bad(format!(
                "made for batch {} but reads here as batch {here}: the driver and this worker run different ridelab builds (this one is {}); install the same wheel on every node",
                p.fingerprint,
                env!("CARGO_PKG_VERSION")
            )));
        }
        Ok(plan)
    }
}
