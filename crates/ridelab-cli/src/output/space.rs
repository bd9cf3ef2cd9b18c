//! Free disk space, so that a run whose files could not fit is refused before it starts
//! instead of failing hours in with a full disk.

use std::path::Path;

/// Bytes available to an unprivileged writer on the file system holding `dir`
/// (`statvfs`: f_bavail · f_frsize), or `None` where that cannot be known.
#[cfg(unix)]
pub fn available_bytes(dir: &Path) -> Option<u64> {
    let s = rustix::fs::statvfs(dir).ok()?;
    s.f_bavail.checked_mul(s.f_frsize)
}

#[cfg(not(unix))]
pub fn available_bytes(_dir: &Path) -> Option<u64> {
    None
}

/// A byte count for a message: `1.23 GB` (SI prefixes, as `df -H` prints them).
pub fn human_bytes(b: f64) -> String {
    const UNITS: [&str; 6] = ["B", "kB", "MB", "GB", "TB", "PB"];
    let mut v = b;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < UNITS.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{b:.0} B")
    } else {
        format!("{v:.3} {}", UNITS[u])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_as_df_prints_them() {
        assert_eq!(human_bytes(999.0), "999 B");
        assert_eq!(human_bytes(1.5e9), "1.500 GB");
        assert_eq!(human_bytes(2.0e18), "2000.000 PB");
    }

    #[cfg(unix)]
    #[test]
    fn the_temporary_directory_has_a_known_free_space() {
        let b = available_bytes(&std::env::temp_dir()).expect("statvfs");
        assert!(b > 0);
    }
}
