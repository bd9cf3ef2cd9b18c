//! `modelDescription.xml` of an FMI 2.0 co-simulation FMU, generated from a unit's
//! [`Interface`] (FMI 2.0.4 standard, §2.2 and §4.3).

use super::variables::{Causality, Interface, UnitKind, ValueType};
use std::collections::BTreeSet;
use std::fmt::Write;

/// What the XML says about the unit besides its variables.
pub struct Description<'a> {
    /// The shared library's name in `binaries/<platform>/` (without `.so`).
    pub model_identifier: &'a str,
    pub model_name: &'a str,
    pub description: &'a str,
    /// Default experiment: stop time and communication step (s).
    pub stop_time: f64,
    pub step_size: f64,
}

/// XML text with `&`, `<`, `>`, `"` and control characters escaped.
fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            c if (c as u32) < 0x20 => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// A number as XML: shortest round-trip decimal (Rust's `{:?}` of f64, "1e-6" style).
fn num(x: f64) -> String {
    format!("{x:?}")
}

/// The whole `modelDescription.xml`.
pub fn model_description(i: &Interface, d: &Description) -> String {
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="ridelab {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        esc(d.model_name),
        esc(&i.guid),
        esc(d.description),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="{}" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#,
        esc(d.model_identifier),
        i.kind == UnitKind::Plant
    );
    let units: BTreeSet<&str> = i
        .variables
        .iter()
        .map(|v| v.unit.as_str())
        .filter(|u| !u.is_empty())
        .collect();
    if !units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in &units {
            let _ = writeln!(x, r#"    <Unit name="{}"/>"#, esc(u));
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let _ = writeln!(x, "  <LogCategories>");
    let _ = writeln!(
        x,
        r#"    <Category name="logStatusError" description="calls that return fmi2Error, with the reason"/>"#
    );
    let _ = writeln!(
        x,
        r#"    <Category name="logStatusWarning" description="calls that return fmi2Warning"/>"#
    );
    let _ = writeln!(
        x,
        r#"    <Category name="logAll" description="what the unit does (instantiation, steps), when logging is on"/>"#
    );
    let _ = writeln!(x, "  </LogCategories>");
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        num(d.stop_time),
        num(d.step_size)
    );
    let _ = writeln!(x, "  <ModelVariables>");
    for (vr, v) in i.variables.iter().enumerate() {
        let (causality, variability, initial) = match (v.causality, i.kind) {
            (Causality::Parameter, _) => ("parameter", "fixed", Some("exact")),
            (Causality::Input, _) => ("input", "continuous", None),
            (Causality::Output, UnitKind::Plant) => ("output", "continuous", Some("calculated")),
            (Causality::Output, UnitKind::Controller) => ("output", "discrete", Some("calculated")),
        };
        let _ = write!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{vr}" description="{}" causality="{causality}" variability="{variability}""#,
            esc(&v.name),
            esc(&v.description)
        );
        if let Some(ini) = initial {
            let _ = write!(x, r#" initial="{ini}""#);
        }
        let _ = writeln!(x, ">");
        let start = match v.causality {
            Causality::Output => None,
            _ => Some(v.start),
        };
        let unit = if v.unit.is_empty() {
            String::new()
        } else {
            format!(r#" unit="{}""#, esc(&v.unit))
        };
        let body = match (v.value_type, start) {
            (ValueType::Real, Some(s)) => format!(r#"<Real start="{}"{unit}/>"#, num(s)),
            (ValueType::Real, None) => format!("<Real{unit}/>"),
            (ValueType::Integer, Some(s)) => format!(r#"<Integer start="{}"/>"#, s as i64),
            (ValueType::Integer, None) => "<Integer/>".to_string(),
            (ValueType::Boolean, Some(s)) => {
                format!(
                    r#"<Boolean start="{}"/>"#,
                    if s != 0.0 { "true" } else { "false" }
                )
            }
            (ValueType::Boolean, None) => "<Boolean/>".to_string(),
        };
        let _ = writeln!(x, "      {body}");
        let _ = writeln!(x, "    </ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let outputs: Vec<usize> = i
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(k, _)| k + 1)
        .collect();
    if !outputs.is_empty() {
        let _ = writeln!(x, "    <Outputs>");
        for k in &outputs {
            // No direct feedthrough from any input: a controller's commands change only
            // in doStep, and a plant's states only by integration (FMI 2.0.4 §2.2.8; an
            // absent attribute would mean "depends on every input", a false algebraic
            // loop between plant and controller). Plant channels may feed through
            // (tyre force from the road input, body acceleration from an actuator).
            let v = &i.variables[k - 1];
            let none = i.kind == UnitKind::Controller
                || matches!(v.role, super::variables::Role::State(_));
            if none {
                let _ = writeln!(x, r#"      <Unknown index="{k}" dependencies=""/>"#);
            } else {
                let _ = writeln!(x, r#"      <Unknown index="{k}"/>"#);
            }
        }
        let _ = writeln!(x, "    </Outputs>");
        let _ = writeln!(x, "    <InitialUnknowns>");
        for k in &outputs {
            let _ = writeln!(x, r#"      <Unknown index="{k}"/>"#);
        }
        let _ = writeln!(x, "    </InitialUnknowns>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}
