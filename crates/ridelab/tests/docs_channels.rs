//! docs/outputs.md and the outputs agree (issue 15): every channel a shipped scenario
//! records is in the channel tables of docs/outputs.md ("Channels"), and every channel
//! those tables name is recorded by some shipped scenario or vehicle preset.

mod common;

use ridelab::scenario::Scenario;
use ridelab::sim::Plant;
use std::collections::BTreeSet;
use std::path::Path;

/// The names in the first column of the "Body and seat channels" and "Per-corner
/// channels" tables: every backticked name in that cell.
fn documented() -> BTreeSet<String> {
    let text = std::fs::read_to_string(common::repo_root().join("docs/outputs.md"))
        .expect("docs/outputs.md");
    let start = text.find("**Body and seat channels**").expect("body table");
    let end = text[start..]
        .find("**Complete column lists**")
        .map(|k| start + k)
        .expect("end of the channel tables");
    let mut names = BTreeSet::new();
    for line in text[start..end].lines() {
        let Some(cell) = line.strip_prefix('|').and_then(|l| l.split('|').next()) else {
            continue;
        };
        for (k, part) in cell.split('`').enumerate() {
            if k % 2 == 1 && part.contains('.') {
                names.insert(part.to_string());
            }
        }
    }
    names
}

/// A recorded channel in the documented form: corner ids become `<c>`, damper states
/// `<c>.damper.<state>`.
fn documented_form(name: &str) -> String {
    if name.starts_with("body.") || name.starts_with("seat.") {
        return name.to_string();
    }
    let rest = name.split_once('.').map_or(name, |(_, r)| r);
    if rest.starts_with("damper.") {
        "<c>.damper.<state>".to_string()
    } else {
        format!("<c>.{rest}")
    }
}

#[test]
fn every_recorded_channel_is_documented_and_every_documented_channel_is_recorded() {
    let docs = documented();
    assert!(
        docs.contains("<c>.tire_force") && docs.contains("body.heave_acc"),
        "{docs:?}"
    );
    let mut files = Vec::new();
    common::tomls(&common::repo_root().join("studies"), &mut files);
    let mut recorded = BTreeSet::new();
    let mut scenarios = 0;
    for f in &files {
        let Ok(s) = Scenario::from_file(f, &[]) else {
            continue;
        };
        scenarios += 1;
        for c in s.model.channels() {
            let d = documented_form(&c.name);
            assert!(
                docs.contains(&d),
                "{}: channel `{}` ({d}) is not in docs/outputs.md, Channels",
                f.display(),
                c.name
            );
            recorded.insert(d);
        }
    }
    assert!(scenarios >= 20, "{scenarios} scenarios");
    // Every shipped vehicle preset too (the seat model is in no study yet).
    for preset in ridelab::scenario::presets::NAMES {
        let text = format!(
            "schema_version = 1\n[vehicle]\npreset = \"{preset}\"\n[road]\nspeed = 10.0\n[simulation]\nduration = 0.1\n"
        );
        let tree = ridelab::scenario::parse_text(&text).expect("toml");
        let s = Scenario::from_tree(tree, Path::new("."), preset, &[], 0)
            .unwrap_or_else(|e| panic!("preset {preset}: {e}"));
        for c in s.model.channels() {
            let d = documented_form(&c.name);
            assert!(
                docs.contains(&d),
                "preset {preset}: `{}` not documented",
                c.name
            );
            recorded.insert(d);
        }
    }
    let unrecorded: Vec<&String> = docs.difference(&recorded).collect();
    assert!(
        unrecorded.is_empty(),
        "documented in docs/outputs.md but recorded by no shipped scenario: {unrecorded:?}"
    );
}
