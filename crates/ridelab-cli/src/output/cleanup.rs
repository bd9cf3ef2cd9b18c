//! Nothing half-written on interruption: the staging directories and lock files of a
//! running command are registered here, and a signal thread removes them on SIGINT,
//! SIGTERM or SIGHUP before the process exits with 128 + the signal number.
//!
//! A signal the parent had set to be ignored (`nohup` and SIGHUP) is left ignored.
//! `kill -9` and aborts cannot be caught; the next run on the same output removes what
//! they left (see [`super::Staging`]). A commit (the renames that put an output in place)
//! holds the registry, so a signal that arrives during it waits until the output is
//! complete, and the user finds either the old output or the new one, never neither.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, Once};

static REGISTERED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static INSTALL: Once = Once::new();

fn registry() -> MutexGuard<'static, Vec<PathBuf>> {
    // A panic while holding the registry leaves the list itself intact.
    REGISTERED.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes `path` on a signal (a directory with its contents, or a file).
pub fn register(path: &Path) {
    registry().push(path.to_path_buf());
}

pub fn unregister(path: &Path) {
    registry().retain(|p| p != path);
}

/// Holds the registry: a signal that arrives while the guard lives is handled after it
/// is dropped.
pub fn hold() -> MutexGuard<'static, Vec<PathBuf>> {
    registry()
}

/// Removes the registered paths. A directory is first renamed (`.removing`), so the
/// main thread, still writing, cannot put files back into it while it is being deleted
/// (`Staging::path` never recreates the staging directory itself).
fn remove_all(paths: &[PathBuf]) {
    for p in paths.iter().rev() {
        if p.is_dir() {
            let mut doomed = p.clone().into_os_string();
            doomed.push(".removing");
            let doomed = PathBuf::from(doomed);
            let gone = std::fs::rename(p, &doomed).is_ok();
            let _ = std::fs::remove_dir_all(if gone { &doomed } else { p });
        } else {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// Signals the parent process told us to ignore (`nohup` ignores SIGHUP, a shell's
/// background job may ignore SIGINT): read from `SigIgn` in /proc/self/status, a bit
/// mask with bit n − 1 for signal n. They stay ignored, so `nohup ridelab …` still runs on.
#[cfg(target_os = "linux")]
fn ignored_at_start(sig: i32) -> bool {
    let Ok(status) = std::fs::read_to_string("/proc/self/status") else {
        return false;
    };
    status
        .lines()
        .find_map(|l| l.strip_prefix("SigIgn:"))
        .and_then(|hex| u64::from_str_radix(hex.trim(), 16).ok())
        .is_some_and(|mask| sig >= 1 && mask & (1u64 << (sig - 1)) != 0)
}

#[cfg(all(unix, not(target_os = "linux")))]
fn ignored_at_start(_sig: i32) -> bool {
    false
}

/// Starts the signal thread (once per process). Without it (library use, tests) staging
/// directories are still removed on every error and panic, by their `Drop`.
#[cfg(unix)]
pub fn install_signal_cleanup() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    INSTALL.call_once(|| {
        let wanted: Vec<i32> = [SIGINT, SIGTERM, SIGHUP]
            .into_iter()
            .filter(|s| !ignored_at_start(*s))
            .collect();
        let Ok(mut signals) = signal_hook::iterator::Signals::new(wanted) else {
            return;
        };
        std::thread::spawn(move || {
            if let Some(sig) = signals.forever().next() {
                let paths = registry();
                remove_all(&paths);
                let name = match sig {
                    SIGINT => "SIGINT",
                    SIGTERM => "SIGTERM",
                    _ => "SIGHUP",
                };
                let staged = paths
                    .iter()
                    .any(|p| p.to_string_lossy().contains(".partial-"));
                if staged {
                    eprintln!("error: interrupted ({name}); the partial output was removed");
                } else {
                    eprintln!("error: interrupted ({name})");
                }
                std::process::exit(128 + sig);
            }
        });
    });
}

#[cfg(not(unix))]
pub fn install_signal_cleanup() {
    INSTALL.call_once(|| {});
}
