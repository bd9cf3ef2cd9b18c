//! Ride metrics: r.m.s., peak, crest factor, ISO 2631-1 weighting and VDV, Welch PSD.

pub mod iso2631;
pub mod metric;
pub mod online;
pub mod psd;
pub mod summary;
pub mod welch_online;

pub use metric::{Metric, Metrics};
pub use online::OnlineMetrics;
