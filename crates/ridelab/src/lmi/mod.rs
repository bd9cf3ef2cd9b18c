//! Linear matrix inequalities: affine matrix expressions, a small SDP front end on
//! Clarabel (cargo feature `lmi`), and PDC controller synthesis for Takagi–Sugeno models
//! (docs/takagi-sugeno.md, "Synthesis").

pub mod affine;
pub mod pdc;
pub mod sdp;

pub use pdc::{synthesize, PdcDesign, PdcProblem, PdcSpec, Performance};
pub use sdp::{Lmi, Sdp, SdpSettings, SdpSolution, SdpStatus};
