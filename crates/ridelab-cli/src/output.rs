//! Output directories that appear complete or not at all, and deterministic text formats.

use crate::error::{CliError, CliResult};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A staging directory next to the target; `commit` renames it into place. Dropped
/// without commit (an error), it is removed, so no partial output is left.
pub struct Staging {
    target: PathBuf,
    tmp: PathBuf,
    done: bool,
}

impl Staging {
    /// Refuses an existing non-empty `target` unless `force`.
    pub fn new(target: &Path, force: bool) -> CliResult<Self> {
        if target.exists() {
            let non_empty = std::fs::read_dir(target)
                .map_err(|e| CliError::io(target, e))?
                .next()
                .is_some();
            if non_empty && !force {
                return Err(CliError::plain(format!(
                    "{}: output directory exists and is not empty (use --force to replace it)",
                    target.display()
                )));
            }
        }
        let name = target
            .file_name()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "out".into());
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent).map_err(|e| CliError::io(parent, e))?;
        let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| CliError::io(&tmp, e))?;
        }
        std::fs::create_dir_all(&tmp).map_err(|e| CliError::io(&tmp, e))?;
        Ok(Self {
            target: target.to_path_buf(),
            tmp,
            done: false,
        })
    }

    /// Path of a file inside the staging directory (creating parent folders).
    pub fn path(&self, rel: &str) -> CliResult<PathBuf> {
        let p = self.tmp.join(rel);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).map_err(|e| CliError::io(parent, e))?;
        }
        Ok(p)
    }

    pub fn write(&self, rel: &str, contents: impl AsRef<[u8]>) -> CliResult<()> {
        let p = self.path(rel)?;
        std::fs::write(&p, contents).map_err(|e| CliError::io(&p, e))
    }

    /// Moves the finished directory into place.
    pub fn commit(mut self) -> CliResult<PathBuf> {
        if self.target.exists() {
            std::fs::remove_dir_all(&self.target).map_err(|e| CliError::io(&self.target, e))?;
        }
        std::fs::rename(&self.tmp, &self.target).map_err(|e| CliError::io(&self.target, e))?;
        self.done = true;
        Ok(self.target.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Formats a number for CSV/JSON text: shortest round-trip representation, `-0` as `0`.
pub fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v}")
    }
}

/// CSV text from a header and columns of equal length. Cells that are `None` stay empty.
pub fn csv(header: &[String], columns: &[Vec<Option<f64>>]) -> String {
    let rows = columns.first().map_or(0, |c| c.len());
    let mut s = header.join(",");
    s.push('\n');
    for r in 0..rows {
        for (j, col) in columns.iter().enumerate() {
            if j > 0 {
                s.push(',');
            }
            if let Some(v) = col[r] {
                let _ = write!(s, "{}", num(v));
            }
        }
        s.push('\n');
    }
    s
}

/// Pretty JSON with a trailing newline.
pub fn json(v: &serde_json::Value) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_else(|_| "null".into());
    s.push('\n');
    s
}
