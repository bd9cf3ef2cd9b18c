//! The flat table of per-instant quantities that `outputs_explicit` fills once per
//! call, and where each output channel reads its value from.

use super::{MAX_CORNERS, MAX_Q};

#[derive(Debug, Clone, Copy)]
/// Where an output channel's value comes from: a slot of the flat table that
/// `outputs_explicit` fills once per call (q, q̇, q̈, then N_CQ quantities per corner), or
/// an element state read straight from x. Gathering from a table keeps the per-channel
/// cost at one load however many channels a model has.
pub(super) enum Out {
    Flat(usize),
    State(usize),
}

pub(super) const N_CQ: usize = 20;
pub(super) const FLAT: usize = 3 * MAX_Q + MAX_CORNERS * N_CQ;
const _: () = assert!(
    Cq::StrutForce as usize + 1 == N_CQ,
    "one slot per corner quantity"
);

pub(super) fn flat_q(j: usize) -> usize {
    j
}
pub(super) fn flat_v(j: usize) -> usize {
    MAX_Q + j
}
pub(super) fn flat_a(j: usize) -> usize {
    2 * MAX_Q + j
}
pub(super) fn flat_corner(i: usize, q: Cq) -> usize {
    3 * MAX_Q + i * N_CQ + q as usize
}

/// Per-corner output quantities, in their slot order within a corner's block.
#[derive(Debug, Clone, Copy)]
pub(super) enum Cq {
    Road = 0,
    RoadRate,
    Wheel,
    WheelVel,
    Body,
    BodyVel,
    BodyAcc,
    Travel,
    TravelVel,
    Spring,
    Damper,
    Tire,
    Command,
    ActuatorForce,
    ActuatorPower,
    Bar,
    Camber,
    StrutLength,
    TrackChange,
    StrutForce,
}
