//! Mamdani fuzzy inference (ridelab::fuzzy): agreement with the independent NumPy
//! reference (tests/fixtures/fuzzy/), the study 001 controller's symmetry, membership
//! shapes, the no-rule value, every validation error, and the control surface.

mod common;

use ridelab::fuzzy::{grid, Defuzzification, Fis, Membership};
use ridelab::Error;
use serde_json::Value as Json;
use std::collections::BTreeMap;
use std::path::PathBuf;

fn study_file() -> PathBuf {
    common::repo_root().join("studies/fullcar-mr-fuzzy/fuzzy.toml")
}

fn study() -> Fis {
    Fis::from_file(study_file()).unwrap_or_else(|e| panic!("study 001 FIS: {e}"))
}

fn handmade() -> Fis {
    Fis::from_file(common::fixture("fuzzy/handmade.toml"))
        .unwrap_or_else(|e| panic!("handmade FIS: {e}"))
}

fn reference() -> Json {
    let text = std::fs::read_to_string(common::fixture("fuzzy/fuzzy_reference.json"))
        .expect("fuzzy_reference.json readable");
    serde_json::from_str(&text).expect("valid JSON")
}

fn numbers(v: &Json) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn eval1(fis: &mut Fis, x: &[f64]) -> f64 {
    let mut y = [0.0];
    fis.eval(x, &mut y).expect("eval");
    y[0]
}

/// Max |ours − reference| / output range over the fixture's points.
fn worst(fis: &mut Fis, set: &Json, key: &str) -> f64 {
    let u = numbers(&set["output_universe"]);
    let range = u[1] - u[0];
    let want = numbers(&set[key]);
    let pts = set["points"].as_array().expect("points");
    assert_eq!(pts.len(), want.len());
    let mut w: f64 = 0.0;
    for (p, &r) in pts.iter().zip(&want) {
        let x = numbers(p);
        let y = eval1(fis, &x);
        assert!(y.is_finite());
        w = w.max((y - r).abs() / range);
    }
    w
}

#[test]
fn study001_matches_reference_within_1e4_of_range() {
    let doc = reference();
    let mut fis = study();
    assert_eq!(fis.points(), 1001);
    let w = worst(&mut fis, &doc["study001"], "centroid");
    eprintln!("study 001 centroid (N = 1001): max |diff| / range = {w:.2e}");
    assert!(w < 1e-4, "study 001: {w:e}");
    // MATLAB's default grid (101 points), for the record: still within the bar?
    let text = std::fs::read_to_string(study_file())
        .expect("study file")
        .replace("points = 1001", "points = 101");
    let mut coarse = Fis::from_toml_str(&text).expect("coarse FIS");
    let w101 = worst(&mut coarse, &doc["study001"], "centroid");
    eprintln!("study 001 centroid (N = 101): max |diff| / range = {w101:.2e}");
}

#[test]
fn handmade_matches_reference_for_every_defuzzifier() {
    let doc = reference();
    let set = &doc["handmade"];
    let mut fis = handmade();
    for (method, key) in [
        (Defuzzification::Centroid, "centroid"),
        (Defuzzification::Bisector, "bisector"),
        (Defuzzification::Mom, "mom"),
        (Defuzzification::Som, "som"),
        (Defuzzification::Lom, "lom"),
    ] {
        fis.set_defuzzification(method);
        let w = worst(&mut fis, set, key);
        eprintln!("handmade {key}: max |diff| / range = {w:.2e}");
        assert!(w < 1e-4, "handmade {key}: {w:e}");
    }
}

/// The term names mirrored: f(−v, −d) = −f(v, d) maps NL ↔ PL, NM ↔ PM, NS ↔ PS.
fn mirror(t: &str) -> String {
    match t {
        "ZE" => "ZE".into(),
        _ => {
            let (s, m) = t.split_at(1);
            format!("{}{m}", if s == "N" { "P" } else { "N" })
        }
    }
}

#[test]
fn study001_table_is_antisymmetric_cell_by_cell() {
    let tree = ridelab::scenario::read_tree(&study_file()).expect("study file");
    let t = &tree["rule_table"];
    assert_eq!(t["rows"].as_str(), Some("velocity"));
    assert_eq!(t["columns"].as_str(), Some("deflection"));
    let header: Vec<&str> = t["header"]
        .as_array()
        .expect("header")
        .iter()
        .map(|v| v.as_str().expect("str"))
        .collect();
    assert_eq!(header, ["PL", "PM", "PS", "ZE", "NS", "NM", "NL"]);
    let cells = t["cells"].as_table().expect("cells");
    assert_eq!(cells.len(), 7);
    let cell = |row: &str, col: &str| -> String {
        let j = header.iter().position(|h| *h == col).expect("column");
        cells[row].as_array().expect("row")[j]
            .as_str()
            .expect("str")
            .to_string()
    };
    let mut checked = 0;
    for row in ["NL", "NM", "NS", "ZE", "PS", "PM", "PL"] {
        for col in &header {
            assert_eq!(
                cell(&mirror(row), &mirror(col)),
                mirror(&cell(row, col)),
                "f(-v, -d) != -f(v, d) at velocity {row}, deflection {col}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 49);
    // Spot checks against the printed table (equations-and-parameters.md §2.1).
    assert_eq!(cell("NL", "PL"), "PM");
    assert_eq!(cell("ZE", "ZE"), "ZE");
    assert_eq!(cell("PL", "NL"), "NM");
    assert_eq!(cell("NS", "NL"), "NL");
}

#[test]
fn study001_controller_is_odd() {
    let mut fis = study();
    assert_eq!(fis.input_names(), ["deflection", "velocity"]);
    assert_eq!(fis.output_names(), ["force"]);
    assert_eq!(fis.input_universe(0), Some((-0.08, 0.08)));
    assert_eq!(fis.input_universe(1), Some((-0.8, 0.8)));
    assert_eq!(fis.output_universe(0), Some((-3000.0, 3000.0)));
    assert_eq!(fis.input_universe(2), None);
    let range = 6000.0;
    let mut pts = Vec::new();
    for d in grid(-0.1, 0.1, 41) {
        for v in grid(-1.0, 1.0, 41) {
            pts.push((d, v));
        }
    }
    let mut s: u64 = 12345;
    for _ in 0..500 {
        // A small LCG: reproducible off-grid points.
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let d = ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.2;
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let v = ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0;
        pts.push((d, v));
    }
    let mut w: f64 = 0.0;
    for (d, v) in pts {
        let a = eval1(&mut fis, &[d, v]);
        let b = eval1(&mut fis, &[-d, -v]);
        w = w.max((a + b).abs() / range);
    }
    eprintln!("study 001 oddness: max |f(d, v) + f(-d, -v)| / range = {w:.1e}");
    assert!(w < 1e-9, "{w:e}");
    // The sign convention: a positive velocity at zero deflection gives a positive force.
    assert!(eval1(&mut fis, &[0.0, 0.4]) > 0.0);
    assert_eq!(eval1(&mut fis, &[0.0, 0.0]), 0.0);
}

#[test]
fn inputs_are_clamped_to_the_universe() {
    let mut fis = study();
    let at_end = eval1(&mut fis, &[0.08, -0.8]);
    assert_eq!(eval1(&mut fis, &[0.5, -7.0]), at_end);
    assert_eq!(eval1(&mut fis, &[f64::INFINITY, f64::NEG_INFINITY]), at_end);
    let mut y = [0.0];
    let e = fis.eval(&[f64::NAN, 0.0], &mut y).expect_err("rejected");
    assert!(e.to_string().contains("input `deflection`"), "{e}");
    let e = fis.eval(&[0.0], &mut y).expect_err("rejected");
    assert!(e.to_string().contains("takes 2 inputs"), "{e}");
}

#[test]
fn membership_shapes_at_hand_checked_points() {
    let close = |a: f64, b: f64| assert!((a - b).abs() < 1e-15, "{a} != {b}");
    let tri = Membership::triangle("p", &[0.0, 1.0, 3.0]).expect("triangle");
    for (x, m) in [
        (-1.0, 0.0),
        (0.0, 0.0),
        (0.25, 0.25),
        (1.0, 1.0),
        (2.0, 0.5),
        (3.0, 0.0),
        (4.0, 0.0),
    ] {
        close(tri.eval(x), m);
    }
    // Shoulders: vertical edge at the peak.
    let left = Membership::triangle("p", &[0.0, 0.0, 2.0]).expect("left shoulder");
    close(left.eval(0.0), 1.0);
    close(left.eval(-1e-9), 0.0);
    close(left.eval(0.5), 0.75);
    let right = Membership::triangle("p", &[-2.0, 0.0, 0.0]).expect("right shoulder");
    close(right.eval(0.0), 1.0);
    close(right.eval(-1.0), 0.5);
    close(right.eval(1e-9), 0.0);
    let trap = Membership::trapezoid("p", &[0.0, 1.0, 2.0, 4.0]).expect("trapezoid");
    for (x, m) in [
        (-0.5, 0.0),
        (0.5, 0.5),
        (1.0, 1.0),
        (1.7, 1.0),
        (2.0, 1.0),
        (3.0, 0.5),
        (3.5, 0.25),
        (4.0, 0.0),
        (5.0, 0.0),
    ] {
        close(trap.eval(x), m);
    }
    let edge = Membership::trapezoid("p", &[0.0, 0.0, 1.0, 1.0]).expect("rectangle");
    close(edge.eval(0.0), 1.0);
    close(edge.eval(1.0), 1.0);
    close(edge.eval(1.0 + 1e-12), 0.0);
    let g = Membership::gaussian("p", 1.0, 2.0).expect("gaussian");
    close(g.eval(1.0), 1.0);
    close(g.eval(3.0), (-0.5f64).exp());
    close(g.eval(-3.0), (-2.0f64).exp());
    // Superlevel sets used by mean-of-maximum.
    assert_eq!(tri.superlevel(0.5), (0.5, 2.0));
    assert_eq!(trap.superlevel(0.5), (0.5, 3.0));
    let (a, b) = g.superlevel((-0.5f64).exp());
    close(a, -1.0);
    close(b, 3.0);
}

#[test]
fn no_rule_fired_gives_the_configured_value_or_the_midpoint() {
    // handmade.toml: y's terms leave a gap at |y| < 0.2, no_rule_output = -1.
    let mut fis = handmade();
    for m in [
        Defuzzification::Centroid,
        Defuzzification::Bisector,
        Defuzzification::Mom,
        Defuzzification::Som,
        Defuzzification::Lom,
    ] {
        fis.set_defuzzification(m);
        assert_eq!(eval1(&mut fis, &[3.0, 0.1]), -1.0, "{m:?}");
        assert_eq!(eval1(&mut fis, &[9.0, -0.19]), -1.0, "{m:?}");
    }
    // Without no_rule_output: the middle of the output universe, as MATLAB's evalfis.
    let text = r#"
schema_version = 1
[[inputs]]
name = "x"
universe = [0, 1]
terms.a = { type = "triangle", points = [0, 0, 0.4] }
[[outputs]]
name = "y"
universe = [2, 10]
terms.b = { type = "triangle", points = [2, 4, 6] }
[[rules]]
if = { x = "a" }
then = { y = "b" }
"#;
    let mut fis = Fis::from_toml_str(text).expect("FIS");
    assert_eq!(fis.no_rule_output(0), Some(6.0));
    assert_eq!(eval1(&mut fis, &[0.7]), 6.0);
    assert!((eval1(&mut fis, &[0.0]) - 4.0).abs() < 1e-9);
    // A rule of weight 0 never fires.
    let mut fis = Fis::from_toml_str(
        &text.replace("then = { y = \"b\" }", "then = { y = \"b\" }\nweight = 0"),
    )
    .expect("FIS");
    assert_eq!(eval1(&mut fis, &[0.0]), 6.0);
}

#[test]
fn eval_named_checks_names() {
    let mut fis = study();
    let mut m = BTreeMap::new();
    m.insert("deflection".to_string(), 0.01);
    m.insert("velocity".to_string(), 0.2);
    let out = fis.eval_named(&m).expect("eval_named");
    assert_eq!(out.keys().collect::<Vec<_>>(), ["force"]);
    assert_eq!(out["force"], eval1(&mut fis, &[0.01, 0.2]));
    m.insert("speed".to_string(), 1.0);
    let e = fis.eval_named(&m).expect_err("rejected").to_string();
    assert!(
        e.contains("input `speed`") && e.contains("allowed: deflection, velocity"),
        "{e}"
    );
    m.remove("speed");
    m.remove("velocity");
    let e = fis.eval_named(&m).expect_err("rejected").to_string();
    assert!(
        e.contains("input `velocity`") && e.contains("missing"),
        "{e}"
    );
}

#[test]
fn operator_aliases_and_matlab_names() {
    let mut fis = handmade();
    let text = std::fs::read_to_string(common::fixture("fuzzy/handmade.toml"))
        .expect("handmade")
        .replace("and = \"product\"", "and = \"prod\"")
        .replace("\"trapezoid\"", "\"trapmf\"")
        .replace("\"gaussian\"", "\"gaussmf\"")
        .replace("\"triangle\"", "\"trimf\"");
    let mut alias = Fis::from_toml_str(&text).expect("aliases");
    for p in [[1.0, -0.8], [5.5, 0.5], [8.0, 0.9]] {
        assert_eq!(eval1(&mut fis, &p), eval1(&mut alias, &p));
    }
}

/// A small valid FIS that the validation cases break one key at a time.
const BASE: &str = r#"
schema_version = 1
[options]
and = "min"
defuzzification = "centroid"
points = 101
[[inputs]]
name = "e"
universe = [-1, 1]
[inputs.terms]
N = { type = "triangle", points = [-1, -1, 0] }
Z = { type = "triangle", points = [-1, 0, 1] }
P = { type = "triangle", points = [0, 1, 1] }
[[inputs]]
name = "de"
universe = [-1, 1]
[inputs.terms]
N = { type = "trapezoid", points = [-1, -1, -0.5, 0] }
P = { type = "gaussian", mean = 1, sigma = 0.5 }
[[outputs]]
name = "u"
universe = [-10, 10]
[outputs.terms]
N = { type = "triangle", points = [-10, -10, 0] }
P = { type = "triangle", points = [0, 10, 10] }
[[rules]]
if = { e = "N", de = "N" }
then = { u = "N" }
weight = 0.5
[rule_table]
rows = "e"
columns = "de"
output = "u"
header = ["N", "P"]
[rule_table.cells]
N = ["N", "N"]
Z = ["N", "P"]
P = ["P", "P"]
"#;

fn invalid(text: &str) -> (String, String) {
    match Fis::from_toml_str(text) {
        Ok(_) => panic!("accepted, but should be rejected:\n{text}"),
        Err(Error::Invalid { path, message }) => (path, message),
        Err(e) => panic!("not an Invalid error: {e}"),
    }
}

#[test]
fn base_fis_is_valid() {
    let mut fis = Fis::from_toml_str(BASE).expect("BASE");
    assert_eq!(fis.rules().len(), 7);
    assert_eq!(fis.points(), 101);
    let v = eval1(&mut fis, &[-0.9, -0.9]);
    assert!(v < 0.0, "{v}");
}

#[test]
fn validation_errors_are_located() {
    let cases: &[(&str, &str, &str, &str)] = &[
        // (replace, with, expected path, expected message fragment)
        (
            "schema_version = 1",
            "schema_version = 2",
            "schema_version",
            "allowed: 1",
        ),
        ("schema_version = 1", "", "schema_version", "missing"),
        ("points = 101", "points = 1", "options.points", "from 2 to"),
        (
            "and = \"min\"",
            "and = \"max\"",
            "options.and",
            "allowed: `min`, `prod`, `product`",
        ),
        (
            "defuzzification = \"centroid\"",
            "defuzzification = \"middle\"",
            "options.defuzzification",
            "allowed: `centroid`, `bisector`, `mom`, `som`, `lom`",
        ),
        (
            "[options]",
            "[options]\nimplication = \"prod\"",
            "options.implication",
            "allowed: `min`",
        ),
        (
            "[options]",
            "[options]\nsmoothing = 1",
            "options.smoothing",
            "unknown field",
        ),
        (
            "N = { type = \"triangle\", points = [-1, -1, 0] }",
            "N = { type = \"triangle\", points = [-1, 0.5, 0] }",
            "inputs[0].terms.N.points",
            "a <= b <= c",
        ),
        (
            "N = { type = \"triangle\", points = [-1, -1, 0] }",
            "N = { type = \"triangle\", points = [-1, 0] }",
            "inputs[0].terms.N.points",
            "needs 3 points",
        ),
        (
            "N = { type = \"triangle\", points = [-1, -1, 0] }",
            "N = { type = \"triangle\", points = [-1, nan, 0] }",
            "inputs[0].terms.N.points",
            "finite",
        ),
        (
            "N = { type = \"trapezoid\", points = [-1, -1, -0.5, 0] }",
            "N = { type = \"trapezoid\", points = [-1, -0.4, -0.5, 0] }",
            "inputs[1].terms.N.points",
            "a <= b <= c <= d",
        ),
        ("sigma = 0.5", "sigma = 0", "inputs[1].terms.P.sigma", "> 0"),
        (
            "mean = 1,",
            "mean = inf,",
            "inputs[1].terms.P.mean",
            "finite",
        ),
        (
            "P = { type = \"gaussian\", mean = 1, sigma = 0.5 }",
            "P = { type = \"bell\", mean = 1, sigma = 0.5 }",
            "inputs[1].terms.P.type",
            "allowed: `triangle`",
        ),
        (
            "name = \"e\"\nuniverse = [-1, 1]",
            "name = \"e\"\nuniverse = [1, 1]",
            "inputs[0].universe",
            "min < max",
        ),
        (
            "name = \"u\"\nuniverse = [-10, 10]",
            "name = \"u\"\nuniverse = [-10]",
            "outputs[0].universe",
            "[min, max]",
        ),
        (
            "name = \"de\"",
            "name = \"e\"",
            "inputs[1].name",
            "duplicate variable name `e`",
        ),
        (
            "name = \"u\"",
            "name = \"de\"",
            "outputs[0].name",
            "duplicate variable name `de`",
        ),
        (
            "name = \"de\"",
            "name = \"d e\"",
            "inputs[1].name",
            "without spaces",
        ),
        (
            "weight = 0.5",
            "weight = 1.5",
            "rules[0].weight",
            "from 0 to 1",
        ),
        (
            "weight = 0.5",
            "weight = -0.1",
            "rules[0].weight",
            "from 0 to 1",
        ),
        (
            "if = { e = \"N\", de = \"N\" }",
            "if = { e = \"N\", de = \"Q\" }",
            "rules[0].if.de",
            "unknown term `Q` of input `de`; allowed: N, P",
        ),
        (
            "if = { e = \"N\", de = \"N\" }",
            "if = { e = \"N\", speed = \"N\" }",
            "rules[0].if.speed",
            "unknown input `speed`; allowed: e, de",
        ),
        (
            "then = { u = \"N\" }",
            "then = { u = \"ZZ\" }",
            "rules[0].then.u",
            "unknown term `ZZ` of output `u`",
        ),
        (
            "then = { u = \"N\" }",
            "then = { }",
            "rules[0].then",
            "at least one output",
        ),
        (
            "then = { u = \"N\" }",
            "then = { u = \"N\" }\nelse = 1",
            "rules[0].else",
            "unknown field",
        ),
        (
            "header = [\"N\", \"P\"]",
            "header = [\"N\"]",
            "rule_table.header",
            "has 1 column terms",
        ),
        (
            "header = [\"N\", \"P\"]",
            "header = [\"P\"]",
            "rule_table.header",
            "and the table needs each exactly once; missing: N",
        ),
        (
            "header = [\"N\", \"P\"]",
            "header = [\"N\", \"N\"]",
            "rule_table.header[1]",
            "appears twice",
        ),
        (
            "header = [\"N\", \"P\"]",
            "header = [\"N\", \"Z\"]",
            "rule_table.header[1]",
            "unknown term `Z` of input `de`",
        ),
        (
            "Z = [\"N\", \"P\"]\n",
            "",
            "rule_table.cells",
            "missing row `Z`",
        ),
        (
            "Z = [\"N\", \"P\"]",
            "Z = [\"N\", \"P\"]\nQ = [\"N\", \"P\"]",
            "rule_table.cells.Q",
            "unknown term `Q` of input `e`",
        ),
        (
            "Z = [\"N\", \"P\"]",
            "Z = [\"N\"]",
            "rule_table.cells.Z",
            "has 1 entries; the header has 2 columns",
        ),
        (
            "Z = [\"N\", \"P\"]",
            "Z = [\"N\", \"X\"]",
            "rule_table.cells.Z[1]",
            "unknown term `X` of output `u`",
        ),
        (
            "rows = \"e\"",
            "rows = \"de\"",
            "rule_table.columns",
            "different input",
        ),
        (
            "output = \"u\"",
            "output = \"v\"",
            "rule_table.output",
            "unknown output `v`; allowed: u",
        ),
        (
            "rows = \"e\"",
            "rows = \"x\"",
            "rule_table.rows",
            "unknown input `x`",
        ),
        (
            "name = \"u\"\nuniverse = [-10, 10]",
            "name = \"u\"\nuniverse = [-10, 10]\nno_rule_output = nan",
            "outputs[0].no_rule_output",
            "finite",
        ),
        (
            "name = \"e\"\nuniverse = [-1, 1]",
            "name = \"e\"\nuniverse = [-1, 1]\nno_rule_output = 0",
            "inputs[0].no_rule_output",
            "unknown field",
        ),
    ];
    for (from, to, path, fragment) in cases {
        assert!(BASE.contains(from), "case text not in BASE: {from}");
        let text = BASE.replacen(from, to, 1);
        let (p, m) = invalid(&text);
        assert_eq!(p, *path, "replacing {from:?} with {to:?}: message {m:?}");
        assert!(
            m.contains(fragment),
            "{path}: message {m:?} lacks {fragment:?}"
        );
        assert!(!m.contains('\n'), "{path}: message is not one line: {m:?}");
    }
}

#[test]
fn no_rules_and_duplicate_terms_are_rejected() {
    let start = BASE.find("[[rules]]").expect("rules");
    let (p, m) = invalid(&BASE[..start]);
    assert_eq!(p, "rules");
    assert!(m.contains("[[rules]] tables or a [rule_table]"), "{m}");
    // A duplicate term name is a duplicate TOML key: a syntax error with its position.
    let text = BASE.replacen(
        "Z = { type = \"triangle\", points = [-1, 0, 1] }",
        "Z = { type = \"triangle\", points = [-1, 0, 1] }\nZ = { type = \"triangle\", points = [-1, 0, 1] }",
        1,
    );
    let (p, m) = invalid(&text);
    assert_eq!(p, "(syntax)");
    assert!(m.contains("duplicate key"), "{m}");
    assert!(m.contains("line"), "{m}");
}

#[test]
fn surface_is_n_by_n_with_the_first_input_slowest() {
    let mut fis = study();
    let s = fis.surface(5).expect("surface");
    assert_eq!(s.inputs, ["deflection".to_string(), "velocity".to_string()]);
    assert_eq!(s.x, grid(-0.08, 0.08, 5));
    assert_eq!(s.y, grid(-0.8, 0.8, 5));
    let csv = s.to_csv();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "deflection,velocity,force");
    assert_eq!(lines.len(), 1 + 25);
    for (k, line) in lines[1..].iter().enumerate() {
        let cells: Vec<f64> = line
            .split(',')
            .map(|c| c.parse().expect("number"))
            .collect();
        assert_eq!(cells.len(), 3);
        let (i, j) = (k / 5, k % 5);
        assert_eq!(cells[0], s.x[i], "row {k}: first input varies slowest");
        assert_eq!(cells[1], s.y[j], "row {k}");
        assert_eq!(cells[2], eval1(&mut fis, &[s.x[i], s.y[j]]));
    }
    assert_eq!(
        lines[1],
        format!("-0.08,-0.8,{}", eval1(&mut fis, &[-0.08, -0.8]))
    );
    // Grid ends are the universe ends; the centre cell of an odd grid is (0, 0) -> 0.
    assert_eq!(lines[13], "0,0,0");
    // Limits.
    assert!(fis.surface(1).is_err());
    let mut one = Fis::from_toml_str(
        r#"
schema_version = 1
[[inputs]]
name = "x"
universe = [0, 1]
terms.a = { type = "triangle", points = [0, 0, 1] }
[[outputs]]
name = "y"
universe = [0, 1]
terms.b = { type = "triangle", points = [0, 1, 1] }
[[rules]]
if = { x = "a" }
then = { y = "b" }
"#,
    )
    .expect("one-input FIS");
    let e = one.surface(3).expect_err("rejected").to_string();
    assert!(e.contains("exactly two inputs"), "{e}");
}

#[test]
fn surface_has_one_column_per_output() {
    let text = BASE.replace(
        "[[rules]]",
        "[[outputs]]\nname = \"w\"\nuniverse = [0, 1]\nterms.L = { type = \"triangle\", points = [0, 0, 1] }\n[[rules]]",
    ) + "\n[[rules]]\nif = { e = \"P\" }\nthen = { w = \"L\" }\n";
    let mut fis = Fis::from_toml_str(&text).expect("two outputs");
    let s = fis.surface(3).expect("surface");
    let csv = s.to_csv();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "e,de,u,w");
    assert_eq!(lines.len(), 10);
    // Where e is not P the second output's rule does not fire: its midpoint, 0.5.
    assert!(lines[1].ends_with(",0.5"), "{}", lines[1]);
}

#[test]
fn evaluation_cost_in_this_build() {
    // Informational: the time per evaluation of the study 001 controller in the build
    // under test (debug for `cargo test`, so far slower than release).
    let mut fis = study();
    let n = 20_000;
    let mut y = [0.0];
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        let d = 0.07 * ((k as f64) * 0.001).sin();
        let v = 0.7 * ((k as f64) * 0.0013).cos();
        fis.eval(&[d, v], &mut y).expect("eval");
        acc += y[0];
    }
    let per = t0.elapsed().as_secs_f64() / n as f64;
    eprintln!(
        "study 001 eval: {:.2} us per call (this build), checksum {acc:.3}",
        per * 1e6
    );
    assert!(acc.is_finite());
}

#[test]
fn programmatic_parts_are_checked_too() {
    use ridelab::fuzzy::{FisParts, Rule, Term, Variable};
    let var = |name: &str, terms: Vec<Term>| Variable {
        name: name.into(),
        unit: String::new(),
        universe: (0.0, 1.0),
        terms,
    };
    let tri = |name: &str, a: f64, b: f64, c: f64| Term {
        name: name.into(),
        mf: Membership::Triangle { a, b, c },
    };
    let parts = |inputs: Vec<Term>| FisParts {
        name: "p".into(),
        description: String::new(),
        inputs: vec![var("x", inputs)],
        outputs: vec![var("y", vec![tri("a", 0.0, 0.5, 1.0)])],
        no_rule_output: vec![0.5],
        rules: vec![Rule {
            antecedents: vec![(0, 0)],
            consequents: vec![(0, 0)],
            weight: 1.0,
        }],
        and: Default::default(),
        defuzzification: Default::default(),
        points: 1001,
    };
    let mut fis = Fis::new(parts(vec![tri("a", 0.0, 0.0, 1.0)])).expect("valid parts");
    assert!((eval1(&mut fis, &[0.0]) - 0.5).abs() < 1e-12);
    let e = Fis::new(parts(vec![tri("a", 0.0, 2.0, 1.0)]))
        .expect_err("bad triangle")
        .to_string();
    assert!(e.starts_with("inputs[0].terms.a.points:"), "{e}");
    let e = Fis::new(parts(vec![
        tri("a", 0.0, 0.0, 1.0),
        tri("a", 0.0, 1.0, 1.0),
    ]))
    .expect_err("duplicate term")
    .to_string();
    assert!(e.contains("duplicate term name `a`"), "{e}");
    let mut p = parts(vec![tri("a", 0.0, 0.0, 1.0)]);
    p.rules[0].antecedents = vec![(0, 3)];
    let e = Fis::new(p).expect_err("bad index").to_string();
    assert!(e.starts_with("rules[0]:"), "{e}");
}
