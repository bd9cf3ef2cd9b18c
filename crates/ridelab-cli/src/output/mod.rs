//! Writing output directories safely (docs/outputs.md, "Output directories").
//!
//! An output directory appears complete or not at all, never replaces anything but an
//! earlier ridelab output, and is written by one process at a time:
//! - [`target`]: which `--out` paths may be written or replaced (never `.`, `..`, an
//!   ancestor of the working directory or a directory holding an input file; with
//!   `--force` only a ridelab output unless `--force-foreign`);
//! - [`lock`]: an exclusive lock beside the target for the whole run;
//! - [`staging`]: the run writes into a hidden sibling directory, renamed into place at
//!   the end; the old output is moved aside first and removed only after the rename;
//! - [`cleanup`]: staging directories are removed on SIGINT, SIGTERM and SIGHUP, and
//!   stale ones (a killed run's) are removed by the next run on the same target;
//! - [`format`]: deterministic CSV and JSON text;
//! - [`space`]: free disk space, checked before a long run writes its files.

pub mod cleanup;
pub mod format;
pub mod lock;
pub mod space;
pub mod staging;
pub mod target;

pub use format::{csv, json, num};
pub use staging::Staging;
pub use target::{OutDir, Replace};

/// The marker file every ridelab output directory carries; `--force` replaces only
/// directories that have it (or, for outputs written before it existed, a top-level file
/// of the output contract such as `metrics.json`).
pub const MARKER: &str = ".ridelab-output";
