//! Road profiles in space (step, bump, bump-and-hole, sine, chirp, ISO 8608, table) and
//! the two-track road that wheels read at their own longitudinal position.

pub mod bump;
pub mod bump_hole;
pub mod fade;
pub mod iso8608;
pub mod iso8608_chunked;
pub mod motion;
pub mod profile;
mod shape;
pub mod shaping;
pub mod sine;
pub mod step;
pub mod sum;
pub mod table;
pub mod track;

pub use bump::Bump;
pub use bump_hole::BumpHole;
pub use motion::Motion;
pub use profile::Profile;
pub use sine::{Chirp, Sine};
pub use step::Step;
pub use sum::{Flat, SumProfile};
pub use table::TableProfile;
pub use track::{Road, Side};
