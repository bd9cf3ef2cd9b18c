//! One module per subcommand.

pub mod batch;
pub mod characterize;
pub mod compare;
pub mod compare_psd;
pub mod covariance;
pub mod design;
pub mod fis;
pub mod fmu;
pub mod freq;
pub mod linear;
pub mod optimize;
pub mod run;
pub mod run_psd;
pub mod sweep;
pub mod train;
pub mod ts;
pub mod ts_affine;
pub mod ts_synthesize;
pub mod ts_vehicle;
