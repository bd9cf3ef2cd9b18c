//! Reading input files (scenarios, study files, CSV roads, network weights) so that a
//! careless path cannot hang or exhaust the machine: only regular files are read (a
//! FIFO, a device such as /dev/zero or a directory is refused before any read), and at
//! most [`MAX_INPUT_BYTES`]; text must be UTF-8, and a bad byte is located.

use std::io::Read as _;
use std::path::Path;

/// The largest input file read, in bytes (64 MiB): a scenario is a few kB, a measured
/// road of a million rows about 40 MB.
pub const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

/// The file's text, or a one-line reason (without the path, which the caller adds).
pub fn read_text(path: &Path) -> std::result::Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err(
            "not a regular file (a directory, FIFO or device cannot be read as input)".into(),
        );
    }
    let too_big = |n: u64| {
        format!(
            "{n} bytes; allowed: at most {} MiB",
            MAX_INPUT_BYTES / (1024 * 1024)
        )
    };
    if meta.len() > MAX_INPUT_BYTES {
        return Err(too_big(meta.len()));
    }
    let mut buf = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_INPUT_BYTES + 1).read_to_end(&mut buf))
        .map_err(|e| e.to_string())?;
    if buf.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_big(buf.len() as u64));
    }
    String::from_utf8(buf).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let line = 1 + bytes[..at].iter().filter(|b| **b == b'\n').count();
        format!("not valid UTF-8: byte {at} (line {line})")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_directories_and_bad_utf8_are_refused_with_a_reason() {
        if Path::new("/dev/zero").exists() {
            let e = read_text(Path::new("/dev/zero")).expect_err("device");
            assert!(e.contains("not a regular file"), "{e}");
        }
        let dir = std::env::temp_dir();
        assert!(read_text(&dir)
            .expect_err("directory")
            .contains("not a regular file"));
        let p = dir.join(format!("ridelab-input-{}.toml", std::process::id()));
        std::fs::write(&p, b"a = 1\nb = \"\xff\"\n").expect("write");
        let e = read_text(&p).expect_err("bad UTF-8");
        let _ = std::fs::remove_file(&p);
        assert_eq!(e, "not valid UTF-8: byte 11 (line 2)");
    }
}
