//! FIS files: the TOML schema (serde types, unknown keys rejected) and its validation into
//! [`FisParts`] with located errors. The format is documented in [`crate::fuzzy`].

use super::mamdani::{
    AndOperator, Defuzzification, Fis, FisParts, Rule, Term, Variable, DEFAULT_POINTS, MAX_POINTS,
};
use super::membership::Membership;
use crate::error::{require_finite, Error, Result};
use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use toml::Value;

/// The FIS file version this ridelab reads.
pub const SCHEMA_VERSION: i64 = 1;

/// A whole FIS file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FisSpec {
    pub schema_version: i64,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub options: OptionsSpec,
    pub inputs: Vec<InputSpec>,
    pub outputs: Vec<OutputSpec>,
    #[serde(default)]
    pub rules: Vec<RuleSpec>,
    #[serde(default)]
    pub rule_table: Option<RuleTableSpec>,
}

/// `[options]`: the operators. Every key is optional.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptionsSpec {
    /// `"min"` (default) or `"product"` (alias `"prod"`).
    #[serde(default)]
    pub and: Option<AndOperator>,
    /// Only `"min"` (stated for readers; MATLAB's default).
    #[serde(default)]
    pub implication: Option<Implication>,
    /// Only `"max"` (stated for readers; MATLAB's default).
    #[serde(default)]
    pub aggregation: Option<Aggregation>,
    /// `"centroid"` (default), `"bisector"`, `"mom"`, `"som"`, `"lom"`.
    #[serde(default)]
    pub defuzzification: Option<Defuzzification>,
    /// Grid points over each output universe for centroid and bisector (default 1001).
    #[serde(default)]
    pub points: Option<i64>,
}

/// Implication operator: only min.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Implication {
    Min,
}

/// Aggregation operator: only max.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Aggregation {
    Max,
}

/// `[[inputs]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputSpec {
    pub name: String,
    #[serde(default)]
    pub unit: String,
    pub universe: Vec<f64>,
    pub terms: BTreeMap<String, MfSpec>,
}

/// `[[outputs]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    pub name: String,
    #[serde(default)]
    pub unit: String,
    pub universe: Vec<f64>,
    pub terms: BTreeMap<String, MfSpec>,
    /// Returned when no rule fires; default: the middle of the universe.
    #[serde(default)]
    pub no_rule_output: Option<f64>,
}

/// One term's membership function.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum MfSpec {
    /// `{ type = "triangle", points = [a, b, c] }` (alias `"trimf"`).
    #[serde(alias = "trimf")]
    Triangle { points: Vec<f64> },
    /// `{ type = "trapezoid", points = [a, b, c, d] }` (alias `"trapmf"`).
    #[serde(alias = "trapmf")]
    Trapezoid { points: Vec<f64> },
    /// `{ type = "gaussian", mean = m, sigma = s }` (alias `"gaussmf"`).
    #[serde(alias = "gaussmf")]
    Gaussian { mean: f64, sigma: f64 },
}

/// `[[rules]]`: `if = { input = "term", ... }`, `then = { output = "term", ... }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleSpec {
    #[serde(rename = "if")]
    pub when: BTreeMap<String, String>,
    pub then: BTreeMap<String, String>,
    /// In [0, 1]; default 1.
    #[serde(default)]
    pub weight: Option<f64>,
}

/// `[rule_table]`: one rule per cell, `IF rows is <row term> AND columns is <column
/// term> THEN output is <cell>`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleTableSpec {
    /// The input whose terms label the rows.
    pub rows: String,
    /// The input whose terms label the columns.
    pub columns: String,
    /// The output the cells name terms of.
    pub output: String,
    /// The column terms, in the order of the cells (each term of `columns` exactly once).
    pub header: Vec<String>,
    /// Row term → one output term per column (each term of `rows` exactly once).
    pub cells: BTreeMap<String, Vec<String>>,
}

fn check_name(path: &str, name: &str) -> Result<()> {
    if name.is_empty()
        || name
            .chars()
            .any(|c| c.is_whitespace() || ",=\"'".contains(c))
    {
        return Err(Error::invalid(
            path,
            format!("must be a non-empty name without spaces, commas, quotes or `=`, got {name:?}"),
        ));
    }
    Ok(())
}

fn universe(path: &str, u: &[f64]) -> Result<(f64, f64)> {
    match u {
        [lo, hi] if lo.is_finite() && hi.is_finite() && lo < hi => Ok((*lo, *hi)),
        _ => {
            let s: Vec<String> = u.iter().map(|v| format!("{v}")).collect();
            Err(Error::invalid(
                path,
                format!(
                    "must be [min, max] with finite numbers and min < max, got [{}]",
                    s.join(", ")
                ),
            ))
        }
    }
}

fn membership(path: &str, spec: &MfSpec) -> Result<Membership> {
    match spec {
        MfSpec::Triangle { points } => Membership::triangle(&format!("{path}.points"), points),
        MfSpec::Trapezoid { points } => Membership::trapezoid(&format!("{path}.points"), points),
        MfSpec::Gaussian { mean, sigma } => Membership::gaussian(path, *mean, *sigma),
    }
}

fn variable(
    path: &str,
    name: &str,
    unit: &str,
    u: &[f64],
    terms: &BTreeMap<String, MfSpec>,
) -> Result<Variable> {
    check_name(&format!("{path}.name"), name)?;
    let universe = universe(&format!("{path}.universe"), u)?;
    if terms.is_empty() {
        return Err(Error::invalid(
            format!("{path}.terms"),
            "at least one term is needed, e.g. NL = { type = \"triangle\", points = [a, b, c] }",
        ));
    }
    let mut out = Vec::with_capacity(terms.len());
    for (tname, spec) in terms {
        let tpath = format!("{path}.terms.{tname}");
        if tname.is_empty() {
            return Err(Error::invalid(tpath, "a term name must not be empty"));
        }
        out.push(Term {
            name: tname.clone(),
            mf: membership(&tpath, spec)?,
        });
    }
    // Left to right by the centre of each core (the file's order is not kept by TOML).
    out.sort_by(|p, q| {
        let cp = p.mf.core();
        let cq = q.mf.core();
        (cp.0 + cp.1)
            .total_cmp(&(cq.0 + cq.1))
            .then_with(|| p.name.cmp(&q.name))
    });
    Ok(Variable {
        name: name.to_string(),
        unit: unit.to_string(),
        universe,
        terms: out,
    })
}

fn find_var(vars: &[Variable], name: &str) -> Option<usize> {
    vars.iter().position(|v| v.name == name)
}

fn var_list(vars: &[Variable]) -> String {
    let v: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
    v.join(", ")
}

/// Resolves `(variable, term)` name pairs at `path.<variable>`.
fn resolve(
    path: &str,
    kind: &str,
    vars: &[Variable],
    pairs: &BTreeMap<String, String>,
) -> Result<Vec<(usize, usize)>> {
    if pairs.is_empty() {
        return Err(Error::invalid(
            path,
            format!(
                "must name at least one {kind} and its term, e.g. {{ {} = \"{}\" }}",
                vars[0].name, vars[0].terms[0].name
            ),
        ));
    }
    let mut out = Vec::with_capacity(pairs.len());
    for (vname, tname) in pairs {
        let p = format!("{path}.{vname}");
        let v = find_var(vars, vname).ok_or_else(|| {
            Error::invalid(
                &p,
                format!("unknown {kind} `{vname}`; allowed: {}", var_list(vars)),
            )
        })?;
        let t = vars[v].term_index(tname).ok_or_else(|| {
            Error::invalid(
                &p,
                format!(
                    "unknown term `{tname}` of {kind} `{vname}`; allowed: {}",
                    vars[v].term_list()
                ),
            )
        })?;
        out.push((v, t));
    }
    Ok(out)
}

fn table_rules(t: &RuleTableSpec, inputs: &[Variable], outputs: &[Variable]) -> Result<Vec<Rule>> {
    let input = |key: &str, name: &str| {
        find_var(inputs, name).ok_or_else(|| {
            Error::invalid(
                format!("rule_table.{key}"),
                format!("unknown input `{name}`; allowed: {}", var_list(inputs)),
            )
        })
    };
    let r = input("rows", &t.rows)?;
    let c = input("columns", &t.columns)?;
    if r == c {
        return Err(Error::invalid(
            "rule_table.columns",
            format!(
                "must name a different input than rows (both are `{}`)",
                t.rows
            ),
        ));
    }
    let o = find_var(outputs, &t.output).ok_or_else(|| {
        Error::invalid(
            "rule_table.output",
            format!(
                "unknown output `{}`; allowed: {}",
                t.output,
                var_list(outputs)
            ),
        )
    })?;
    let (rv, cv, ov) = (&inputs[r], &inputs[c], &outputs[o]);
    let mut cols = Vec::with_capacity(t.header.len());
    let mut seen = BTreeSet::new();
    for (j, name) in t.header.iter().enumerate() {
        let p = format!("rule_table.header[{j}]");
        let k = cv.term_index(name).ok_or_else(|| {
            Error::invalid(
                &p,
                format!(
                    "unknown term `{name}` of input `{}`; allowed: {}",
                    cv.name,
                    cv.term_list()
                ),
            )
        })?;
        if !seen.insert(k) {
            return Err(Error::invalid(
                p,
                format!(
                    "term `{name}` appears twice; each term of `{}` exactly once",
                    cv.name
                ),
            ));
        }
        cols.push(k);
    }
    // Every header term is known and distinct (above), so a short header misses terms:
    // name them (a term deleted from `inputs` shows up above as an unknown header term).
    if t.header.len() != cv.terms.len() {
        let missing: Vec<&str> = (0..cv.terms.len())
            .filter(|k| !seen.contains(k))
            .map(|k| cv.terms[k].name.as_str())
            .collect();
        return Err(Error::invalid(
            "rule_table.header",
            format!(
                "has {} column terms; input `{}` has {} terms ({}) and the table needs each exactly once; missing: {}",
                t.header.len(),
                cv.name,
                cv.terms.len(),
                cv.term_list(),
                missing.join(", ")
            ),
        ));
    }
    for row in t.cells.keys() {
        if rv.term_index(row).is_none() {
            return Err(Error::invalid(
                format!("rule_table.cells.{row}"),
                format!(
                    "unknown term `{row}` of input `{}` (the rows); allowed: {}",
                    rv.name,
                    rv.term_list()
                ),
            ));
        }
    }
    let mut rules = Vec::with_capacity(rv.terms.len() * cv.terms.len());
    for (ri, term) in rv.terms.iter().enumerate() {
        let cells = t.cells.get(&term.name).ok_or_else(|| {
            Error::invalid(
                "rule_table.cells",
                format!(
                    "missing row `{}`; the table needs one row per term of input `{}`: {}",
                    term.name,
                    rv.name,
                    rv.term_list()
                ),
            )
        })?;
        let p = format!("rule_table.cells.{}", term.name);
        if cells.len() != cols.len() {
            return Err(Error::invalid(
                p,
                format!(
                    "has {} entries; the header has {} columns",
                    cells.len(),
                    cols.len()
                ),
            ));
        }
        for (j, cell) in cells.iter().enumerate() {
            let k = ov.term_index(cell).ok_or_else(|| {
                Error::invalid(
                    format!("{p}[{j}]"),
                    format!(
                        "unknown term `{cell}` of output `{}`; allowed: {}",
                        ov.name,
                        ov.term_list()
                    ),
                )
            })?;
            rules.push(Rule {
                antecedents: vec![(r, ri), (c, cols[j])],
                consequents: vec![(o, k)],
                weight: 1.0,
            });
        }
    }
    Ok(rules)
}

/// Validates a typed FIS file into the engine's parts. `default_name` is used when the
/// file has no `name`.
pub fn build(spec: &FisSpec, default_name: &str) -> Result<FisParts> {
    if spec.schema_version != SCHEMA_VERSION {
        return Err(Error::invalid(
            "schema_version",
            format!(
                "unsupported value {}; allowed: {SCHEMA_VERSION}",
                spec.schema_version
            ),
        ));
    }
    if spec.inputs.is_empty() {
        return Err(Error::invalid(
            "inputs",
            "at least one input is needed ([[inputs]] tables)",
        ));
    }
    if spec.outputs.is_empty() {
        return Err(Error::invalid(
            "outputs",
            "at least one output is needed ([[outputs]] tables)",
        ));
    }
    let mut names: BTreeMap<String, String> = BTreeMap::new();
    let mut inputs = Vec::with_capacity(spec.inputs.len());
    for (k, v) in spec.inputs.iter().enumerate() {
        let path = format!("inputs[{k}]");
        inputs.push(variable(&path, &v.name, &v.unit, &v.universe, &v.terms)?);
        if let Some(first) = names.insert(v.name.clone(), path.clone()) {
            return Err(Error::invalid(
                format!("{path}.name"),
                format!(
                    "duplicate variable name `{}` (also {first}); names must be unique",
                    v.name
                ),
            ));
        }
    }
    let mut outputs = Vec::with_capacity(spec.outputs.len());
    let mut no_rule = Vec::with_capacity(spec.outputs.len());
    for (k, v) in spec.outputs.iter().enumerate() {
        let path = format!("outputs[{k}]");
        let var = variable(&path, &v.name, &v.unit, &v.universe, &v.terms)?;
        if let Some(first) = names.insert(v.name.clone(), path.clone()) {
            return Err(Error::invalid(
                format!("{path}.name"),
                format!(
                    "duplicate variable name `{}` (also {first}); names must be unique across inputs and outputs",
                    v.name
                ),
            ));
        }
        no_rule.push(match v.no_rule_output {
            Some(x) => require_finite(&format!("{path}.no_rule_output"), x)?,
            None => 0.5 * (var.universe.0 + var.universe.1),
        });
        outputs.push(var);
    }
    let points = match spec.options.points {
        None => DEFAULT_POINTS,
        Some(p) if p >= 2 && p <= MAX_POINTS as i64 => p as usize,
        Some(p) => {
            return Err(Error::invalid(
                "options.points",
                format!("must be a whole number from 2 to {MAX_POINTS}, got {p}"),
            ))
        }
    };
    let mut rules = match &spec.rule_table {
        Some(t) => table_rules(t, &inputs, &outputs)?,
        None => Vec::new(),
    };
    for (r, rule) in spec.rules.iter().enumerate() {
        let path = format!("rules[{r}]");
        let antecedents = resolve(&format!("{path}.if"), "input", &inputs, &rule.when)?;
        let consequents = resolve(&format!("{path}.then"), "output", &outputs, &rule.then)?;
        let weight = rule.weight.unwrap_or(1.0);
        if !(weight.is_finite() && (0.0..=1.0).contains(&weight)) {
            return Err(Error::invalid(
                format!("{path}.weight"),
                format!("must be a number from 0 to 1, got {weight}"),
            ));
        }
        rules.push(Rule {
            antecedents,
            consequents,
            weight,
        });
    }
    if rules.is_empty() {
        return Err(Error::invalid(
            "rules",
            "no rules: give [[rules]] tables or a [rule_table]",
        ));
    }
    Ok(FisParts {
        name: spec
            .name
            .clone()
            .unwrap_or_else(|| default_name.to_string()),
        description: spec.description.clone().unwrap_or_default(),
        inputs,
        outputs,
        no_rule_output: no_rule,
        rules,
        and: spec.options.and.unwrap_or_default(),
        defuzzification: spec.options.defuzzification.unwrap_or_default(),
        points,
    })
}

impl Fis {
    /// Builds a FIS from a parsed TOML tree (checks `schema_version` first, then the
    /// schema with located errors, then every range).
    pub fn from_tree(tree: Value, default_name: &str) -> Result<Fis> {
        match tree.get("schema_version") {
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
        let spec: FisSpec = crate::scenario::deserialize_located(tree)?;
        Fis::new(build(&spec, default_name)?)
    }

    /// Parses FIS TOML text.
    pub fn from_toml_str(text: &str) -> Result<Fis> {
        Fis::from_tree(crate::scenario::parse_text(text)?, "")
    }

    /// Reads a FIS file (its stem is the default name).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Fis> {
        let path = path.as_ref();
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        Fis::from_tree(crate::scenario::read_tree(path)?, &stem)
    }
}
