//! Batches: many runs derived from one scenario by parameter paths, each with its own
//! random stream, resumable after any interruption, collected into one table
//! (docs/scenarios.md, "Batches and Monte Carlo"; docs/outputs.md, `batch.parquet`).
//!
//! - [`plan`]: the batch file ([`BatchSpec`]) and its validated plan ([`BatchPlan`]):
//!   the parameters with their [`distribution`]s, the master seed, run i's scenario;
//! - [`journal`]: the append-only, self-checking record of finished runs;
//! - [`engine`]: runs what the journal lacks in parallel ([`run`]) into a [`BatchResult`],
//!   through a [`Session`] that a distributed driver can also feed;
//! - [`chunk`] and [`payload`]: some runs of a batch run elsewhere (a Ray worker), the
//!   plan sent there and their rows sent back as an Arrow table;
//! - [`table`]: the result as `batch.csv` and `batch.parquet`;
//! - [`statistics`]: Monte Carlo statistics of each metric (mean with its confidence
//!   interval, percentiles, histogram, empirical CDF, convergence of the mean).

pub mod chunk;
pub mod distribution;
pub mod engine;
pub mod journal;
pub mod payload;
pub mod plan;
pub mod statistics;
pub mod table;

pub use distribution::Distribution;
pub use engine::{run, run_one, run_with, BatchOptions, BatchResult, RunOutcome, Session};
pub use plan::{BatchPlan, BatchSpec, RoadStreams};
