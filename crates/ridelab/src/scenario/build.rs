//! From a validated schema to models: every range check here names its key path. One
//! file per part of a scenario: `vehicle` (with `damper`), `road` (and loads),
//! `settings`, `control`.

mod control;
mod damper;
mod road;
mod settings;
mod vehicle;

pub(crate) use control::commanded_dampers;
pub use control::controller;
pub use damper::damper;
pub use road::{
    iso8608_part, iso8608_settings, loads, motion, parse_csv_road, read_csv_road, road,
};
pub use settings::settings;
pub use vehicle::vehicle;

use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;

/// The master random stream of run `run_index` of a scenario with `seed`: ChaCha8
/// seeded from the seed, on stream `run_index` (one independent stream per run).
pub fn rng(seed: u64, run_index: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(run_index);
    r
}
