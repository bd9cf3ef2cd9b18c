//! A scenario made self-contained for an FMU's `resources/` folder: the tree as run
//! (presets merged, overrides applied) with every file it names (CSV roads, a fuzzy
//! controller's FIS, a network's weights) copied beside it under `files/` and renamed
//! there, so that the FMU runs wherever it is unpacked.

use crate::error::Result;
use crate::scenario::{path, Scenario};
use std::path::PathBuf;
use toml::Value;

/// The embedded tree and the files to copy: (source path, name under `resources/`).
pub struct Embedded {
    pub tree: Value,
    pub files: Vec<(PathBuf, String)>,
}

/// The parameter paths of the file names a scenario tree holds.
fn file_paths(tree: &Value) -> Vec<String> {
    let mut out = Vec::new();
    for track in ["profile", "left", "right"] {
        let at = format!("road.{track}");
        match path::get(tree, &at).ok().flatten() {
            Some(Value::Table(t)) if t.contains_key("file") => out.push(format!("{at}.file")),
            Some(Value::Array(a)) => {
                for (i, p) in a.iter().enumerate() {
                    if p.get("file").is_some() {
                        out.push(format!("{at}[{i}].file"));
                    }
                }
            }
            _ => {}
        }
    }
    for p in ["control.weights", "control.law.file"] {
        if let Ok(Some(Value::String(_))) = path::get(tree, p) {
            out.push(p.to_string());
        }
    }
    out
}

/// `s`'s tree with its file names rewritten to `files/<k>-<name>` and the files to copy.
pub fn embed(s: &Scenario) -> Result<Embedded> {
    let mut tree = s.tree.clone();
    let mut files = Vec::new();
    for (k, p) in file_paths(&s.tree).into_iter().enumerate() {
        let Some(Value::String(name)) = path::get(&s.tree, &p)? else {
            continue;
        };
        let source = s.base_dir.join(name);
        let base = source
            .file_name()
            .map_or_else(|| "file".to_string(), |n| n.to_string_lossy().to_string());
        let inside = format!("files/{k}-{base}");
        path::set(&mut tree, &p, Value::String(inside.clone()))?;
        files.push((source, inside));
    }
    Ok(Embedded { tree, files })
}

/// The name of the unit file in an FMU's `resources/` folder.
pub const UNIT_FILE: &str = "unit.toml";

/// The unit file: the unit's kind and name, and the scenario tree under `[scenario]`.
pub fn unit_file_text(kind: super::UnitKind, name: &str, tree: &Value) -> Result<String> {
    let mut t = toml::Table::new();
    t.insert("kind".into(), Value::String(kind.as_str().into()));
    t.insert("name".into(), Value::String(name.into()));
    t.insert("scenario".into(), tree.clone());
    toml::to_string(&t).map_err(|e| crate::Error::invalid("scenario", e.to_string()))
}

/// Reads a unit file back: (kind, name, scenario tree).
pub fn read_unit_file(text: &str) -> Result<(super::UnitKind, String, Value)> {
    let v = crate::scenario::parse_text(text)?;
    let kind = match v.get("kind").and_then(Value::as_str) {
        Some("plant") => super::UnitKind::Plant,
        Some("controller") => super::UnitKind::Controller,
        other => {
            return Err(crate::Error::invalid(
                "kind",
                format!("{other:?}; allowed: \"plant\", \"controller\""),
            ))
        }
    };
    let name = v
        .get("name")
        .and_then(Value::as_str)
        .unwrap_or("ridelab")
        .to_string();
    let tree = v
        .get("scenario")
        .filter(|s| s.is_table())
        .cloned()
        .ok_or_else(|| crate::Error::invalid("scenario", "missing table"))?;
    Ok((kind, name, tree))
}
