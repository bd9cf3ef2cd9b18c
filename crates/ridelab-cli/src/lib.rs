//! The `ridelab` command-line tool as a library: thin commands over `ridelab`, plus report
//! writing (plots, HTML). `main.rs` only parses arguments and prints errors.

pub mod commands;
pub mod error;
pub mod figures;
pub mod output;
pub mod plot_buffer;
pub mod report;
pub mod study;
