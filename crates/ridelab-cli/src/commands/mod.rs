//! One module per subcommand.

pub mod characterize;
pub mod compare;
pub mod freq;
pub mod linear;
pub mod run;
pub mod sweep;
