//! Failing input, one rule at a time: every rejected scenario names the offending key
//! path and says what is allowed (docs/scenarios.md; ARCHITECTURE.md, "Errors are
//! values"). Plus the divergence error of the Runner.
#![allow(clippy::unwrap_used)]

mod common;

use ridelab::scenario::path;
use ridelab::scenario::{parse_text, Scenario};
use ridelab::sim::{Channel, Method, Plant, RunSettings, Runner};
use ridelab::Error;
use std::path::PathBuf;
use toml::Value;

/// A valid quarter-car scenario, written out key by key so that tests can change any of
/// its values.
const BASE: &str = r#"schema_version = 1
[vehicle]
topology = "quarter"
[vehicle.body]
mass = 300.0
[vehicle.corner_defaults]
unsprung_mass = 50.0
tire = { stiffness = 180000.0, damping = 120.0 }
spring = { stiffness = 18000.0 }
damper = { type = "linear", coefficient = 1200.0 }
[road]
speed = 30.0
profile = { type = "bump", start = 3.0, length = 2.0, height = 0.05 }
[simulation]
duration = 1.0
"#;

const BASE_PROFILE: &str =
    r#"profile = { type = "bump", start = 3.0, length = 2.0, height = 0.05 }"#;

/// BASE with one piece of text replaced (which must occur in it).
fn with(from: &str, to: &str) -> String {
    edit(BASE, from, to)
}

fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` not in the scenario text");
    text.replacen(from, to, 1)
}

/// BASE with its `[road.profile]` replaced by `profile` (a TOML line or table).
fn with_profile(profile: &str) -> String {
    with(BASE_PROFILE, profile)
}

/// BASE turned into a half car in pitch (geometry given, inertia to be added).
fn half_pitch(body_extra: &str) -> String {
    edit(
        &with(
            "topology = \"quarter\"",
            "topology = \"half-pitch\"\ngeometry = { a = 1.1, b = 1.1 }",
        ),
        "mass = 300.0",
        &format!("mass = 600.0\n{body_extra}"),
    )
}

/// The (path, message) of an `Invalid` error; panics on any other error.
fn invalid(e: Error) -> (String, String) {
    match e {
        Error::Invalid { path, message } => (path, message),
        other => panic!("expected Error::Invalid, got {other:?}"),
    }
}

/// Asserts that `text` is rejected at exactly `key` with a message containing every one
/// of `needles`. Returns the message.
fn rejected_at(text: &str, key: &str, needles: &[&str]) -> String {
    let (path, message) = invalid(common::scenario_err(text));
    assert_eq!(path, key, "key path (message: {message:?})");
    for n in needles {
        assert!(
            message.contains(n),
            "message for `{key}` should contain {n:?}; got {message:?}"
        );
    }
    message
}

/// A CSV file under the temporary directory, removed when dropped.
struct TempCsv(PathBuf);

impl TempCsv {
    fn new(test: &str, contents: &str) -> Self {
        let p = std::env::temp_dir().join(format!(
            "ridelab-bad-input-{}-{test}.csv",
            std::process::id()
        ));
        std::fs::write(&p, contents).unwrap();
        Self(p)
    }
    /// A profile table reading this file (TOML inline table; the path is absolute).
    fn profile(&self) -> String {
        format!(
            "{{ type = \"csv\", file = {} }}",
            Value::String(self.0.display().to_string())
        )
    }
}

impl Drop for TempCsv {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[test]
fn base_scenario_is_valid() {
    common::scenario(BASE);
}

// ---- unknown keys -----------------------------------------------------------------------

#[test]
fn unknown_key_lists_the_allowed_keys() {
    rejected_at(
        &with("mass = 300.0", "mas = 300.0"),
        "vehicle.body.mas",
        &[
            "unknown field `mas`",
            "allowed",
            "`mass`",
            "`pitch_inertia`",
            "`roll_inertia`",
        ],
    );
}

#[test]
fn unknown_key_at_top_level() {
    rejected_at(
        &with("schema_version = 1", "schema_version = 1\nfoo = 1"),
        "foo",
        &[
            "unknown field `foo`",
            "allowed",
            "`vehicle`",
            "`simulation`",
        ],
    );
}

#[test]
fn unknown_key_in_a_table() {
    rejected_at(
        &with("speed = 30.0", "speed = 30.0\nsped = 31.0"),
        "road.sped",
        &["unknown field `sped`", "allowed", "`speed`", "`tracks`"],
    );
}

/// A table with one allowed key: serde words it "expected `stiffness`" (not "allowed").
#[test]
fn unknown_key_in_a_table_with_one_key() {
    let m = rejected_at(
        &with(
            "spring = { stiffness = 18000.0 }",
            "spring = { stiff = 18000.0 }",
        ),
        "vehicle.corner_defaults.spring.stiff",
        &["unknown field `stiff`", "`stiffness`"],
    );
    assert!(m.contains("allowed") || m.contains("expected"), "{m}");
}

/// Inside tagged tables (profiles, dampers) the key is named in the message and the path
/// points at the table.
#[test]
fn unknown_key_in_a_profile_table_is_named() {
    let (path, m) = invalid(common::scenario_err(&with_profile(
        r#"profile = { type = "bump", start = 3.0, length = 2.0, height = 0.05, lenght = 1.0 }"#,
    )));
    assert!(path.starts_with("road.profile"), "{path}");
    assert!(!path.contains("[0]"), "{path}");
    for n in ["`lenght`", "allowed", "`length`"] {
        assert!(m.contains(n), "{m}");
    }
}

#[test]

fn unknown_key_in_a_profile_table_is_located_at_the_key() {
    rejected_at(
        &with_profile(
            r#"profile = { type = "bump", start = 3.0, length = 2.0, height = 0.05, lenght = 1.0 }"#,
        ),
        "road.profile.lenght",
        &["allowed", "`length`"],
    );
    rejected_at(
        &with("coefficient = 1200.0", "coef = 1200.0"),
        "vehicle.corner_defaults.damper.coef",
        &["`coefficient`"],
    );
}

// ---- missing keys -----------------------------------------------------------------------

/// Missing keys are named (path of the table plus the key in the message).
#[test]
fn missing_required_keys_are_named() {
    for (text, table, key) in [
        (with("duration = 1.0", ""), "simulation", "`duration`"),
        (with("mass = 300.0", ""), "vehicle.body", "`mass`"),
        (
            with_profile(r#"profile = { type = "bump", start = 3.0, height = 0.05 }"#),
            "road.profile",
            "`length`",
        ),
    ] {
        let (path, m) = invalid(common::scenario_err(&text));
        assert!(path.starts_with(table), "{path}: {m}");
        assert!(m.contains("missing") && m.contains(key), "{path}: {m}");
    }
}

#[test]

fn missing_required_keys_are_located_at_the_key() {
    rejected_at(
        &with("duration = 1.0", ""),
        "simulation.duration",
        &["missing"],
    );
    rejected_at(&with("mass = 300.0", ""), "vehicle.body.mass", &["missing"]);
}

#[test]
fn missing_schema_version() {
    rejected_at(
        &with("schema_version = 1\n", ""),
        "schema_version",
        &["missing", "schema_version = 1"],
    );
}

#[test]
fn missing_table_is_named() {
    let text = with("[simulation]\nduration = 1.0\n", "");
    let (path, m) = invalid(common::scenario_err(&text));
    assert!(
        m.contains("missing") && m.contains("`simulation`"),
        "{path}: {m}"
    );
}

// ---- types and versions -----------------------------------------------------------------

#[test]
fn wrong_type() {
    rejected_at(
        &with("mass = 300.0", "mass = \"heavy\""),
        "vehicle.body.mass",
        &["invalid type", "\"heavy\"", "expected"],
    );
    rejected_at(
        &with("speed = 30.0", "speed = \"fast\""),
        "road.speed",
        &["must be a speed in m/s (a number) or a table"],
    );
}

/// Every message is one line: the CLI prints it after `error: FILE: path: `.
#[test]

fn messages_are_one_line() {
    for text in [
        with("mass = 300.0", "mass = \"heavy\""),
        with("mass = 300.0", "mas = 300.0"),
        with("duration = 1.0", ""),
        with_profile(r#"profile = { type = "bumpy" }"#),
    ] {
        let (path, m) = invalid(common::scenario_err(&text));
        assert!(!m.contains('\n'), "{path}: {m:?}");
    }
}

#[test]
fn wrong_schema_version() {
    rejected_at(
        &with("schema_version = 1", "schema_version = 2"),
        "schema_version",
        &["unsupported", "allowed: 1"],
    );
    rejected_at(
        &with("schema_version = 1", "schema_version = \"1\""),
        "schema_version",
        &["allowed: 1"],
    );
}

// ---- range checks -----------------------------------------------------------------------

#[test]
fn body_mass_must_be_positive() {
    for v in ["0.0", "-300.0"] {
        rejected_at(
            &with("mass = 300.0", &format!("mass = {v}")),
            "vehicle.body.mass",
            &["must be a finite number > 0"],
        );
    }
}

#[test]
fn negative_inertia() {
    rejected_at(
        &half_pitch("pitch_inertia = -1050.0"),
        "vehicle.body.pitch_inertia",
        &["must be a finite number > 0", "-1050"],
    );
    let roll = edit(
        &with(
            "topology = \"quarter\"",
            "topology = \"half-roll\"\ngeometry = { track = 1.5 }",
        ),
        "mass = 300.0",
        "mass = 600.0\nroll_inertia = -900.0",
    );
    rejected_at(
        &roll,
        "vehicle.body.roll_inertia",
        &["must be a finite number > 0"],
    );
}

#[test]
fn missing_inertia_for_half_pitch() {
    rejected_at(
        &half_pitch(""),
        "vehicle.body.pitch_inertia",
        &["missing", "pitch inertia", "required by this topology"],
    );
    common::scenario(&half_pitch("pitch_inertia = 1050.0"));
}

#[test]
fn negative_spring_stiffness() {
    rejected_at(
        &with(
            "spring = { stiffness = 18000.0 }",
            "spring = { stiffness = -18000.0 }",
        ),
        "vehicle.corner_defaults.spring.stiffness",
        &["must be a finite number >= 0"],
    );
}

#[test]
fn negative_damper_coefficient() {
    rejected_at(
        &with("coefficient = 1200.0", "coefficient = -1200.0"),
        "vehicle.corner_defaults.damper.coefficient",
        &["must be a finite number >= 0"],
    );
    rejected_at(
        &with(
            "damper = { type = \"linear\", coefficient = 1200.0 }",
            "damper = { type = \"bilinear\", bump = 1000.0, rebound = -1.0 }",
        ),
        "vehicle.corner_defaults.damper.rebound",
        &["must be a finite number >= 0"],
    );
}

#[test]
fn tyre_stiffness_zero() {
    rejected_at(
        &with("stiffness = 180000.0", "stiffness = 0.0"),
        "vehicle.corner_defaults.tire.stiffness",
        &["must be a finite number > 0"],
    );
    rejected_at(
        &with("damping = 120.0", "damping = -1.0"),
        "vehicle.corner_defaults.tire.damping",
        &["must be a finite number >= 0"],
    );
}

#[test]
fn unsprung_mass_must_be_positive() {
    for v in ["0.0", "-50.0"] {
        rejected_at(
            &with("unsprung_mass = 50.0", &format!("unsprung_mass = {v}")),
            "vehicle.corner_defaults.unsprung_mass",
            &["must be a finite number > 0", "(at corner `wheel`)"],
        );
    }
}

/// A value given in the corner's own table is reported at the corner's path; one the
/// corner takes from `vehicle.corner_defaults` is reported there, naming the corner
/// (`unsprung_mass_must_be_positive`).
#[test]
fn corner_table_value_is_located() {
    let text = with(
        "[road]",
        "[vehicle.corners.wheel]\nunsprung_mass = -1.0\n[road]",
    );
    rejected_at(
        &text,
        "vehicle.corners.wheel.unsprung_mass",
        &["must be a finite number > 0"],
    );
}

#[test]
fn speed_must_be_positive() {
    for v in ["0.0", "-30.0"] {
        rejected_at(
            &with("speed = 30.0", &format!("speed = {v}")),
            "road.speed",
            &["must be a finite number > 0"],
        );
    }
    rejected_at(
        &with(
            "speed = 30.0",
            "speed = { t = [0.0, 1.0], value = [30.0, -1.0] }",
        ),
        "road.speed",
        &["entry 2", "> 0 m/s"],
    );
    rejected_at(
        &with(
            "speed = 30.0",
            "speed = { t = [0.0, 1.0], value = [0.0, 30.0] }",
        ),
        "road.speed",
        &["entry 1", "> 0 m/s"],
    );
}

#[test]
fn duration_must_be_positive() {
    for v in ["0.0", "-1.0"] {
        rejected_at(
            &with("duration = 1.0", &format!("duration = {v}")),
            "simulation.duration",
            &["must be a finite number > 0"],
        );
    }
}

#[test]
fn non_finite_values() {
    rejected_at(
        &with("mass = 300.0", "mass = nan"),
        "vehicle.body.mass",
        &["must be a finite number", "NaN"],
    );
    rejected_at(
        &with("duration = 1.0", "duration = inf"),
        "simulation.duration",
        &["must be a finite number", "inf"],
    );
    rejected_at(
        &with("speed = 30.0", "speed = inf"),
        "road.speed",
        &["must be a finite number"],
    );
    rejected_at(
        &with(
            "spring = { stiffness = 18000.0 }",
            "spring = { stiffness = -inf }",
        ),
        "vehicle.corner_defaults.spring.stiffness",
        &["must be a finite number"],
    );
    rejected_at(
        &with("speed = 30.0", "speed = 30.0\nstart = nan"),
        "road.start",
        &["must be a finite number"],
    );
    rejected_at(
        &with_profile("[[road.profile]]\ntype = \"bump\"\nstart = 3.0\nlength = 2.0\nheight = nan"),
        "road.profile[0].height",
        &["must be a finite number"],
    );
}

#[test]
fn output_rate_above_rk4_step_rate() {
    rejected_at(
        &with(
            "duration = 1.0",
            "duration = 1.0\nintegrator = \"rk4\"\nstep = 1e-3\noutput_rate = 2000.0",
        ),
        "simulation.output_rate",
        &["allowed: output_rate <= 1/step"],
    );
    // At the step rate it is fine.
    common::scenario(&with(
        "duration = 1.0",
        "duration = 1.0\nintegrator = \"rk4\"\nstep = 1e-3\noutput_rate = 1000.0",
    ));
}

#[test]
fn unknown_integrator() {
    rejected_at(
        &with("duration = 1.0", "duration = 1.0\nintegrator = \"euler\""),
        "simulation.integrator",
        &[
            "unknown variant `euler`",
            "allowed: `dopri5`, `rosenbrock`, `rk4`",
        ],
    );
}

#[test]
fn integrator_settings_of_the_other_method() {
    rejected_at(
        &with("duration = 1.0", "duration = 1.0\nstep = 1e-3"),
        "simulation.step",
        &["rk4"],
    );
    rejected_at(
        &with(
            "duration = 1.0",
            "duration = 1.0\nintegrator = \"rk4\"\nrtol = 1e-6",
        ),
        "simulation.rtol",
        &["dopri5"],
    );
}

// ---- roads ------------------------------------------------------------------------------

#[test]
fn iso8608_class_outside_a_to_h() {
    rejected_at(
        &with_profile("[[road.profile]]\ntype = \"iso8608\"\nclass = \"Z\""),
        "road.profile[0].class",
        &[
            "unknown ISO 8608 class `Z`",
            "allowed: A, B, C, D, E, F, G, H",
        ],
    );
}

#[test]
fn csv_road_with_too_few_rows() {
    let csv = TempCsv::new("one-row", "distance,left,right\n0.0,0.0,0.0\n");
    rejected_at(
        &with_profile(&format!("profile = [{}]", csv.profile())),
        "road.profile[0].file",
        &["needs at least 2 rows, got 1"],
    );
}

#[test]
fn csv_road_with_non_monotonic_distance() {
    let csv = TempCsv::new(
        "non-monotonic",
        "distance,left,right\n0.0,0.0,0.0\n1.0,0.01,0.0\n0.5,0.0,0.0\n",
    );
    rejected_at(
        &with_profile(&format!("profile = [{}]", csv.profile())),
        "road.profile[0].file",
        &["row 3", "distance must increase strictly"],
    );
}

#[test]
fn csv_road_that_is_valid_is_accepted() {
    let csv = TempCsv::new(
        "valid",
        "distance,left,right\n-30.0,0.0,0.0\n10.0,0.0,0.0\n11.0,0.02,0.01\n100.0,0.02,0.01\n",
    );
    common::scenario(&with_profile(&format!("profile = {}", csv.profile())));
}

/// Errors from a single `[road.profile]` table name `road.profile.<key>`, as the user
/// wrote it, in the typed stage...
#[test]
fn single_profile_table_type_error_has_no_index() {
    rejected_at(
        &with_profile(r#"profile = { type = "bumpy", start = 3.0 }"#),
        "road.profile.type",
        &[
            "unknown variant `bumpy`",
            "allowed",
            "`bump-hole`",
            "`iso8608`",
        ],
    );
    let two_tracks = with_profile("left = { type = \"flat\" }\nright = { type = \"bumpy\" }");
    rejected_at(&two_tracks, "road.right.type", &["allowed", "`flat`"]);
}

/// ... and in the range checks.
#[test]
fn single_profile_table_range_errors_have_no_index() {
    rejected_at(
        &with_profile(r#"profile = { type = "bump", start = 3.0, length = -2.0, height = 0.05 }"#),
        "road.profile.length",
        &["must be a finite number > 0"],
    );
    rejected_at(
        &with_profile(r#"profile = { type = "iso8608", class = "Z" }"#),
        "road.profile.class",
        &["allowed: A, B, C, D, E, F, G, H"],
    );
    let csv = TempCsv::new("one-row-single", "0.0,0.0,0.0\n");
    rejected_at(
        &with_profile(&format!("profile = {}", csv.profile())),
        "road.profile.file",
        &["needs at least 2 rows"],
    );
    rejected_at(
        &with_profile(
            "left = { type = \"flat\" }\nright = { type = \"bump\", start = 3.0, length = 0.0, height = 0.05 }",
        ),
        "road.right.length",
        &["must be a finite number > 0"],
    );
}

/// In an array of profiles the index is part of the path.
#[test]
fn profile_array_errors_carry_the_index() {
    let text = with_profile(
        "[[road.profile]]\ntype = \"bump\"\nstart = 3.0\nlength = 2.0\nheight = 0.05\n[[road.profile]]\ntype = \"sine\"\namplitude = 0.01\nwavelength = -5.0",
    );
    rejected_at(
        &text,
        "road.profile[1].wavelength",
        &["must be a finite number > 0"],
    );
}

#[test]
fn unknown_profile_type() {
    rejected_at(
        &with_profile("[[road.profile]]\ntype = \"cobbles\""),
        "road.profile[0].type",
        &[
            "unknown variant `cobbles`",
            "allowed",
            "`flat`",
            "`bump`",
            "`csv`",
        ],
    );
}

#[test]
fn road_tracks_unknown_value() {
    rejected_at(
        &with("speed = 30.0", "speed = 30.0\ntracks = \"same\""),
        "road.tracks",
        &[
            "unknown variant `same`",
            "allowed: `identical` or `independent`",
        ],
    );
}

#[test]
fn road_profile_and_left_right_together() {
    rejected_at(
        &with_profile(&format!("{BASE_PROFILE}\nleft = {{ type = \"flat\" }}")),
        "road.profile",
        &["not both"],
    );
}

// ---- vehicle layout ---------------------------------------------------------------------

#[test]
fn unknown_topology() {
    rejected_at(
        &with("topology = \"quarter\"", "topology = \"tricycle\""),
        "vehicle.topology",
        &[
            "unknown variant `tricycle`",
            "allowed: `quarter`, `half-pitch`, `half-roll`, `full`, `full-seat`",
        ],
    );
}

#[test]
fn unknown_preset() {
    rejected_at(
        &with("topology = \"quarter\"", "preset = \"study999\""),
        "vehicle.preset",
        &["unknown preset `study999`", "allowed", "study002-quarter"],
    );
}

#[test]
fn unknown_corner_id() {
    rejected_at(
        &with(
            "[road]",
            "[vehicle.corners.fl]\nunsprung_mass = 40.0\n[road]",
        ),
        "vehicle.corners.fl",
        &["unknown corner", "allowed: wheel"],
    );
}

#[test]
fn seat_without_full_seat_topology() {
    rejected_at(
        &with(
            "[road]",
            "[vehicle.seat]\nmass = 80.0\nstiffness = 40000.0\ndamping = 1000.0\n[road]",
        ),
        "vehicle.seat",
        &["needs topology `full-seat`", "`quarter`"],
    );
}

#[test]
fn anti_roll_bar_without_roll() {
    rejected_at(
        &with("[road]", "[vehicle.anti_roll_bar]\nfront = 1000.0\n[road]"),
        "vehicle.anti_roll_bar",
        &["does not roll", "half-roll, full or full-seat"],
    );
}

// ---- control, seed, overrides -----------------------------------------------------------

#[test]
fn open_loop_command_for_a_corner_without_actuator() {
    let control = "[control]\ntype = \"open-loop\"\nsample_time = 0.01\ncommands.wheel = { t = [0.0, 1.0], value = [0.0, 100.0] }\n[simulation]";
    rejected_at(
        &with("[simulation]", control),
        "control.commands.wheel",
        &["no commanded element", "actuator"],
    );
    // With an actuator it is accepted; an unknown corner is named.
    let with_actuator = edit(
        &with("[simulation]", control),
        "damper = {",
        "actuator = { max_force = 2000.0 }\ndamper = {",
    );
    common::scenario(&with_actuator);
    rejected_at(
        &edit(&with_actuator, "commands.wheel", "commands.front"),
        "control.commands.front",
        &["unknown corner", "allowed: wheel"],
    );
}

#[test]
fn negative_seed() {
    rejected_at(
        &with("schema_version = 1", "schema_version = 1\nseed = -1"),
        "seed",
        &["must be a non-negative integer", "-1"],
    );
    common::scenario(&with("schema_version = 1", "schema_version = 1\nseed = 0"));
}

#[test]
fn override_path_past_the_end_of_an_array() {
    let mut tree = parse_text(&with_profile(
        "[[road.profile]]\ntype = \"bump\"\nstart = 3.0\nlength = 2.0\nheight = 0.05",
    ))
    .unwrap();
    let (p, m) =
        invalid(path::set(&mut tree, "road.profile[3].height", Value::Float(0.1)).unwrap_err());
    assert_eq!(p, "road.profile[3].height");
    assert!(
        m.contains("index 3 is past the end of `road.profile`") && m.contains("it has 1 entry"),
        "{m}"
    );
    // Through a value that is not a table.
    let (p, m) =
        invalid(path::set(&mut tree, "vehicle.body.mass.x", Value::Float(1.0)).unwrap_err());
    assert_eq!(p, "vehicle.body.mass.x");
    assert!(m.contains("`vehicle.body.mass` is not a table"), "{m}");
    // Not a path at all.
    let (p, m) = invalid(path::set(&mut tree, "vehicle..mass", Value::Float(1.0)).unwrap_err());
    assert_eq!(p, "vehicle..mass");
    assert!(
        m.contains("not a parameter path") && m.contains("allowed"),
        "{m}"
    );
    // An index other than [0] into a table ([0] is the table itself: a single table
    // stands for a one-element array).
    let (p, m) = invalid(path::set(&mut tree, "vehicle[1].mass", Value::Float(1.0)).unwrap_err());
    assert_eq!(p, "vehicle[1].mass");
    assert!(m.contains("`vehicle` is not an array"), "{m}");
    path::set(&mut tree, "vehicle[0].body.mass", Value::Float(7.0)).unwrap();
    assert_eq!(
        path::get(&tree, "vehicle.body.mass").unwrap(),
        Some(&Value::Float(7.0))
    );
}

#[test]
fn overrides_are_validated_like_the_file() {
    let from = |text: &str, overrides: &[(String, Value)]| {
        let tree = parse_text(text).unwrap();
        Scenario::from_tree(tree, &common::repo_root(), "test", overrides, 0)
    };
    // A bad path in an override.
    let e = from(
        BASE,
        &[("road.profile.height[2]".to_string(), Value::Float(0.1))],
    )
    .err()
    .unwrap();
    let (p, m) = invalid(e);
    assert_eq!(p, "road.profile.height[2]");
    assert!(m.contains("not an array"), "{m}");
    // A bad value in an override.
    let e = from(
        BASE,
        &[("vehicle.body.mass".to_string(), Value::Float(-1.0))],
    )
    .err()
    .unwrap();
    let (p, m) = invalid(e);
    assert_eq!(p, "vehicle.body.mass");
    assert!(m.contains("must be a finite number > 0"), "{m}");
    // An override of an unknown key.
    let e = from(
        BASE,
        &[("vehicle.body.mas".to_string(), Value::Float(350.0))],
    )
    .err()
    .unwrap();
    let (p, m) = invalid(e);
    assert_eq!(p, "vehicle.body.mas");
    assert!(m.contains("allowed"), "{m}");
    // A good override is applied.
    let s = from(
        BASE,
        &[("vehicle.body.mass".to_string(), Value::Float(350.0))],
    )
    .unwrap();
    assert_eq!(s.model.vehicle.body.mass, 350.0);
}

#[test]
fn syntax_error() {
    let (p, m) = invalid(common::scenario_err("schema_version = 1\n[vehicle\n"));
    assert_eq!(p, "(syntax)");
    assert!(!m.is_empty() && !m.contains('\n'), "{m:?}");
    // Where, what, and the line as written (issue 9, item 9: the caret layout was lost).
    assert!(m.starts_with("line 2, column "), "{m:?}");
    assert!(m.contains("the line reads `[vehicle`"), "{m:?}");
}

// ---- divergence -------------------------------------------------------------------------

/// ẋ = x², x(0) = 1: x = 1 / (1 − t) blows up at t = 1.
struct BlowUp {
    states: Vec<String>,
    channels: Vec<Channel>,
}

impl BlowUp {
    fn new() -> Self {
        Self {
            states: vec!["blowup.x".to_string()],
            channels: vec![Channel::new("blowup.output", "1", "x = 1 / (1 - t)")],
        }
    }
}

impl Plant for BlowUp {
    fn state_names(&self) -> &[String] {
        &self.states
    }
    fn command_names(&self) -> &[String] {
        &[]
    }
    fn initial_state(&self) -> Vec<f64> {
        vec![1.0]
    }
    fn rhs(&self, _t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * x[0];
    }
    fn channels(&self) -> &[Channel] {
        &self.channels
    }
    fn outputs(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = x[0];
    }
    fn breakpoints(&self, _t0: f64, _t1: f64) -> Vec<f64> {
        Vec::new()
    }
}

#[test]
fn diverging_model_names_the_state() {
    let plant = BlowUp::new();
    let settings = RunSettings {
        duration: 2.0,
        output_rate: 100.0,
        method: Method::Rk4 { step: 1e-3 },
    };
    let e = Runner::run(&plant, &mut ridelab::control::Passive, &settings)
        .expect_err("x' = x^2 from x(0) = 1 must diverge before t = 2 s");
    match &e {
        Error::Diverged { t, state, value } => {
            assert!(*t > 0.9 && *t < 2.0, "t = {t}");
            // The state's name (the output channel is named differently).
            assert_eq!(state, "blowup.x");
            assert!(!value.is_finite(), "value = {value}");
        }
        other => panic!("expected Error::Diverged, got {other:?}"),
    }
    let text = e.to_string();
    assert!(
        text.contains("diverged") && text.contains("`blowup.x`"),
        "{text}"
    );
}

#[test]
fn half_roll_needs_only_its_own_track() {
    common::scenario("schema_version = 1\n[vehicle]\ntopology = \"half-roll\"\n[vehicle.body]\nmass = 600.0\nroll_inertia = 900.0\n[vehicle.geometry]\ntrack_front = 1.5\n[vehicle.corner_defaults]\nunsprung_mass = 50.0\ntire = { stiffness = 180000.0 }\nspring = { stiffness = 18000.0 }\n[road]\nspeed = 10.0\n[simulation]\nduration = 1.0\n");
}

/// Issue 9, item 4: a recording that could not fit in memory is refused before anything
/// is allocated, naming the key, instead of aborting on a failed allocation. Building
/// the scenario refuses only what no run could produce (a streamed `ridelab run` holds
/// no samples); holding the samples is refused when a run would hold them.
#[test]
fn a_run_too_long_to_record_is_refused_up_front() {
    for duration in ["1e9", "1e300"] {
        let text = with("duration = 1.0", &format!("duration = {duration}"));
        rejected_at(
            &text,
            "simulation.duration",
            &["output samples", "allowed: at most", "output_rate"],
        );
    }
    let text = with("duration = 1.0", "duration = 1e5");
    let s = Scenario::from_tree(parse_text(&text).unwrap(), &PathBuf::from("."), "t", &[], 0)
        .expect("a streamed run of 1e5 s may be built");
    for e in [
        s.recorded_samples().expect_err("too long to hold"),
        s.run().expect_err("too long to hold"),
    ] {
        let (p, m) = invalid(e);
        assert_eq!(p, "simulation.duration");
        assert!(
            m.contains("records") && m.contains("allowed: at most"),
            "{m}"
        );
    }
    // An hour at the default rate is still fine for the quarter car.
    let text = with("duration = 1.0", "duration = 3600.0\noutput_rate = 100.0");
    assert!(
        Scenario::from_tree(parse_text(&text).unwrap(), &PathBuf::from("."), "t", &[], 0).is_ok()
    );
}

/// Issue 9, item 6: a parameter path of thousands of keys is refused, not a stack overflow.
#[test]
fn an_absurdly_deep_parameter_path_is_refused() {
    let mut tree = parse_text(BASE).unwrap();
    let deep = vec!["a"; 5000].join(".");
    let e = path::set(&mut tree, &deep, Value::Float(1.0)).unwrap_err();
    let (p, m) = invalid(e);
    assert!(p.starts_with("a.a.a") && p.len() < 100, "{p}");
    assert!(m.contains("at most 64 keys"), "{m}");
    let ok = vec!["a"; 64].join(".");
    assert!(path::parse(&ok).is_ok());
}

/// Issue 9, item 5: a controller sample time that cannot finish is refused when the
/// scenario is built (1e-300 s used to hang).
#[test]
fn a_controller_sample_time_that_cannot_finish_is_refused() {
    let lqr =
        std::fs::read_to_string(common::repo_root().join("studies/active-quarter-car/lqr.toml"))
            .unwrap();
    for ts in ["1e-300", "1e-9"] {
        let text = lqr.replace("sample_time = 0.001", &format!("sample_time = {ts}"));
        rejected_at(
            &text,
            "control.sample_time",
            &["controller samples", "allowed: at most"],
        );
    }
}

/// Issue 9, items 5 and 9: a directory, a FIFO or a device as the scenario file is
/// refused before any read (a FIFO used to hang, /dev/zero to exhaust memory).
#[test]
fn inputs_that_are_not_regular_files_are_refused() {
    for p in [std::env::temp_dir(), PathBuf::from("/dev/zero")] {
        if !p.exists() {
            continue;
        }
        let e = Scenario::from_file(&p, &[]).err().unwrap().to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
}

/// Issue 9, item 5: a road wavelength no integrator can resolve over the run is refused.
#[test]
fn a_sine_of_a_nanometre_wavelength_is_refused() {
    let text = with_profile(r#"profile = { type = "sine", amplitude = 0.01, wavelength = 1e-9 }"#);
    rejected_at(
        &text,
        "road.profile.wavelength",
        &["cycles", "allowed: at most"],
    );
}

/// Issue 9, item 10: rows of 2 and of 3 columns mixed in one CSV road used to be read.
#[test]
fn csv_road_with_ragged_rows_is_refused() {
    let csv = TempCsv::new(
        "ragged",
        "distance,left,right\n0.0,0.0,0.0\n1.0,0.01\n2.0,0.0,0.0\n",
    );
    rejected_at(
        &with_profile(&format!("profile = [{}]", csv.profile())),
        "road.profile[0].file",
        &["line 3", "2 columns where the rows before have 3"],
    );
}

/// Issue 9, item 8: a run too short for its metrics is refused when the scenario is
/// built (it used to fail after the run, and in a compare after the other runs).
#[test]
fn a_run_too_short_for_metrics_is_refused_up_front() {
    rejected_at(
        &with("duration = 1.0", "duration = 1e-300"),
        "simulation.duration",
        &["1 output sample", "allowed: at least 2"],
    );
}

/// Issue 9, item 9: serde reads a table with a `type` tag through a buffer that forgets
/// the keys inside it, so a bad value there used to be reported at the table
/// (`road.profile: invalid type …` for `road.profile.start`). Now the key is named.
#[test]
fn a_bad_value_inside_a_tagged_table_names_its_key() {
    rejected_at(
        &with_profile(r#"profile = { type = "bump", start = "abc", length = 2.0, height = 0.05 }"#),
        "road.profile.start",
        &["invalid type: string \"abc\", expected a number"],
    );
    rejected_at(
        &with_profile(r#"profile = { type = "bump", start = 3.0, length = [2.0], height = 0.05 }"#),
        "road.profile.length",
        &["invalid type: sequence"],
    );
    // Two profiles added up: the second one's key, with its index.
    rejected_at(
        &with_profile(
            r#"profile = [{ type = "bump", start = 3.0, length = 2.0, height = 0.05 }, { type = "sine", amplitude = true, wavelength = 2.0 }]"#,
        ),
        "road.profile[1].amplitude",
        &["invalid type: boolean `true`"],
    );
    // Tables nested below the tag (a semi-active law inside `control`): the key is
    // followed down to the bad value, not left at `control.law` (the mutation sweep).
    let semi = |law: &str| {
        with(
            "[simulation]",
            &format!("[control]\ntype = \"semi-active\"\nsample_time = 0.001\ncommand = \"clipped-optimal\"\nlaw = {law}\n[simulation]"),
        )
    };
    rejected_at(
        &semi(r#"{ type = "skyhook", c_sky = { value = 4000.0 } }"#),
        "control.law.c_sky",
        &["invalid type: map"],
    );
    rejected_at(
        &semi(
            r#"{ type = "fuzzy", file = "f.toml", inputs = { deflection = "travel", velocity = "travel_vel" }, input_gains = { deflection = 0.1, velocity = [1.0] } }"#,
        ),
        "control.law.input_gains.velocity",
        &["invalid type: sequence"],
    );
}

/// Issue 9, item 9: a file of another kind given to a scenario command says which
/// command reads it.
#[test]
fn another_kind_of_file_says_which_command_reads_it() {
    let fis = common::scenario_err("schema_version = 1\n[[inputs]]\nname = \"x\"\n").to_string();
    assert!(fis.contains("`ridelab fis eval`"), "{fis}");
    let ts = common::scenario_err("schema_version = 1\n[model]\ntype = \"vehicle\"\n").to_string();
    assert!(ts.contains("`ridelab ts build"), "{ts}");
    let sweep = common::scenario_err("schema_version = 1\nscenario = \"x.toml\"\n").to_string();
    assert!(sweep.contains("`ridelab sweep`"), "{sweep}");
}

/// A vehicle or damper table without what a preset would have supplied (the mutation
/// sweep deleted `preset` and got only "missing field `topology`") says that a preset is
/// the other way to give it.
#[test]
fn a_missing_topology_or_damper_type_mentions_the_presets() {
    let m = rejected_at(
        &with("topology = \"quarter\"\n", ""),
        "vehicle.topology",
        &[
            "missing field `topology`",
            "or name a vehicle `preset`",
            "study002-quarter",
        ],
    );
    assert!(!m.contains("damper `preset`"), "{m}");
    rejected_at(
        &with(
            "damper = { type = \"linear\", coefficient = 1200.0 }",
            "damper = { coefficient = 1200.0 }",
        ),
        "vehicle.corner_defaults.damper.type",
        &[
            "missing field `type`",
            "or name a damper `preset`",
            "spencer1997",
        ],
    );
}

/// A spring or tyre rate so extreme that the stiffness matrix is singular in double
/// precision (the mutation sweep's 1.8e-295 N/m tyre) is refused at its key.
#[test]
fn an_extreme_stiffness_that_makes_statics_singular_is_named() {
    rejected_at(
        &with(
            "tire = { stiffness = 180000.0, damping = 120.0 }",
            "tire = { stiffness = 1.8e-295, damping = 120.0 }",
        ),
        "vehicle.corner_defaults.tire.stiffness",
        &["1.8e-295 N/m", "singular"],
    );
}

/// A zero spring rate that leaves the car without static support is named by its key.
#[test]
fn a_zero_rate_that_makes_statics_singular_is_named() {
    rejected_at(
        &with(
            "spring = { stiffness = 18000.0 }",
            "spring = { stiffness = 0.0 }",
        ),
        "vehicle.corner_defaults.spring.stiffness",
        &["0 N/m", "singular"],
    );
}

/// An anti-roll bar so stiff that the stiffness matrix is singular in double precision
/// (the mutation sweep's 1e300 N/m) is named by its scenario key.
#[test]
fn an_extreme_anti_roll_bar_that_makes_statics_singular_is_named() {
    sedan_rejected_at(
        &[("vehicle.anti_roll_bar.front", Value::Float(1e300))],
        "vehicle.anti_roll_bar.front",
        &["1e300 N/m", "singular"],
    );
}

/// An unknown key inside a table with a `type` says which type's keys were allowed: a
/// key of another type usually means a wrong or missing `type`.
#[test]
fn an_unknown_key_in_a_tagged_table_says_which_type_was_checked() {
    rejected_at(
        &with_profile(
            r#"profile = { type = "bump", start = 3.0, length = 2.0, height = 0.05, class = "C" }"#,
        ),
        "road.profile.class",
        &[
            "unknown field `class`",
            "(the keys of road.profile.type = \"bump\")",
        ],
    );
}

/// A run that cannot step because of an extreme (but allowed) value fails at that
/// value's key, keeping the integrator's message: a 1e300 N·s/m damper.
#[test]
fn a_numerical_failure_names_the_extreme_value_that_caused_it() {
    let s = common::scenario(&with(
        "damper = { type = \"linear\", coefficient = 1200.0 }",
        "damper = { type = \"linear\", coefficient = 1e300 }",
    ));
    let e = s.run().err().unwrap();
    let message = e.to_string();
    let Error::LikelyCause { path, inner, .. } = e else {
        panic!("not traced to a value: {message}")
    };
    assert!(matches!(*inner, Error::Integrator(_)), "{message}");
    assert_eq!(
        path, "vehicle.corner_defaults.damper.coefficient",
        "{message}"
    );
    assert!(
        message.contains("1e300 is the most likely cause") && message.contains("integrator:"),
        "{message}"
    );
}

/// Overrides of the study 001 sedan (`studies/fullcar-mr-fuzzy/sedan-mr.toml`), refused
/// at `key` with every one of `needles` in the message.
fn sedan_rejected_at(overrides: &[(&str, Value)], key: &str, needles: &[&str]) {
    let dir = common::repo_root().join("studies/fullcar-mr-fuzzy");
    let text = std::fs::read_to_string(dir.join("sedan-mr.toml")).unwrap();
    let o: Vec<(String, Value)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    let e = Scenario::from_tree(parse_text(&text).unwrap(), &dir, "sedan", &o, 0)
        .err()
        .unwrap();
    let (path, message) = invalid(e);
    assert_eq!(path, key, "{message}");
    for n in needles {
        assert!(message.contains(n), "{n:?} not in {message:?}");
    }
}

/// Issue 9, the wider mutation sample: values that were refused under another key, or
/// whose solve completed with nonsense, are refused at their own key.
#[test]
fn extreme_values_of_the_sedan_are_refused_at_their_own_key() {
    // One 1e300 N/m spring: the LU factorisation completed and gave negative static tyre
    // loads elsewhere ("rl.tire.lift_off"); now the span is checked before solving.
    sedan_rejected_at(
        &[("vehicle.corners.rr.spring.stiffness", Value::Float(1e300))],
        "vehicle.corners.rr.spring.stiffness",
        &["1e300 N/m", "singular in double precision"],
    );
    // A 1e300 m wheelbase overflowed the road's range ("road.profile[0].s_max").
    sedan_rejected_at(
        &[("vehicle.geometry.b", Value::Float(1e300))],
        "vehicle.geometry.b",
        &["allowed: at most 50 m"],
    );
}

/// An LQG whose sample time cannot finish is refused at `control.sample_time` before its
/// filter is designed (the Riccati solve of a filter discretised at 1e-300 s failed with
/// no key).
#[test]
fn an_lqg_sample_time_that_cannot_finish_is_refused_before_the_design() {
    let text =
        std::fs::read_to_string(common::repo_root().join("studies/active-quarter-car/lqg.toml"))
            .unwrap();
    let tree = parse_text(&text).unwrap();
    let e = Scenario::from_tree(
        tree,
        &common::repo_root().join("studies/active-quarter-car"),
        "lqg",
        &[("control.sample_time".into(), Value::Float(1e-300))],
        0,
    )
    .err()
    .unwrap();
    let (path, message) = invalid(e);
    assert_eq!(path, "control.sample_time", "{message}");
    assert!(message.contains("controller samples"), "{message}");
}

/// An ISO 8608 band reaching sub-centimetre wavelengths is refused at `n_max` (the fuzz
/// target's n_max = 2483 cycles/m built 16 million grid points per track, 1.5 GB).
#[test]
fn an_iso8608_band_of_sub_centimetre_wavelengths_is_refused() {
    rejected_at(
        &with_profile(r#"profile = { type = "iso8608", class = "D", n_max = 2483.0 }"#),
        "road.profile.n_max",
        &["2483 cycles/m", "at most 100 cycles/m"],
    );
    common::scenario(&with_profile(
        r#"profile = { type = "iso8608", class = "D", n_max = 100.0 }"#,
    ));
}
