//! A run writes its output into a hidden staging directory beside the target and renames
//! it into place when everything is written, so an output appears complete or not at all.

use super::lock::OutputLock;
use super::target::{check_replaceable, resolve, OutDir, Resolved};
use super::{cleanup, MARKER};
use crate::error::{CliError, CliResult};
use std::path::{Path, PathBuf};

/// A staging directory next to the target, holding the target's lock; `commit` renames
/// it into place. Dropped without commit (an error or a panic), it is removed, so no
/// partial output is left.
pub struct Staging {
    shown: PathBuf,
    resolved: Resolved,
    tmp: PathBuf,
    done: bool,
    // Dropped after `drop` has removed the staging directory.
    _lock: OutputLock,
}

/// Removes what an earlier run on the same target left when it was killed: staging
/// directories (`.<name>.partial-*`) and replaced outputs moved aside (`.<name>.old-*`).
/// Only called with the target's lock held, so none of them belongs to a live run. If the
/// target itself is missing (a run killed between its two renames), the newest output
/// moved aside is put back.
fn remove_stale(r: &Resolved) -> CliResult<()> {
    let prefix = r.sibling_prefix();
    let Ok(entries) = std::fs::read_dir(&r.parent) else {
        return Ok(());
    };
    let mut old: Vec<(std::time::SystemTime, PathBuf)> = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(tag) = name.strip_prefix(&prefix) else {
            continue;
        };
        let p = e.path();
        if tag.starts_with("partial-") {
            std::fs::remove_dir_all(&p).map_err(|e| CliError::io(&p, e))?;
        } else if tag.starts_with("old-") {
            let mtime = e
                .metadata()
                .and_then(|m| m.modified())
                .unwrap_or(std::time::UNIX_EPOCH);
            old.push((mtime, p));
        }
    }
    old.sort();
    if !r.dir.exists() {
        if let Some((_, newest)) = old.pop() {
            std::fs::rename(&newest, &r.dir).map_err(|e| CliError::io(&newest, e))?;
        }
    }
    for (_, p) in old {
        std::fs::remove_dir_all(&p).map_err(|e| CliError::io(&p, e))?;
    }
    Ok(())
}

impl Staging {
    /// Checks the target (see [`super::target`]), locks it, removes stale staging left by
    /// killed runs, refuses an existing directory that `out.replace` does not allow, and
    /// creates the staging directory with the output marker in it.
    pub fn new(out: &OutDir) -> CliResult<Self> {
        let resolved = resolve(out)?;
        std::fs::create_dir_all(&resolved.parent).map_err(|e| CliError::io(&resolved.parent, e))?;
        let lock = OutputLock::acquire(resolved.sibling("lock"), &out.path)?;
        remove_stale(&resolved)?;
        check_replaceable(out, &resolved)?;
        let tmp = resolved.sibling(&format!("partial-{}", std::process::id()));
        std::fs::create_dir(&tmp).map_err(|e| CliError::io(&tmp, e))?;
        cleanup::register(&tmp);
        let stage = Self {
            shown: out.path.clone(),
            resolved,
            tmp,
            done: false,
            _lock: lock,
        };
        stage.write(
            MARKER,
            format!(
                "ridelab {} output directory: `--force` replaces only directories with this file.\n",
                env!("CARGO_PKG_VERSION")
            ),
        )?;
        Ok(stage)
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

    /// Moves the finished directory into place. An existing output is first moved aside
    /// and removed only once the new one is in place, so at every moment one complete
    /// output exists. Returns the path as the user named it.
    pub fn commit(mut self) -> CliResult<PathBuf> {
        let _signals_wait = cleanup::hold();
        let target = &self.resolved.dir;
        let aside = if target.exists() {
            let old = self
                .resolved
                .sibling(&format!("old-{}", std::process::id()));
            std::fs::rename(target, &old).map_err(|e| CliError::io(&self.shown, e))?;
            Some(old)
        } else {
            None
        };
        if let Err(e) = std::fs::rename(&self.tmp, target) {
            if let Some(old) = &aside {
                let _ = std::fs::rename(old, target);
            }
            return Err(CliError::io(&self.shown, e));
        }
        self.done = true;
        if let Some(old) = aside {
            // The new output is in place; a failure here leaves `.<name>.old-*`, which the
            // next run on this target removes.
            let _ = std::fs::remove_dir_all(old);
        }
        drop(_signals_wait);
        cleanup::unregister(&self.tmp);
        Ok(self.shown.clone())
    }

    /// The staging directory (for tests).
    pub fn staging_dir(&self) -> &Path {
        &self.tmp
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
            cleanup::unregister(&self.tmp);
        }
    }
}
