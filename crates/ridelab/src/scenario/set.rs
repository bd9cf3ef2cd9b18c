//! `--set PATH=VALUE` overrides as the command line gives them: the text after the first
//! `=` is read as a TOML value (`350`, `"dopri5"`, `{ preset = "spencer1997" }`), and a
//! bare word that is not TOML becomes a string (`--set simulation.integrator=rk4`). Shared
//! by the CLI and the fuzz targets, so both parse exactly the same way.

use toml::Value;

/// Parses one `PATH=VALUE`. The error is the whole message (it names the argument and what
/// is allowed), e.g. `--set x: expected PATH=VALUE, e.g. vehicle.body.mass=350`.
pub fn parse_set(s: &str) -> std::result::Result<(String, Value), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("--set {s}: expected PATH=VALUE, e.g. vehicle.body.mass=350"))?;
    // A line break would let the rest of the value be read as more TOML lines and be
    // silently dropped.
    if v.contains('\n') || v.contains('\r') {
        return Err(format!(
            "--set {}: the value has a line break; allowed: one line (an inline table or array for structured values)",
            k.trim()
        ));
    }
    let value = match format!("x = {v}").parse::<toml::Table>() {
        Ok(t) => t.get("x").cloned().unwrap_or(Value::String(v.to_string())),
        Err(_) => Value::String(v.to_string()),
    };
    Ok((k.trim().to_string(), value))
}

/// Parses every `PATH=VALUE` in order; the first bad one is the error.
pub fn parse_sets(sets: &[String]) -> std::result::Result<Vec<(String, Value)>, String> {
    sets.iter().map(|s| parse_set(s)).collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn values_are_toml_and_bare_words_strings() {
        let v = parse_sets(&[
            "vehicle.body.mass=350".into(),
            "simulation.integrator=rk4".into(),
            " a.b = { x = 1.5 }".into(),
        ])
        .unwrap();
        assert_eq!(v[0], ("vehicle.body.mass".into(), Value::Integer(350)));
        assert_eq!(v[1].1, Value::String("rk4".into()));
        assert_eq!(v[2].0, "a.b");
        assert!(v[2].1.is_table());
        assert!(parse_set("novalue")
            .unwrap_err()
            .contains("expected PATH=VALUE"));
        assert!(parse_set("a=1\nb=2").unwrap_err().contains("line break"));
    }
}
