//! The resource location an FMI master passes to `fmi2Instantiate`: a `file:` URI
//! (RFC 8089; FMI 2.0.4 §2.1.6) to the unpacked FMU's `resources` folder.

use std::path::PathBuf;

/// The path of a `file:` URI: `file:///abs/path`, `file://localhost/abs/path` or
/// `file:/abs/path`, percent-decoded (a master encodes spaces and non-ASCII bytes).
pub fn file_uri_to_path(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file:")
        .ok_or_else(|| format!("resource location `{uri}` is not a file: URI"))?;
    let path = if let Some(r) = rest.strip_prefix("//") {
        match r.find('/') {
            Some(0) => r,
            Some(k) if &r[..k] == "localhost" => &r[k..],
            _ => {
                return Err(format!(
                    "resource location `{uri}` names a remote host; allowed: file:///path"
                ))
            }
        }
    } else {
        rest
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = path
                .get(i + 1..i + 3)
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("resource location `{uri}`: bad percent escape"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let text = String::from_utf8(out)
        .map_err(|_| format!("resource location `{uri}` is not UTF-8 once decoded"))?;
    // Windows: file:///C:/dir is the path C:/dir.
    let b = text.as_bytes();
    if b.len() >= 3 && b[0] == b'/' && b[1].is_ascii_alphabetic() && b[2] == b':' {
        return Ok(PathBuf::from(&text[1..]));
    }
    Ok(PathBuf::from(text))
}

#[cfg(test)]
mod tests {
    use super::file_uri_to_path;
    use std::path::PathBuf;

    #[test]
    fn the_forms_masters_send_decode_to_the_path() {
        for (uri, want) in [
            ("file:///tmp/a%20b/resources", "/tmp/a b/resources"),
            ("file://localhost/tmp/x", "/tmp/x"),
            ("file:/tmp/x/", "/tmp/x/"),
            ("file:///tmp/%C3%A9t%C3%A9", "/tmp/été"),
            ("file:///C:/Users/x", "C:/Users/x"),
        ] {
            assert_eq!(file_uri_to_path(uri), Ok(PathBuf::from(want)), "{uri}");
        }
        assert!(file_uri_to_path("http://host/x").is_err());
        assert!(file_uri_to_path("file://host/x").is_err());
        assert!(file_uri_to_path("file:///x%2").is_err());
    }
}
