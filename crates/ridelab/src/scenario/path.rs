//! Parameter paths: one syntax to address any scenario value, used by overrides, sweeps,
//! comparisons and (later) optimisation and Monte Carlo.
//!
//! A path is dot-separated keys with optional array indices: `vehicle.body.mass`,
//! `vehicle.corner_defaults.tire.stiffness`, `road.profile[0].height`.

use crate::error::{Error, Result};
use toml::Value;

/// One step of a path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Segment {
    Key(String),
    Index(usize),
}

/// The longest parameter path accepted: no scenario nests deeper than a few levels, and a
/// path of thousands of keys would build a table nested as deep (and overflow the stack
/// of every recursive reader of it).
pub const MAX_SEGMENTS: usize = 64;
/// The longest parameter path accepted, in bytes.
pub const MAX_PATH_BYTES: usize = 4096;

/// Parses `a.b[2].c` into segments. Keys are non-empty runs of `[A-Za-z0-9_-]`, or any
/// text in double quotes as in TOML (`design.lqr.outputs."body.heave_acc"`: a key that
/// holds dots, such as a channel name), without `"`, `\\` or control characters inside;
/// at most [`MAX_SEGMENTS`] keys and [`MAX_PATH_BYTES`] bytes.
pub fn parse(path: &str) -> Result<Vec<Segment>> {
    if path.len() > MAX_PATH_BYTES || path.split('.').count() > MAX_SEGMENTS {
        let shown: String = path.chars().take(60).collect();
        return Err(Error::invalid(
            format!("{shown}…"),
            format!("not a parameter path: {} bytes in {} keys; allowed: at most {MAX_SEGMENTS} keys and {MAX_PATH_BYTES} bytes", path.len(), path.split('.').count()),
        ));
    }
    let bad = |why: &str| {
        Error::invalid(
            path,
            format!("not a parameter path ({why}); allowed: keys of letters, digits, '_' or '-' (or any text in double quotes) joined by '.', with optional [N] indices, e.g. road.profile[0].height or design.lqr.outputs.\"body.heave_acc\""),
        )
    };
    let bare = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
    let mut out = Vec::new();
    let mut rest = path;
    loop {
        // One key, bare or quoted.
        let key;
        if let Some(q) = rest.strip_prefix('"') {
            let close = q.find('"').ok_or_else(|| bad("unclosed \""))?;
            key = &q[..close];
            if key.is_empty() || key.chars().any(|c| c == '\\' || c.is_control()) {
                return Err(bad(
                    "empty quoted key, or one with \\ or a control character",
                ));
            }
            rest = &q[close + 1..];
        } else {
            let end = rest.find(|c: char| !bare(c)).unwrap_or(rest.len());
            key = &rest[..end];
            if key.is_empty() {
                return Err(bad("empty or invalid key"));
            }
            rest = &rest[end..];
        }
        out.push(Segment::Key(key.to_string()));
        // Its indices.
        while let Some(r) = rest.strip_prefix('[') {
            let close = r.find(']').ok_or_else(|| bad("unclosed ["))?;
            let idx: usize = r[..close]
                .parse()
                .map_err(|_| bad("index is not a whole number"))?;
            out.push(Segment::Index(idx));
            rest = &r[close + 1..];
        }
        if rest.is_empty() {
            return Ok(out);
        }
        rest = rest.strip_prefix('.').ok_or_else(|| {
            bad(
                if out.last().is_some_and(|s| matches!(s, Segment::Index(_))) {
                    "text after ]"
                } else {
                    "empty or invalid key"
                },
            )
        })?;
    }
}

/// Formats segments back into the canonical path text.
pub fn format(segments: &[Segment]) -> String {
    let mut s = String::new();
    for seg in segments {
        match seg {
            Segment::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                if !k.is_empty()
                    && k.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
                {
                    s.push_str(k);
                } else {
                    s.push('"');
                    s.push_str(k);
                    s.push('"');
                }
            }
            Segment::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// The value at `path`, if present.
pub fn get<'a>(root: &'a Value, path: &str) -> Result<Option<&'a Value>> {
    let mut cur = root;
    for seg in parse(path)? {
        let next = match (&seg, cur) {
            (Segment::Key(k), Value::Table(t)) => t.get(k),
            (Segment::Index(i), Value::Array(a)) => a.get(*i),
            (Segment::Index(0), t @ Value::Table(_)) => Some(t),
            _ => None,
        };
        match next {
            Some(v) => cur = v,
            None => return Ok(None),
        }
    }
    Ok(Some(cur))
}

/// The value at `path`, if present, mutably (as [`get`]).
pub fn get_mut<'a>(root: &'a mut Value, path: &str) -> Result<Option<&'a mut Value>> {
    let mut cur = root;
    for seg in parse(path)? {
        let next = match (seg, cur) {
            (Segment::Key(k), Value::Table(t)) => t.get_mut(&k),
            (Segment::Index(i), Value::Array(a)) => a.get_mut(i),
            (Segment::Index(0), t @ Value::Table(_)) => Some(t),
            _ => None,
        };
        match next {
            Some(v) => cur = v,
            None => return Ok(None),
        }
    }
    Ok(Some(cur))
}

/// Sets the value at `path`, creating intermediate tables for missing keys. Indexing
/// past the end of an array, or through a value that is not a table/array, is an error.
pub fn set(root: &mut Value, path: &str, value: Value) -> Result<()> {
    let segs = parse(path)?;
    let mut cur = root;
    for (k, seg) in segs.iter().enumerate() {
        let last = k + 1 == segs.len();
        let here = format(&segs[..k]);
        cur = match (seg, cur) {
            (Segment::Key(key), Value::Table(t)) => {
                if last {
                    t.insert(key.clone(), value);
                    return Ok(());
                }
                t.entry(key.clone())
                    .or_insert_with(|| Value::Table(Default::default()))
            }
            (Segment::Index(i), Value::Array(a)) => {
                let n = a.len();
                let slot = a.get_mut(*i).ok_or_else(|| {
                    Error::invalid(
                        path,
                        format!(
                            "index {i} is past the end of `{here}` (it has {n} entr{})",
                            if n == 1 { "y" } else { "ies" }
                        ),
                    )
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            (Segment::Index(0), t @ Value::Table(_)) => {
                if last {
                    *t = value;
                    return Ok(());
                }
                t
            }
            (Segment::Key(_), _) => {
                return Err(Error::invalid(path, format!("`{here}` is not a table")));
            }
            (Segment::Index(_), _) => {
                return Err(Error::invalid(path, format!("`{here}` is not an array")));
            }
        };
    }
    Ok(())
}

/// Deep merge: keys of `over` replace or extend those of `base`; tables merge
/// recursively, any other value (arrays included) is replaced whole. A table whose
/// `type` differs from the base's (e.g. a bilinear damper over a linear one) replaces it
/// whole, since the keys of one type mean nothing to another.
pub fn merge(base: &mut Value, over: &Value) {
    match (base, over) {
        (Value::Table(b), Value::Table(o))
            if o.get("type").is_none() || o.get("type") == b.get("type") =>
        {
            for (k, v) in o {
                match b.get_mut(k) {
                    Some(bv) => merge(bv, v),
                    None => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (b, o) => *b = o.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_formats_paths() {
        let p = parse("road.profile[0].height").expect("valid");
        assert_eq!(
            p,
            vec![
                Segment::Key("road".into()),
                Segment::Key("profile".into()),
                Segment::Index(0),
                Segment::Key("height".into())
            ]
        );
        assert_eq!(format(&p), "road.profile[0].height");
        for bad in [
            "",
            "a..b",
            "a[",
            "a[x]",
            "a]b",
            "a.b c",
            "a[0]x",
            "a.",
            ".a",
            "a.\"b",
            "a.\"\"",
            "a.\"b\"c",
            "a.\"b\\c\"",
            "a.\"b\nc\"",
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
        // Quoted keys hold dots (channel names) and round-trip through `format`.
        let q = parse("design.lqr.outputs.\"body.heave_acc\"").expect("valid");
        assert_eq!(q[3], Segment::Key("body.heave_acc".into()));
        assert_eq!(q.len(), 4);
        assert_eq!(format(&q), "design.lqr.outputs.\"body.heave_acc\"");
        let q = parse("\"a b\"[2].c").expect("valid");
        assert_eq!(
            q,
            vec![
                Segment::Key("a b".into()),
                Segment::Index(2),
                Segment::Key("c".into())
            ]
        );
        let mut v: Value = toml::from_str("[o]\n\"x.y\" = 1.0\n").expect("toml");
        set(&mut v, "o.\"x.y\"", Value::Float(2.0)).expect("set");
        assert_eq!(get(&v, "o.\"x.y\"").expect("ok"), Some(&Value::Float(2.0)));
        assert_eq!(get(&v, "o.x").expect("ok"), None);
    }

    #[test]
    fn set_get_and_merge() {
        let mut v: Value = toml::from_str("[a]\nb = 1\nc = [ {d = 2} ]\n").expect("toml");
        set(&mut v, "a.b", Value::Float(3.0)).expect("set");
        set(&mut v, "a.c[0].d", Value::Integer(5)).expect("set");
        set(&mut v, "x.y", Value::Integer(1)).expect("set creates tables");
        assert_eq!(get(&v, "a.b").expect("ok"), Some(&Value::Float(3.0)));
        assert_eq!(get(&v, "a.c[0].d").expect("ok"), Some(&Value::Integer(5)));
        assert_eq!(get(&v, "x.y").expect("ok"), Some(&Value::Integer(1)));
        assert!(set(&mut v, "a.c[3].d", Value::Integer(1)).is_err());
        assert!(set(&mut v, "a.b.z", Value::Integer(1)).is_err());
        let over: Value = toml::from_str("[a]\nb = 9\ne = 1\n").expect("toml");
        merge(&mut v, &over);
        assert_eq!(get(&v, "a.b").expect("ok"), Some(&Value::Integer(9)));
        assert_eq!(get(&v, "a.e").expect("ok"), Some(&Value::Integer(1)));
        assert_eq!(get(&v, "a.c[0].d").expect("ok"), Some(&Value::Integer(5)));
        // A different `type` replaces the table whole.
        let mut d: Value =
            toml::from_str("[x]\ntype = \"linear\"\ncoefficient = 1.0\n").expect("toml");
        let o: Value = toml::from_str("[x]\ntype = \"bilinear\"\nbump = 2.0\n").expect("toml");
        merge(&mut d, &o);
        assert_eq!(get(&d, "x.coefficient").expect("ok"), None);
        assert_eq!(get(&d, "x.bump").expect("ok"), Some(&Value::Float(2.0)));
    }
}
