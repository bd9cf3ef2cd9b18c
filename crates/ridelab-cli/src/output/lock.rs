//! An exclusive lock on an output directory for the whole run, so that two runs on one
//! `--out` cannot both succeed with one result silently lost: the second is refused.
//!
//! The lock is an advisory `flock`-style lock (`std::fs::File::try_lock`) on a hidden
//! sibling file `.<name>.lock`. The operating system releases it when the process ends,
//! however it ends (even `kill -9`), so a crashed run never leaves the target locked. The
//! file is removed by its holder when the run ends; a process that opened the file just
//! before that removal would hold a lock on an unlinked file, so after locking it checks
//! that the path still names the file it locked, and tries again if not.

use super::cleanup;
use crate::error::{CliError, CliResult};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Held for the lifetime of a [`super::Staging`]; dropping it removes the file, then
/// releases the lock.
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
    _file: File,
}

/// Whether `path` still names the open `file` (same device and inode).
#[cfg(unix)]
fn names_file(path: &Path, file: &File) -> bool {
    use std::os::unix::fs::MetadataExt as _;
    match (std::fs::metadata(path), file.metadata()) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn names_file(path: &Path, _file: &File) -> bool {
    path.exists()
}

impl OutputLock {
    /// Takes the lock at `path` for the output directory `shown` (as the user named it),
    /// or refuses at once if another process holds it.
    pub fn acquire(path: PathBuf, shown: &Path) -> CliResult<Self> {
        // A few rounds cover a holder that removes the file between our open and lock.
        for _ in 0..16 {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| CliError::io(&path, e))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let holder = std::fs::read_to_string(&path).unwrap_or_default();
                    let holder = holder.trim();
                    let who = if holder.chars().all(|c| c.is_ascii_digit()) && !holder.is_empty() {
                        format!("another ridelab process (pid {holder})")
                    } else {
                        "another ridelab process".to_string()
                    };
                    return Err(CliError::plain(format!(
                        "{}: {who} is writing this output directory; wait for it to finish or choose another --out",
                        shown.display()
                    )));
                }
                Err(TryLockError::Error(e)) => return Err(CliError::io(&path, e)),
            }
            if !names_file(&path, &file) {
                continue;
            }
            // Our pid, for the message a second run prints; the lock itself is the flock.
            file.set_len(0).map_err(|e| CliError::io(&path, e))?;
            write!(file, "{}", std::process::id()).map_err(|e| CliError::io(&path, e))?;
            cleanup::register(&path);
            return Ok(Self { path, _file: file });
        }
        Err(CliError::plain(format!(
            "{}: could not lock the output directory ({} keeps changing); try again",
            shown.display(),
            path.display()
        )))
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still locked (the file is closed after this), see the module doc.
        let _ = std::fs::remove_file(&self.path);
        cleanup::unregister(&self.path);
    }
}
