//! Scenario files: parse, expand presets, apply parameter-path overrides, validate with
//! located errors, and build the model, road, controller and run settings.
//!
//! Order of operations (docs/scenarios.md): TOML text → tree → preset merged under
//! `[vehicle]` → overrides applied by path → single profile tables normalised to arrays →
//! typed schema (unknown keys, missing keys and wrong types are errors with their key
//! path) → range checks (each names its key) → models.

pub mod build;
pub mod damper_presets;
pub mod designs;
pub mod path;
pub mod presets;
pub mod schema;
pub mod set;
pub mod suspect;

pub use designs::lqr_design;

use crate::control::Controller;
use crate::error::{Error, Result};
use crate::sim::{OutputSelection, Recording, RunSettings, Runner, SampleSink, SolverStats};
use crate::vehicle::VehicleModel;
use schema::{CornerPartial, CornerSpec, ScenarioSpec, SCHEMA_VERSION};
use std::path::{Path, PathBuf};
use toml::Value;

/// Road length (m) generated behind the front axle's starting point: covers the rear
/// wheels of any vehicle up to 19 m long.
pub const ROAD_LEAD: f64 = 20.0;

/// A scenario ready to run.
pub struct Scenario {
    /// The scenario's name (`name`, or the file stem).
    pub name: String,
    /// The expanded tree (preset merged, overrides applied): "the scenario as run".
    pub tree: Value,
    pub spec: ScenarioSpec,
    pub model: VehicleModel,
    pub settings: RunSettings,
    /// Seed actually used (the scenario's, or 0 when it has none), whether the file gives
    /// one, and whether the road draws random numbers at all.
    pub seed: u64,
    pub uses_random: bool,
    pub seed_given: bool,
    /// The design the controller is built from (LQR, LQG or MPC: gains with their state
    /// and command names and their verification), made once when the scenario is built.
    pub design: Option<crate::design::Design>,
    /// Directory that relative file names (CSV roads) resolve against.
    pub base_dir: PathBuf,
    /// What the time-series files hold (`[output]`: channels and decimation).
    pub output: OutputSelection,
}

/// Parses TOML text into a tree; syntax errors become `Invalid` at path "(syntax)".
pub fn parse_text(text: &str) -> Result<Value> {
    text.parse::<toml::Table>()
        .map(Value::Table)
        .map_err(|e| Error::invalid("(syntax)", syntax_message(text, &e)))
}

/// A TOML syntax error in one line: where (line and column, 1-based), what, and the
/// offending line as written, e.g. ``line 2, column 9: unclosed table, expected `]`
/// (the line reads `[vehicle`)``. toml's own rendering spreads this over a caret layout
/// that does not survive being one line.
fn syntax_message(text: &str, e: &toml::de::Error) -> String {
    let what = e.message().trim().replace('\n', " ");
    let Some(span) = e.span() else {
        return what;
    };
    let at = span.start.min(text.len());
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |k| k + 1);
    let column = text[start..at].chars().count() + 1;
    let source: String = text[start..]
        .lines()
        .next()
        .unwrap_or("")
        .chars()
        .take(120)
        .collect();
    format!("line {line}, column {column}: {what} (the line reads `{source}`)")
}

/// Reads a scenario file into a tree.
pub fn read_tree(file: &Path) -> Result<Value> {
    let text = crate::input::read_text(file).map_err(|message| Error::Io {
        path: file.display().to_string(),
        message,
    })?;
    parse_text(&text)
}

/// Merges the preset named by `vehicle.preset` under the scenario's `[vehicle]`.
pub fn expand_preset(tree: &mut Value) -> Result<()> {
    let Some(name) = path::get(tree, "vehicle.preset")? else {
        return Ok(());
    };
    let name = name
        .as_str()
        .ok_or_else(|| Error::invalid("vehicle.preset", "must be a string"))?
        .to_string();
    let text = presets::preset(&name).ok_or_else(|| {
        Error::invalid(
            "vehicle.preset",
            format!(
                "unknown preset `{name}`; allowed: {}",
                presets::NAMES.join(", ")
            ),
        )
    })?;
    let mut base = parse_text(&text)?;
    if let Some(v) = path::get(tree, "vehicle")? {
        path::merge(&mut base, v);
    }
    path::set(tree, "vehicle", base)
}

/// Merges the damper preset named by `preset` in a damper table under that table (its
/// own keys win). `at` is the table's key path, for errors.
pub fn expand_damper_table(v: &mut Value, at: &str) -> Result<()> {
    let Some(p) = v.get("preset") else {
        return Ok(());
    };
    let name = p
        .as_str()
        .ok_or_else(|| Error::invalid(format!("{at}.preset"), "must be a string"))?
        .to_string();
    let text = damper_presets::preset(&name).ok_or_else(|| {
        Error::invalid(
            format!("{at}.preset"),
            format!(
                "unknown damper preset `{name}`; allowed: {}",
                damper_presets::NAMES.join(", ")
            ),
        )
    })?;
    let mut base = parse_text(text)?;
    path::merge(&mut base, v);
    *v = base;
    Ok(())
}

/// Expands the damper presets of `v` (at path `at`) if it is a damper table, and of every
/// table named `damper` below it.
fn expand_nested_dampers(v: &mut Value, at: &str) -> Result<()> {
    if at == "damper" || at.ends_with(".damper") {
        return expand_damper_table(v, at);
    }
    if let Value::Table(t) = v {
        for (k, child) in t.iter_mut() {
            if child.is_table() {
                expand_nested_dampers(child, &format!("{at}.{k}"))?;
            }
        }
    }
    Ok(())
}

/// Expands damper presets in `vehicle.corner_defaults.damper` and every
/// `vehicle.corners.<id>.damper`.
fn expand_damper_presets(tree: &mut Value) -> Result<()> {
    let Some(Value::Table(vehicle)) = tree.get_mut("vehicle") else {
        return Ok(());
    };
    if let Some(Value::Table(d)) = vehicle.get_mut("corner_defaults") {
        if let Some(t) = d.get_mut("damper") {
            expand_damper_table(t, "vehicle.corner_defaults.damper")?;
        }
    }
    if let Some(Value::Table(cs)) = vehicle.get_mut("corners") {
        for (id, c) in cs.iter_mut() {
            if let Some(t) = c.get_mut("damper") {
                expand_damper_table(t, &format!("vehicle.corners.{id}.damper"))?;
            }
        }
    }
    Ok(())
}

/// Sets `path = value` in the tree (a sweep or comparison override). A table value
/// merges into the table already at that path, by the rules of [`path::merge`] (so a
/// different `type` replaces it whole); any other value replaces what is there.
pub fn apply_override(tree: &mut Value, key: &str, value: Value) -> Result<()> {
    let mut value = value;
    // A damper table naming a preset is complete once expanded: expand it (and any
    // damper table nested in a table value) before it meets the table it replaces,
    // whose `type` it then overrides whole.
    expand_nested_dampers(&mut value, key)?;
    if value.is_table() {
        if let Some(existing) = path::get(tree, key)? {
            if existing.is_table() {
                let mut merged = existing.clone();
                path::merge(&mut merged, &value);
                return path::set(tree, key, merged);
            }
        }
    }
    path::set(tree, key, value)
}

/// Maps a path written against the normalised tree (`road.profile[0].x`) back to what
/// the user wrote (`road.profile.x`).
fn rename(path: &str, renames: &[(String, String)]) -> String {
    for (from, to) in renames {
        if let Some(rest) = path.strip_prefix(from.as_str()) {
            return format!("{to}{rest}");
        }
    }
    path.to_string()
}

/// An error at `vehicle.corners.<id>.KEY` whose value the corner took from
/// `vehicle.corner_defaults` (its own table does not give KEY) is located where the user
/// wrote it, `vehicle.corner_defaults.KEY`, with the corner named in the message. `tree`
/// is the scenario as run (presets expanded, overrides applied).
fn corner_provenance(e: Error, tree: &Value) -> Error {
    let Error::Invalid { path: p, message } = &e else {
        return e;
    };
    let Some((id, key)) = p
        .strip_prefix("vehicle.corners.")
        .and_then(|r| r.split_once('.'))
    else {
        return e;
    };
    let vehicle = tree.get("vehicle");
    let given = |t: Option<&Value>| t.is_some_and(|t| path::get(t, key).ok().flatten().is_some());
    let own = vehicle
        .and_then(|v| v.get("corners"))
        .and_then(|c| c.get(id));
    if given(own) || !given(vehicle.and_then(|v| v.get("corner_defaults"))) {
        return e;
    }
    Error::invalid(
        format!("vehicle.corner_defaults.{key}"),
        format!("{message} (at corner `{id}`)"),
    )
}

/// Applies [`rename`] to the path of an `Invalid` error.
fn rename_err(e: Error, renames: &[(String, String)]) -> Error {
    match e {
        Error::Invalid { path, message } => Error::Invalid {
            path: rename(&path, renames),
            message,
        },
        other => other,
    }
}

/// The name inside the first backticks after `marker`, e.g. "missing field `mass`".
fn quoted_after<'a>(msg: &'a str, marker: &str) -> Option<&'a str> {
    let rest = &msg[msg.find(marker)? + marker.len()..];
    rest.find('`').map(|end| &rest[..end])
}

/// Deserialises any ridelab input tree (scenario, study or sweep file) into `T` with
/// located, one-line errors.
pub fn deserialize_located<T: serde::de::DeserializeOwned>(v: Value) -> Result<T> {
    typed(v, "", &[])
}

/// [`deserialize_located`] of a table found at key `prefix` (e.g. `damper`): errors
/// name `prefix.KEY`, and a damper or vehicle missing its `type` or `topology` is told
/// it could name a preset instead.
pub fn deserialize_located_at<T: serde::de::DeserializeOwned>(v: Value, prefix: &str) -> Result<T> {
    typed(v, prefix, &[])
}

/// What a table missing its `topology` (a vehicle) or `type` (a damper) could have
/// named instead: a preset, which supplies it (a deleted `preset` shows up as the missing
/// field it used to supply).
fn preset_hint(path: &str, raw: &str) -> String {
    if raw.starts_with("missing field `topology`") && path.ends_with("topology") {
        format!(
            "; or name a vehicle `preset` (allowed: {})",
            presets::NAMES.join(", ")
        )
    } else if raw.starts_with("missing field `type`")
        && path
            .strip_suffix(".type")
            .is_some_and(|t| t.ends_with("damper"))
    {
        format!(
            "; or name a damper `preset` (allowed: {})",
            damper_presets::NAMES.join(", ")
        )
    } else {
        String::new()
    }
}

/// For an unknown field inside a table with a `type` tag, the table's path and its type,
/// which the message names (` (the keys of control.type = "constant")`): a key that belongs to
/// another type usually means the `type` is missing or wrong (a sweep's `set.control`
/// without its `type` keeps the scenario's).
fn type_of_parent(tree: &Value, path: &str, raw: &str) -> Option<(String, String)> {
    if !raw.starts_with("unknown field `") {
        return None;
    }
    let (parent, _) = path.rsplit_once('.')?;
    let t = path::get(tree, parent)
        .ok()
        .flatten()?
        .get("type")?
        .as_str()?;
    Some((parent.to_string(), t.to_string()))
}

/// Turns a serde message into one line that says what is allowed, in user terms.
fn tidy_message(raw: &str) -> String {
    let mut msg = raw.lines().next().unwrap_or("").trim().to_string();
    if msg.contains("untagged enum SpeedSpec") {
        return "must be a speed in m/s (a number) or a table { t = [s...], value = [m/s...] }"
            .into();
    }
    if let Some(i) = msg.find(", expected one of ") {
        msg = format!(
            "{}; allowed: {}",
            &msg[..i],
            &msg[i + ", expected one of ".len()..]
        );
    } else if msg.starts_with("unknown") {
        if let Some(i) = msg.find(", expected ") {
            msg = format!(
                "{}; allowed: {}",
                &msg[..i],
                &msg[i + ", expected ".len()..]
            );
        }
    }
    msg.replace("expected f64", "expected a number")
        .replace("expected i64", "expected a whole number")
        .replace("expected u32", "expected a whole number")
}

/// Deserialises a tree with located errors: the key path of the offending value
/// (missing and unknown keys are located at the key itself), one line of message.
fn typed<T: serde::de::DeserializeOwned>(
    v: Value,
    prefix: &str,
    renames: &[(String, String)],
) -> Result<T> {
    let original = v.clone();
    serde_path_to_error::deserialize::<_, T>(v).map_err(|e| {
        let mut p = e.path().to_string();
        if p == "." {
            p.clear();
        }
        let raw = e.into_inner().to_string();
        if let Some(k) = key_inside_tagged_table::<T>(&original, &p, &raw) {
            p = if p.is_empty() { k } else { format!("{p}.{k}") };
        }
        let key =
            quoted_after(&raw, "missing field `").or_else(|| quoted_after(&raw, "unknown field `"));
        if let Some(k) = key {
            let last = p.rsplit('.').next().unwrap_or("");
            if last != k {
                p = if p.is_empty() {
                    k.to_string()
                } else {
                    format!("{p}.{k}")
                };
            }
        }
        let tag = type_of_parent(&original, &p, &raw).map(|(parent, t)| {
            let parent = rename(&parent, renames);
            let parent = if prefix.is_empty() {
                parent
            } else {
                format!("{prefix}.{parent}")
            };
            format!(" (the keys of {parent}.type = \"{t}\")")
        });
        let tag = tag.unwrap_or_default();
        let p = rename(&p, renames);
        let full = match (prefix.is_empty(), p.is_empty()) {
            (true, _) => p,
            (false, true) => prefix.to_string(),
            (false, false) => format!("{prefix}.{p}"),
        };
        Error::invalid(
            full.clone(),
            tidy_message(&raw) + &tag + &preset_hint(&full, &raw),
        )
    })
}

/// serde reads a table with a `type` tag (`road.profile`, `control`, a damper) through a
/// buffer that forgets the keys inside it, so a bad value there is reported at the
/// table (`road.profile[0]: invalid type: string "abc", expected a number`). This finds
/// the key: the one whose removal changes the error (a valid key's removal leaves the
/// same error, the bad key's removes it or turns it into "missing field"). Only on the
/// error path; `None` when the error is not about a value inside a table.
fn key_inside_tagged_table<T: serde::de::DeserializeOwned>(
    tree: &Value,
    at: &str,
    raw: &str,
) -> Option<String> {
    if !(raw.starts_with("invalid type")
        || raw.starts_with("invalid value")
        || raw.starts_with("unknown variant"))
    {
        return None;
    }
    key_whose_removal_changes::<T>(tree, at, at, raw, true)
}

/// The key of the table at `at` whose removal changes the error `raw` (see
/// [`key_inside_tagged_table`]), followed into nested tables, since the buffer forgets
/// every level below the tag (`control.law.input_gains.velocity`, not `control.law`).
/// Only a table with a `type` tag at the first level (`tagged`); any table below it.
/// `reported` is where serde reported the error (the tagged table), `at` the table
/// searched.
fn key_whose_removal_changes<T: serde::de::DeserializeOwned>(
    tree: &Value,
    reported: &str,
    at: &str,
    raw: &str,
    tagged: bool,
) -> Option<String> {
    let here = if at.is_empty() {
        Some(tree)
    } else {
        path::get(tree, at).ok().flatten()
    };
    let Some(Value::Table(table)) = here else {
        return None;
    };
    if tagged && !table.contains_key("type") {
        return None;
    }
    for key in table.keys().filter(|k| k.as_str() != "type") {
        let mut probe = tree.clone();
        let target = if at.is_empty() {
            Some(&mut probe)
        } else {
            path::get_mut(&mut probe, at).ok().flatten()
        };
        if let Some(Value::Table(t)) = target {
            t.remove(key);
        }
        let same = match serde_path_to_error::deserialize::<_, T>(probe) {
            Ok(_) => false,
            Err(e) => {
                let mut p = e.path().to_string();
                if p == "." {
                    p.clear();
                }
                p == reported && e.into_inner().to_string() == raw
            }
        };
        if !same {
            // A key that itself needs quoting cannot be followed by path (it would not
            // parse back); stop at it.
            let simple = key
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            let inner = if at.is_empty() {
                key.clone()
            } else {
                format!("{at}.{key}")
            };
            let deeper = if simple && matches!(table.get(key), Some(Value::Table(_))) {
                key_whose_removal_changes::<T>(tree, reported, &inner, raw, false)
            } else {
                None
            };
            return Some(match deeper {
                Some(d) => format!("{key}.{d}"),
                None => key.clone(),
            });
        }
    }
    None
}

/// A scenario command given another kind of ridelab file (a FIS, a T-S study, a
/// compare, sweep or characterize file) fails on that file's first top-level key; say
/// which command reads it.
fn other_file_kind(e: Error) -> Error {
    let Error::Invalid { path, message } = &e else {
        return e;
    };
    if path.contains('.') || !message.starts_with("unknown field") {
        return e;
    }
    let reader = match path.as_str() {
        "inputs" | "outputs" | "rules" | "rule_table" | "options" => {
            "a fuzzy inference system, read by `ridelab fis eval` and `ridelab fis surface`"
        }
        "model" | "tests" | "bounds" | "validation" | "synthesis" | "paper_variant" => {
            "a T-S study, read by `ridelab ts build | validate | synthesize`"
        }
        "baseline" | "config" => "a comparison, read by `ridelab compare`",
        "scenario" | "parameter" | "mode" | "set" => "a sweep, read by `ridelab sweep`",
        "damper" | "test" => "a damper test, read by `ridelab characterize`",
        _ => return e,
    };
    Error::invalid(
        path.clone(),
        format!("{message}; this file looks like {reader}, not a scenario"),
    )
}

/// Normalises `road.profile` / `road.left` / `road.right` single tables into one-element
/// arrays; returns the renames that map error paths back to what the user wrote.
fn normalise_profiles(tree: &mut Value) -> Vec<(String, String)> {
    let mut renames = Vec::new();
    if let Some(Value::Table(road)) = tree.get_mut("road") {
        for key in ["profile", "left", "right"] {
            if let Some(v) = road.get_mut(key) {
                if v.is_table() {
                    let t = v.clone();
                    *v = Value::Array(vec![t]);
                    renames.push((format!("road.{key}[0]"), format!("road.{key}")));
                }
            }
        }
    }
    renames
}

impl Scenario {
    /// The channels the metrics, plots and PSDs cover: `None` for every channel, the
    /// columns of `output` with `output.metrics = "selected"`.
    pub fn metric_channels(&self) -> Option<&[usize]> {
        (self.spec.output.metrics == Some(schema::MetricsScope::Selected))
            .then_some(&self.output.columns[..])
    }

    /// Loads a scenario file, applying `overrides` (path = value) after the preset.
    pub fn from_file(file: &Path, overrides: &[(String, Value)]) -> Result<Self> {
        let tree = read_tree(file)?;
        let base_dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        let stem = file
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        Self::from_tree(tree, &base_dir, &stem, overrides, 0)
    }

    /// Builds a scenario from a tree. `run_index` selects the random stream (sweeps and
    /// comparisons give each run its own).
    pub fn from_tree(
        mut tree: Value,
        base_dir: &Path,
        default_name: &str,
        overrides: &[(String, Value)],
        run_index: u64,
    ) -> Result<Self> {
        // Damper presets first, so that a damper table naming one carries its `type`
        // when the vehicle preset is merged under it.
        expand_damper_presets(&mut tree)?;
        expand_preset(&mut tree)?;
        for (k, v) in overrides {
            apply_override(&mut tree, k, v.clone())?;
        }
        expand_damper_presets(&mut tree)?;
        match path::get(&tree, "schema_version")? {
            None => {
                return Err(Error::invalid(
                    "schema_version",
                    format!("missing; this ridelab reads schema_version = {SCHEMA_VERSION}"),
                ))
            }
            Some(Value::Integer(v)) if *v == SCHEMA_VERSION => {}
            Some(other) => {
                return Err(Error::invalid(
                    "schema_version",
                    format!("unsupported value {other}; allowed: {SCHEMA_VERSION}"),
                ))
            }
        }
        let as_run = tree.clone();
        let renames = normalise_profiles(&mut tree);
        let spec: ScenarioSpec = typed(tree, "", &renames).map_err(other_file_kind)?;
        let from_defaults = |e: Error| corner_provenance(e, &as_run);
        // Corners: corner_defaults merged under each corner table.
        let ids = spec.vehicle.topology.corner_ids().to_vec();
        let defaults = match &spec.vehicle.corner_defaults {
            Some(d) => Value::try_from(d)
                .map_err(|e| Error::invalid("vehicle.corner_defaults", e.to_string()))?,
            None => Value::Table(Default::default()),
        };
        let mut names: Vec<String> = ids.iter().map(|s| s.to_string()).collect();
        for k in spec.vehicle.corners.keys() {
            if !names.contains(k) {
                names.push(k.clone());
            }
        }
        let mut corners = Vec::new();
        for id in names {
            let mut t = defaults.clone();
            match spec.vehicle.corners.get(&id) {
                Some(own) => path::merge(&mut t, &Value::Table(own.clone())),
                None if spec.vehicle.corner_defaults.is_none() => {
                    return Err(Error::invalid(
                        format!("vehicle.corners.{id}"),
                        "missing corner (give it, or vehicle.corner_defaults)",
                    ))
                }
                None => {}
            }
            let at = format!("vehicle.corners.{id}");
            let _: CornerPartial = typed(t.clone(), &at, &[]).map_err(from_defaults)?;
            let c: CornerSpec = typed(t, &at, &[]).map_err(from_defaults)?;
            corners.push((id, c));
        }
        let vehicle = build::vehicle(&spec.vehicle, &corners).map_err(from_defaults)?;
        let settings = build::settings(&spec.simulation)?;
        let seed = match spec.seed {
            None => 0,
            Some(s) if s >= 0 => s as u64,
            Some(s) => {
                return Err(Error::invalid(
                    "seed",
                    format!("must be a non-negative integer, got {s}"),
                ))
            }
        };
        let uses_random = spec.road.uses_random();
        // Distance span the wheels cover. It does not depend on the vehicle (a fixed
        // ROAD_LEAD metres behind the front axle's start), so that models of different
        // wheelbase compared on one scenario drive over the very same random road.
        let motion = build::motion(&spec.road)?;
        let x_front = vehicle
            .corners
            .iter()
            .map(|c| c.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let x_rear = vehicle
            .corners
            .iter()
            .map(|c| c.x)
            .fold(f64::INFINITY, f64::min);
        let lead = ROAD_LEAD.max(x_front - x_rear + 1.0);
        let range = (
            motion.distance(0.0) - lead,
            motion.distance(settings.duration) + 1.0,
        );
        let mut rng = build::rng(seed, run_index);
        let right_used = vehicle
            .corners
            .iter()
            .any(|c| c.side() == crate::road::Side::Right);
        let road = build::road(&spec.road, base_dir, range, &mut rng, right_used)
            .map_err(|e| rename_err(e, &renames))?;
        let loads = build::loads(&spec.loads)?;
        let model = VehicleModel::new(vehicle, road, loads).map_err(from_defaults)?;
        // The number of output samples is known now: refuse a run too short for its
        // metrics (which used to fail only after the run, and in a compare only after the
        // other configurations had run). Whether the samples fit in memory matters only
        // where they are held ([`Scenario::recorded_samples`]); `ridelab run` streams.
        let samples =
            crate::sim::runner::output_samples(&settings).map_err(|e| e.within("simulation"))?;
        if samples < 2 {
            return Err(Error::invalid(
                "simulation.duration",
                format!(
                    "{} s at {} Hz gives {samples} output sample; allowed: at least 2 (duration ≥ 1 / output_rate)",
                    settings.duration, settings.output_rate
                ),
            ));
        }
        let output = OutputSelection::new(
            crate::sim::Plant::channels(&model),
            spec.output.channels.as_deref(),
            spec.output.decimation,
        )?;
        if let Some(b) = spec.output.max_bytes {
            crate::error::require_positive("output.max_bytes", b)?;
        }
        // The sample count before the design: an LQG filter discretised at a 1e-300 s
        // sample time failed in its Riccati solve, naming no key.
        if let Some(ts) = spec.control.sample_time() {
            crate::sim::runner::controller_samples(ts, settings.duration)
                .map_err(|e| e.within("control"))?;
        }
        let design = designs::controller_design(&spec, &model)?;
        // Build and bind the controller once now, so that bad input (unknown channels,
        // command counts) fails before any run.
        let mut probe = build::controller(
            &spec.control,
            &model.vehicle,
            model.command_index(),
            base_dir,
            design.as_ref(),
            &model.road,
        )?;
        probe.bind(&crate::control::Signature::of(&model))?;
        if let Some(ts) = probe.sample_time() {
            crate::sim::runner::controller_samples(ts, settings.duration)
                .map_err(|e| e.within("control"))?;
        }
        let name = spec
            .name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let seed_given = spec.seed.is_some();
        Ok(Self {
            name,
            tree: as_run,
            spec,
            model,
            settings,
            seed,
            uses_random,
            seed_given,
            design,
            base_dir: base_dir.to_path_buf(),
            output,
        })
    }

    /// The number of output samples a run of this scenario records in memory, refused
    /// (path `simulation.duration`) beyond what a recording may hold
    /// ([`crate::sim::runner::MAX_RECORDED_SAMPLES`], [`crate::sim::runner::MAX_RECORDED_VALUES`]).
    /// Studies that hold their runs (compare, sweep, batch) check it before any run.
    pub fn recorded_samples(&self) -> Result<usize> {
        crate::sim::runner::recorded_samples(
            &self.settings,
            crate::sim::Plant::channels(&self.model).len(),
        )
        .map_err(|e| e.within("simulation"))
    }

    /// The LQR design of the scenario's controller (LQR or LQG), with its state and
    /// command names and closed-loop eigenvalues.
    pub fn lqr(&self) -> Option<&crate::design::LqrDesign> {
        self.design.as_ref().and_then(|d| d.lqr())
    }

    /// A fresh controller for one run.
    pub fn controller(&self) -> Result<Box<dyn Controller>> {
        build::controller(
            &self.spec.control,
            &self.model.vehicle,
            self.model.command_index(),
            &self.base_dir,
            self.design.as_ref(),
            &self.model.road,
        )
    }

    /// Runs the scenario once.
    pub fn run(&self) -> Result<Recording> {
        self.run_with_report().map(|(r, _)| r)
    }

    /// Runs the scenario once and returns what the controller reports about its run.
    pub fn run_with_report(&self) -> Result<(Recording, Vec<(String, f64)>)> {
        self.recorded_samples()?;
        let mut c = self.controller()?;
        let rec = Runner::run(&self.model, c.as_mut(), &self.settings)
            .map_err(|e| suspect::likely_cause(e, &[&self.tree]))?;
        Ok((rec, c.report()))
    }

    /// Runs the scenario once, handing every output sample to `sink` as it is produced
    /// (nothing held in memory); returns the solver statistics and what the controller
    /// reports.
    pub fn run_into(&self, sink: &mut dyn SampleSink) -> Result<(SolverStats, Vec<(String, f64)>)> {
        let mut c = self.controller()?;
        let stats = Runner::run_into(&self.model, c.as_mut(), &self.settings, sink)
            .map_err(|e| suspect::likely_cause(e, &[&self.tree]))?;
        Ok((stats, c.report()))
    }

    /// The scenario as run, as TOML text.
    pub fn as_run_toml(&self) -> String {
        toml::to_string(&self.tree).unwrap_or_else(|e| format!("# could not serialise: {e}"))
    }
}
