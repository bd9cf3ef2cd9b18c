//! `ridelab fis eval FIS.toml --input NAME=VALUE ...` and
//! `ridelab fis surface FIS.toml --out DIR [--points N]`: evaluate a Mamdani fuzzy
//! inference system (ridelab::fuzzy) at one point, or on an N×N grid.
//!
//! The control surface is drawn as two families of line plots per output (output against
//! the second input, one line per value of the first, and the other way round), with the
//! existing line-plot renderer: a reader can take values off them, which a heat map does
//! not allow, and they need no second renderer.

use crate::error::{CliError, CliResult};
use crate::figures::write_plot;
use crate::output::{json, OutDir, Staging};
use crate::report::{render_html, Block, HeatMap, PlotSpec, Series};
use ridelab::fuzzy::{grid, Fis, Membership, Surface, Variable, MAX_SURFACE_POINTS};
use ridelab::Error;
use std::collections::BTreeMap;
use std::path::Path;

/// Lines per family in the surface plots (fewer when the grid is smaller).
const FAMILY_LINES: usize = 7;
/// Points per membership-function curve in the report.
const MF_POINTS: usize = 401;

fn load(file: &Path) -> CliResult<Fis> {
    let f = file.display().to_string();
    Fis::from_file(file).map_err(|e| CliError::new(&f, e))
}

/// Parses `NAME=VALUE` arguments against the FIS's inputs: every input exactly once, each
/// value a finite number.
pub fn parse_inputs(file: &Path, fis: &Fis, inputs: &[String]) -> CliResult<BTreeMap<String, f64>> {
    let f = file.display().to_string();
    let allowed = fis.input_names().join(", ");
    let err = |path: String, msg: String| CliError::new(&f, Error::invalid(path, msg));
    let mut out = BTreeMap::new();
    for arg in inputs {
        let path = format!("--input {arg}");
        let Some((name, value)) = arg.split_once('=') else {
            return Err(err(
                path,
                format!("expected NAME=VALUE with NAME one of: {allowed}"),
            ));
        };
        let name = name.trim();
        if !fis.input_names().contains(&name) {
            return Err(err(
                path,
                format!("unknown input `{name}`; allowed: {allowed}"),
            ));
        }
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| err(path.clone(), format!("`{}` is not a number", value.trim())))?;
        if !v.is_finite() {
            return Err(err(path, format!("must be a finite number, got {v}")));
        }
        if out.insert(name.to_string(), v).is_some() {
            return Err(err(path, format!("input `{name}` is given twice")));
        }
    }
    for name in fis.input_names() {
        if !out.contains_key(name) {
            return Err(err(
                "--input".into(),
                format!("missing {name}=VALUE; every input needs a value: {allowed}"),
            ));
        }
    }
    Ok(out)
}

/// `ridelab fis eval`: prints `{"<output name>": number, ...}`.
pub fn eval(file: &Path, inputs: &[String]) -> CliResult<()> {
    let f = file.display().to_string();
    let mut fis = load(file)?;
    let named = parse_inputs(file, &fis, inputs)?;
    let result = fis.eval_named(&named).map_err(|e| CliError::new(&f, e))?;
    let mut obj = serde_json::Map::new();
    for (name, v) in result {
        obj.insert(name, serde_json::json!(v + 0.0));
    }
    print!("{}", json(&serde_json::Value::Object(obj)));
    Ok(())
}

/// A number with about four significant digits, for legends.
fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

fn with_unit(v: f64, var: &Variable) -> String {
    if var.unit.is_empty() {
        short(v)
    } else {
        format!("{} {}", short(v), var.unit)
    }
}

/// A file-name-safe version of a variable name.
fn file_part(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Evenly spread indices into a grid of `n` points, both ends included.
fn family_indices(n: usize) -> Vec<usize> {
    let k = n.min(FAMILY_LINES);
    let mut v: Vec<usize> = (0..k)
        .map(|j| ((j * (n - 1)) as f64 / (k - 1) as f64).round() as usize)
        .collect();
    v.dedup();
    v
}

/// Output `o` against one input, one line per grid value of the other (`along_first`:
/// the first input on the x axis).
fn family(fis: &Fis, s: &Surface, o: usize, along_first: bool) -> PlotSpec {
    let (a, b) = (&fis.inputs()[0], &fis.inputs()[1]);
    let out = &fis.outputs()[o];
    let (xvar, lvar, xs, ls) = if along_first {
        (a, b, &s.x, &s.y)
    } else {
        (b, a, &s.y, &s.x)
    };
    let mut spec = PlotSpec::new(
        format!(
            "{} against {}, one line per {}",
            out.name, xvar.name, lvar.name
        ),
        xvar.label(),
        out.label(),
    );
    for li in family_indices(ls.len()) {
        let y: Vec<f64> = (0..xs.len())
            .map(|xi| {
                if along_first {
                    s.at(o, xi, li)
                } else {
                    s.at(o, li, xi)
                }
            })
            .collect();
        spec = spec.with_series(Series::new(
            format!("{} = {}", lvar.name, with_unit(ls[li], lvar)),
            xs.clone(),
            y,
        ));
    }
    spec
}

/// The terms of one variable over its universe.
fn terms_plot(kind: &str, var: &Variable) -> PlotSpec {
    let x = grid(var.universe.0, var.universe.1, MF_POINTS);
    let mut spec = PlotSpec::new(
        format!("{kind} {}: membership functions", var.name),
        var.label(),
        "membership [-]",
    );
    for t in &var.terms {
        let y: Vec<f64> = x.iter().map(|&xi| t.mf.eval(xi)).collect();
        spec = spec.with_series(Series::new(t.name.clone(), x.clone(), y));
    }
    spec
}

fn mf_text(mf: &Membership) -> String {
    match *mf {
        Membership::Triangle { a, b, c } => {
            format!("triangle [{}, {}, {}]", short(a), short(b), short(c))
        }
        Membership::Trapezoid { a, b, c, d } => format!(
            "trapezoid [{}, {}, {}, {}]",
            short(a),
            short(b),
            short(c),
            short(d)
        ),
        Membership::Gaussian { mean, sigma } => {
            format!("gaussian mean {}, sigma {}", short(mean), short(sigma))
        }
    }
}

fn rule_rows(fis: &Fis) -> Vec<Vec<String>> {
    fis.rules()
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let when: Vec<String> = r
                .antecedents
                .iter()
                .map(|&(v, t)| {
                    let var = &fis.inputs()[v];
                    format!("{} is {}", var.name, var.terms[t].name)
                })
                .collect();
            let then: Vec<String> = r
                .consequents
                .iter()
                .map(|&(v, t)| {
                    let var = &fis.outputs()[v];
                    format!("{} is {}", var.name, var.terms[t].name)
                })
                .collect();
            vec![
                (k + 1).to_string(),
                when.join(" and "),
                then.join(", "),
                format!("{}", r.weight),
            ]
        })
        .collect()
}

/// `ridelab fis surface`: `surface.csv` (N×N grid, first input slowest), the control
/// surface plots, membership-function plots and `report.html`.
pub fn surface(file: &Path, out: &OutDir, points: usize) -> CliResult<()> {
    let f = file.display().to_string();
    if !(2..=MAX_SURFACE_POINTS).contains(&points) {
        return Err(CliError::plain(format!(
            "--points: need 2 to {MAX_SURFACE_POINTS}, got {points}"
        )));
    }
    let mut fis = load(file)?;
    let s = fis.surface(points).map_err(|e| CliError::new(&f, e))?;
    let stage = Staging::new(out)?;
    stage.write("surface.csv", s.to_csv())?;
    let (a, b) = (&fis.inputs()[0], &fis.inputs()[1]);
    let mut blocks = vec![
        Block::Paragraph(fis.description().to_string()),
        Block::KeyValues(vec![
            ("FIS".into(), fis.name().to_string()),
            ("file".into(), f.clone()),
            ("ridelab version".into(), env!("CARGO_PKG_VERSION").into()),
            (
                "operators".into(),
                format!(
                    "AND = {}, implication = min, aggregation = max, defuzzification = {} ({} grid points)",
                    match fis.and_operator() {
                        ridelab::fuzzy::AndOperator::Min => "min",
                        ridelab::fuzzy::AndOperator::Product => "product",
                    },
                    fis.defuzzification().name(),
                    fis.points()
                ),
            ),
            ("rules".into(), fis.rules().len().to_string()),
            (
                "grid".into(),
                format!(
                    "{points} × {points}: {} from {} to {}, {} from {} to {}",
                    a.name,
                    with_unit(a.universe.0, a),
                    with_unit(a.universe.1, a),
                    b.name,
                    with_unit(b.universe.0, b),
                    with_unit(b.universe.1, b)
                ),
            ),
        ]),
    ];
    for (o, var) in fis.outputs().iter().enumerate() {
        let name = file_part(&var.name);
        blocks.push(Block::Heading(format!("Control surface: {}", var.name)));
        // The whole surface at a glance (study 001's Figure 15 draws it in 3-D).
        let map = HeatMap {
            title: format!("{} over {} and {}", var.name, a.name, b.name),
            x_label: a.label(),
            y_label: b.label(),
            z_label: var.label(),
            x: s.x.clone(),
            y: s.y.clone(),
            z: (0..s.x.len())
                .map(|i| (0..s.y.len()).map(|j| s.at(o, i, j)).collect())
                .collect(),
        };
        map.write_svg(&stage.path(&format!("plots/surface_{name}_map.svg"))?)?;
        map.write_png(&stage.path(&format!("plots/surface_{name}_map.png"))?)?;
        blocks.push(Block::Svg(map.svg_string()?));
        for (along_first, x) in [(false, b), (true, a)] {
            let spec = family(&fis, &s, o, along_first);
            let svg = write_plot(
                &stage,
                &format!("surface_{name}_vs_{}", file_part(&x.name)),
                &spec,
            )?;
            blocks.push(Block::Svg(svg));
        }
    }
    blocks.push(Block::Heading("Membership functions".into()));
    let vars = fis
        .inputs()
        .iter()
        .map(|v| ("input", v))
        .chain(fis.outputs().iter().map(|v| ("output", v)));
    let mut term_rows = Vec::new();
    for (kind, var) in vars {
        let svg = write_plot(
            &stage,
            &format!("terms_{}", file_part(&var.name)),
            &terms_plot(kind, var),
        )?;
        blocks.push(Block::Svg(svg));
        for t in &var.terms {
            term_rows.push(vec![var.name.clone(), t.name.clone(), mf_text(&t.mf)]);
        }
    }
    blocks.push(Block::Table {
        headers: vec![
            "variable".into(),
            "term".into(),
            "membership function".into(),
        ],
        rows: term_rows,
    });
    blocks.push(Block::Heading("Rules".into()));
    blocks.push(Block::Table {
        headers: vec!["#".into(), "if".into(), "then".into(), "weight".into()],
        rows: rule_rows(&fis),
    });
    if let Ok(text) = std::fs::read_to_string(file) {
        blocks.push(Block::Heading("FIS file".into()));
        blocks.push(Block::Pre(text));
    }
    stage.write(
        "report.html",
        render_html(&format!("ridelab fis surface: {}", fis.name()), &blocks),
    )?;
    let dir = stage.commit()?;
    eprintln!("wrote {}", dir.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers() {
        assert_eq!(short(0.0), "0");
        assert_eq!(short(-0.05333333333333333), "-0.05333");
        assert_eq!(short(3000.0), "3000");
        assert_eq!(short(0.8), "0.8");
        assert_eq!(short(-1e-17), "0");
    }

    fn study() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../studies/fullcar-mr-fuzzy/fuzzy.toml")
    }

    fn args(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn input_arguments_are_checked() {
        let file = study();
        let fis = load(&file).expect("study FIS");
        let ok = parse_inputs(&file, &fis, &args(&["deflection=0.01", "velocity = -0.2"]))
            .expect("valid inputs");
        assert_eq!(ok["velocity"], -0.2);
        for (given, want) in [
            (vec!["deflection=0.01"], "--input: missing velocity=VALUE"),
            (
                vec!["deflection=0.01", "speed=1"],
                "unknown input `speed`; allowed: deflection, velocity",
            ),
            (
                vec!["deflection=abc", "velocity=0"],
                "`abc` is not a number",
            ),
            (vec!["deflection", "velocity=0"], "expected NAME=VALUE"),
            (
                vec!["deflection=nan", "velocity=0"],
                "must be a finite number",
            ),
            (
                vec!["deflection=0", "deflection=1", "velocity=0"],
                "given twice",
            ),
        ] {
            let e = parse_inputs(&file, &fis, &args(&given))
                .expect_err("rejected")
                .to_string();
            assert!(e.starts_with(&file.display().to_string()), "{e}");
            assert!(e.contains(want), "{given:?}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
        eval(&file, &args(&["deflection=0.01", "velocity=0.2"])).expect("eval");
    }

    #[test]
    fn surface_writes_csv_plots_and_report() {
        let dir = std::env::temp_dir().join(format!("ridelab-fis-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let out = |force: bool| {
            let replace = crate::output::Replace::from_flags(force, false);
            OutDir::new(&dir, replace, &[])
        };
        surface(&study(), &out(false), 11).expect("surface");
        let csv = std::fs::read_to_string(dir.join("surface.csv")).expect("surface.csv");
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "deflection,velocity,force");
        assert_eq!(lines.len(), 1 + 121);
        assert!(lines[1].starts_with("-0.08,-0.8,"), "{}", lines[1]);
        assert!(lines[2].starts_with("-0.08,-0.64"), "{}", lines[2]);
        for name in [
            "surface_force_vs_velocity",
            "surface_force_vs_deflection",
            "surface_force_map",
            "terms_deflection",
            "terms_velocity",
            "terms_force",
        ] {
            for ext in ["svg", "png"] {
                let p = dir.join(format!("plots/{name}.{ext}"));
                assert!(p.is_file(), "{} missing", p.display());
            }
        }
        let html = std::fs::read_to_string(dir.join("report.html")).expect("report");
        assert!(html.contains("Control surface: force"));
        // Refused when non-empty, replaced with force; bad --points.
        assert!(surface(&study(), &out(false), 11).is_err());
        surface(&study(), &out(true), 3).expect("forced");
        let e = surface(&study(), &out(true), 1)
            .expect_err("points")
            .to_string();
        assert!(e.contains("--points"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn family_spreads_over_the_grid() {
        assert_eq!(family_indices(2), vec![0, 1]);
        assert_eq!(family_indices(21), vec![0, 3, 7, 10, 13, 17, 20]);
    }
}
