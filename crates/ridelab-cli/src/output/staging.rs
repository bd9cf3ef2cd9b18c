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
    out: OutDir,
    resolved: Resolved,
    tmp: PathBuf,
    done: bool,
    // Dropped after `drop` has removed the staging directory.
    _lock: OutputLock,
}

/// `tag` is `<prefix><digits>` (a pid), optionally followed by `.removing` (a staging
/// directory a signal handler had begun to remove).
fn pid_tag(tag: &str, prefix: &str) -> bool {
    let Some(rest) = tag.strip_prefix(prefix) else {
        return false;
    };
    let digits = rest.strip_suffix(".removing").unwrap_or(rest);
    !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())
}

/// A real directory (not a symbolic link to one).
fn real_dir(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok_and(|m| m.is_dir())
}

/// Removes what an earlier run on the same target left when it was killed: staging
/// directories (`.<name>.partial-<pid>`, holding the marker or empty) and replaced outputs
/// moved aside (`.<name>.old-<pid>`). Only called with the target's lock held, so none of
/// them belongs to a live run. Names that merely resemble these (`.<name>.old-keep`, a
/// symbolic link, another target's siblings such as `.<name>.old-1.lock`) are left
/// alone, and a sibling that cannot be removed does not stop the run. If the target
/// itself is missing (a run killed between its two renames), the newest output moved
/// aside is put back.
fn remove_stale(r: &Resolved) {
    let prefix = r.sibling_prefix();
    let Ok(entries) = std::fs::read_dir(&r.parent) else {
        return;
    };
    let mut old: Vec<(std::time::SystemTime, PathBuf)> = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(tag) = name.strip_prefix(&prefix) else {
            continue;
        };
        let p = e.path();
        if !real_dir(&p) {
            continue;
        }
        if pid_tag(tag, "partial-") {
            let ours = p.join(MARKER).is_file()
                || std::fs::read_dir(&p).is_ok_and(|mut d| d.next().is_none());
            if ours {
                let _ = std::fs::remove_dir_all(&p);
            }
        } else if pid_tag(tag, "old-") && !tag.ends_with(".removing") {
            let mtime = e
                .metadata()
                .and_then(|m| m.modified())
                .unwrap_or(std::time::UNIX_EPOCH);
            old.push((mtime, p));
        }
    }
    old.sort();
    if std::fs::symlink_metadata(&r.dir).is_err() {
        if let Some((_, newest)) = old.pop() {
            let _ = std::fs::rename(&newest, &r.dir);
        }
    }
    for (_, p) in old {
        let _ = std::fs::remove_dir_all(&p);
    }
}

impl Staging {
    /// Checks the target (see [`super::target`]), locks it, removes stale staging left by
    /// killed runs, refuses an existing directory that `out.replace` does not allow, and
    /// creates the staging directory with the output marker in it.
    pub fn new(out: &OutDir) -> CliResult<Self> {
        let resolved = resolve(out)?;
        std::fs::create_dir_all(&resolved.parent).map_err(|e| CliError::io(&resolved.parent, e))?;
        let lock = OutputLock::acquire(resolved.sibling("lock"), &out.path)?;
        remove_stale(&resolved);
        check_replaceable(out, &resolved)?;
        let tmp = resolved.sibling(&format!("partial-{}", std::process::id()));
        // Registered first: a signal right after `create_dir` still removes it.
        cleanup::register(&tmp);
        if let Err(e) = std::fs::create_dir(&tmp) {
            cleanup::unregister(&tmp);
            return Err(CliError::io(&tmp, e));
        }
        let stage = Self {
            out: out.clone(),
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

    /// Path of a file inside the staging directory (creating parent folders below it, but
    /// never the staging directory itself: once a signal handler has removed it, writes
    /// fail instead of recreating it).
    pub fn path(&self, rel: &str) -> CliResult<PathBuf> {
        let p = self.tmp.join(rel);
        let mut dir = self.tmp.clone();
        let parents: Vec<_> = Path::new(rel).parent().map_or(Vec::new(), |d| {
            d.components()
                .map(|c| c.as_os_str().to_os_string())
                .collect()
        });
        for c in parents {
            dir.push(c);
            match std::fs::create_dir(&dir) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(CliError::io(&dir, e)),
            }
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
        let mut signals_wait = cleanup::hold();
        let target = &self.resolved.dir;
        // Checked again: the user may have made the target, or swapped in a link, since
        // the run started.
        if std::fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink()) {
            return Err(CliError::plain(format!(
                "{}: became a symbolic link during the run; nothing was replaced (ridelab replaces directories, not links)",
                self.out.path.display()
            )));
        }
        check_replaceable(&self.out, &self.resolved).map_err(|e| {
            CliError::plain(format!(
                "{e} (it was created or filled during the run; nothing was replaced)"
            ))
        })?;
        // An empty directory is replaced by the rename itself (rename(2) replaces an empty
        // directory atomically); only a non-empty one is moved aside.
        let non_empty = std::fs::read_dir(target).is_ok_and(|mut d| d.next().is_some());
        let aside = if non_empty {
            let old = self
                .resolved
                .sibling(&format!("old-{}", std::process::id()));
            std::fs::rename(target, &old).map_err(|e| CliError::io(&self.out.path, e))?;
            Some(old)
        } else {
            None
        };
        if let Err(e) = std::fs::rename(&self.tmp, target) {
            if let Some(old) = &aside {
                let _ = std::fs::rename(old, target);
            }
            return Err(CliError::io(&self.out.path, e));
        }
        self.done = true;
        // Unregistered under the same guard: a signal now finds nothing to remove.
        signals_wait.retain(|p| p != &self.tmp);
        drop(signals_wait);
        if let Some(old) = aside {
            // The new output is in place; a failure here leaves `.<name>.old-*`, which the
            // next run on this target removes.
            let _ = std::fs::remove_dir_all(old);
        }
        Ok(self.out.path.clone())
    }

    /// A hidden sibling of the target, `.<name>.<tag>` (a batch's journal), guarded by
    /// the same lock.
    pub fn sibling(&self, tag: &str) -> PathBuf {
        self.resolved.sibling(tag)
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
