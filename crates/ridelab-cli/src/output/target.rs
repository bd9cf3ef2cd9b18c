//! Which `--out` directories ridelab may write or replace.
//!
//! A run never writes into, or replaces, the file-system root, the working directory or
//! any directory above it, or a directory that holds one of the run's input files: with
//! `--force` those used to be emptied. An existing non-empty directory is replaced only
//! with `--force`, and then only if it is a ridelab output (it has the [`MARKER`] file);
//! anything else needs `--force-foreign` as well.

use super::MARKER;
use crate::error::{CliError, CliResult};
use std::ffi::OsString;
use std::path::{Component, Path, PathBuf};

/// What an existing, non-empty output directory may be replaced by a new run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Replace {
    /// No `--force`: an existing non-empty directory is refused.
    Never,
    /// `--force`: only a ridelab output directory is replaced.
    RidelabOutput,
    /// `--force --force-foreign`: any directory that passes the safety checks.
    Anything,
}

impl Replace {
    pub fn from_flags(force: bool, force_foreign: bool) -> Self {
        match (force, force_foreign) {
            (false, _) => Replace::Never,
            (true, false) => Replace::RidelabOutput,
            (true, true) => Replace::Anything,
        }
    }
}

/// An output directory as the user named it (`--out`), with the input files the run reads.
#[derive(Debug, Clone)]
pub struct OutDir {
    /// The path as given; messages show it so.
    pub path: PathBuf,
    pub replace: Replace,
    /// Input files of the run: the output may not be or contain the directory of any.
    pub inputs: Vec<PathBuf>,
}

impl OutDir {
    pub fn new(path: impl Into<PathBuf>, replace: Replace, inputs: &[&Path]) -> Self {
        Self {
            path: path.into(),
            replace,
            inputs: inputs.iter().map(|p| p.to_path_buf()).collect(),
        }
    }
    /// The same output directory, with more input files (those a study file refers to).
    pub fn with_inputs(&self, more: &[&Path]) -> Self {
        let mut o = self.clone();
        o.inputs.extend(more.iter().map(|p| p.to_path_buf()));
        o
    }
}

/// Top-level files of the output contract (docs/outputs.md): an output written before
/// the marker file existed has one of them.
const CONTRACT_FILES: &[&str] = &[
    "metrics.json",
    "comparison.csv",
    "results.csv",
    "loops.csv",
    "surface.csv",
    "frequency_response.csv",
    "ts_model.json",
    "validation.json",
    "controller.json",
    "weights.json",
    "pid.json",
    "batch.json",
    "batch.csv",
    "montecarlo.json",
];

/// Every other top-level name a ridelab command writes. An unmarked directory counts as
/// an earlier output only if all its entries are such names: `results.csv` alone is a
/// common name, and a folder with `results.csv` beside `thesis.tex` is not an output.
const OTHER_OUTPUT_NAMES: &[&str] = &[
    "plots",
    "report.html",
    "channels.json",
    "timeseries.csv",
    "scenario.toml",
    "summary.csv",
    "sector_exits.json",
    "closed_loop.csv",
    "closed_loop.json",
    "training.csv",
    "tuning.csv",
    "batch.parquet",
    "statistics.csv",
    MARKER,
];

/// The longest file name most file systems take (ext4, XFS, tmpfs, APFS), in bytes.
const NAME_MAX: usize = 255;

/// The output directory resolved: absolute, with `..` and symbolic links of its parents
/// resolved.
#[derive(Debug, Clone)]
pub(crate) struct Resolved {
    /// The directory itself (it need not exist yet).
    pub dir: PathBuf,
    /// Its parent, where the lock and staging siblings live.
    pub parent: PathBuf,
    /// The directory's name as used for sibling names (shortened if need be).
    pub stem: String,
}

impl Resolved {
    /// A hidden sibling of the output directory: `.<name>.<tag>`.
    pub fn sibling(&self, tag: &str) -> PathBuf {
        self.parent.join(format!(".{}.{tag}", self.stem))
    }
    /// The prefix of every sibling name, for finding stale ones.
    pub fn sibling_prefix(&self) -> String {
        format!(".{}.", self.stem)
    }
}

fn refuse(out: &OutDir, why: impl std::fmt::Display) -> CliError {
    CliError::plain(format!("{}: {why}", out.path.display()))
}

#[cfg(unix)]
fn same_device(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt as _;
    a.dev() == b.dev()
}

#[cfg(not(unix))]
fn same_device(_a: &std::fs::Metadata, _b: &std::fs::Metadata) -> bool {
    true
}

/// Lexically removes `.` and `..` from an absolute path (as the shell's `cd` does, not
/// as the kernel resolves `link/..`).
fn normalise(p: &Path) -> PathBuf {
    let mut n = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                n.pop();
            }
            other => n.push(other.as_os_str()),
        }
    }
    n
}

/// The canonical form of a path that may not exist: its nearest existing ancestor
/// canonicalised (symbolic links resolved), then the rest appended.
fn canonical_maybe_missing(p: &Path) -> std::io::Result<PathBuf> {
    let mut rest: Vec<OsString> = Vec::new();
    let mut base = p.to_path_buf();
    loop {
        match base.canonicalize() {
            Ok(c) => {
                let mut out = c;
                for r in rest.iter().rev() {
                    out.push(r);
                }
                return Ok(out);
            }
            Err(e) => {
                let Some(name) = base.file_name().map(|n| n.to_os_string()) else {
                    return Err(e);
                };
                rest.push(name);
                if !base.pop() {
                    return Err(e);
                }
            }
        }
    }
}

/// A file name short enough that `.<stem>.<tag>` fits in [`NAME_MAX`] bytes: a long name
/// keeps its first bytes and gains a hash of the whole name, so two long names that share
/// a prefix still get distinct siblings.
/// A name that is not UTF-8 is treated the same way: its lossy form (which two different
/// names can share) plus the hash of its bytes.
fn sibling_stem(raw: &std::ffi::OsStr) -> String {
    const ROOM_FOR_TAGS: usize = 40;
    let (name, exact) = match raw.to_str() {
        Some(s) => (s.to_string(), true),
        None => (raw.to_string_lossy().into_owned(), false),
    };
    if exact && name.len() + ROOM_FOR_TAGS <= NAME_MAX {
        return name;
    }
    let mut cut = name.len().min(160);
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    // FNV-1a, 64 bit: stable across platforms and versions, unlike std's hasher.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in raw.as_encoded_bytes() {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{}~{h:016x}", &name[..cut])
}

/// Resolves `--out` and refuses the directories no run may write or replace: the root,
/// the working directory or an ancestor of it, a directory holding an input file, a
/// symbolic link, and a path that exists and is not a directory. Writes nothing.
pub(crate) fn resolve(out: &OutDir) -> CliResult<Resolved> {
    if out.path.as_os_str().is_empty() {
        return Err(CliError::plain("--out: empty path; name a new directory"));
    }
    let abs = std::path::absolute(&out.path).map_err(|e| CliError::io(&out.path, e))?;
    let abs = normalise(&abs);
    if let Ok(m) = std::fs::symlink_metadata(&abs) {
        if m.file_type().is_symlink() {
            return Err(refuse(
                out,
                "--out is a symbolic link; ridelab replaces directories, not links: give the directory it points to, or a new one",
            ));
        }
        if !m.is_dir() {
            return Err(refuse(
                out,
                "--out exists and is not a directory; name a directory (new, empty, or an earlier ridelab output)",
            ));
        }
    }
    let dir = canonical_maybe_missing(&abs).map_err(|e| CliError::io(&out.path, e))?;
    let (Some(parent), Some(name)) = (dir.parent(), dir.file_name()) else {
        return Err(refuse(
            out,
            "--out is the file-system root; name a new directory",
        ));
    };
    let cwd = std::env::current_dir()
        .and_then(|c| c.canonicalize())
        .map_err(|e| CliError::plain(format!("working directory: {e}")))?;
    if cwd.starts_with(&dir) {
        return Err(refuse(
            out,
            "--out is the working directory or contains it; ridelab never writes into or replaces such a directory: name a new one, e.g. --out out/run",
        ));
    }
    for input in &out.inputs {
        // The file itself resolved, and the folder that holds it (which, for an input
        // given through a symbolic link, is not the resolved file's folder).
        let resolved = input.canonicalize().ok();
        let held = match (input.parent(), input.file_name()) {
            (Some(p), Some(n)) => {
                let p = if p.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    p
                };
                p.canonicalize().ok().map(|p| p.join(n))
            }
            _ => None,
        };
        for ci in [resolved, held].into_iter().flatten() {
            if ci.starts_with(&dir) {
                return Err(refuse(
                    out,
                    format!(
                        "--out contains the input file {}; ridelab never writes into or replaces a directory that holds its inputs: name a new one",
                        input.display()
                    ),
                ));
            }
        }
    }
    if let (Ok(d), Ok(p)) = (std::fs::metadata(&dir), std::fs::metadata(parent)) {
        if !same_device(&d, &p) {
            return Err(refuse(
                out,
                "--out is a mount point; ridelab replaces an output by renaming, which cannot cross file systems: name a directory inside it",
            ));
        }
    }
    Ok(Resolved {
        parent: parent.to_path_buf(),
        stem: sibling_stem(name),
        dir,
    })
}

/// Whether a directory is a ridelab output: it has the marker, or (written before the
/// marker existed) a top-level file of the output contract and nothing that ridelab does
/// not write.
pub(crate) fn is_ridelab_output(dir: &Path) -> bool {
    if dir.join(MARKER).is_file() {
        return true;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return false;
    };
    let mut contract = false;
    for e in entries {
        let Ok(e) = e else { return false };
        let name = e.file_name();
        let Some(name) = name.to_str() else {
            return false;
        };
        if CONTRACT_FILES.contains(&name) {
            contract = true;
        } else if !(OTHER_OUTPUT_NAMES.contains(&name)
            || (name.starts_with("validation-") && name.ends_with(".csv")))
        {
            return false;
        }
    }
    contract
}

/// Refuses to replace an existing non-empty directory unless `out.replace` allows it.
/// Called with the output lock held when the run starts, and again just before the
/// output is renamed into place: the lock keeps other ridelab runs out, not the user,
/// who may have created the directory or put files in it meanwhile.
pub(crate) fn check_replaceable(out: &OutDir, r: &Resolved) -> CliResult<()> {
    let mut entries = match std::fs::read_dir(&r.dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(CliError::io(&out.path, e)),
    };
    if entries.next().is_none() {
        return Ok(());
    }
    match out.replace {
        Replace::Never => Err(refuse(
            out,
            "output directory exists and is not empty (use --force to replace it)",
        )),
        Replace::RidelabOutput if !is_ridelab_output(&r.dir) => Err(refuse(
            out,
            format!(
                "is not a ridelab output directory (no {MARKER} marker, no metrics.json or other output file); --force replaces only ridelab outputs: add --force-foreign to replace it and everything in it"
            ),
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalise_removes_dots() {
        assert_eq!(
            normalise(Path::new("/a/b/../c/./d")),
            PathBuf::from("/a/c/d")
        );
        assert_eq!(normalise(Path::new("/a/../..")), PathBuf::from("/"));
    }

    #[test]
    fn long_names_are_shortened_distinctly() {
        let a = format!("{}a", "x".repeat(249));
        let b = format!("{}b", "x".repeat(249));
        let stem = |s: &str| sibling_stem(std::ffi::OsStr::new(s));
        let (sa, sb) = (stem(&a), stem(&b));
        assert_ne!(sa, sb);
        assert!(format!(".{sa}.partial-4194304").len() <= NAME_MAX);
        assert_eq!(stem("out"), "out");
        // Multi-byte characters are cut on a boundary.
        let c = "é".repeat(127);
        assert!(stem(&c).len() < c.len());
    }

    #[test]
    fn root_and_working_directory_are_refused() {
        for p in ["/", ".", "..", "./../."] {
            let o = OutDir::new(p, Replace::Anything, &[]);
            assert!(resolve(&o).is_err(), "{p} accepted");
        }
    }
}
