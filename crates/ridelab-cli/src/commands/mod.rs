//! One module per subcommand.

pub mod compare;
pub mod freq;
pub mod linear;
pub mod run;
pub mod sweep;
