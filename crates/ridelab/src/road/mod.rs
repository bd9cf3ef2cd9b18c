//! Road profiles in space (step, bump, bump-and-hole, sine, chirp, ISO 8608, table).

pub mod iso8608;
pub mod profile;

pub use profile::Profile;
