//! The road-profile abstraction: a height as a function of distance along one track.

/// A road profile in space: height `h(s)` in m (up positive) at distance `s` in m along
/// the track, and its slope `dh/ds` (dimensionless). A wheel moving at speed `V` sees the
/// road rate `ż_r = V · dh/ds`.
///
/// Profiles are defined for every `s` (they are zero, or hold their end value, outside
/// their own support) and report the distances where they are not smooth, so that the
/// simulation can land an integration step on each.
pub trait Profile: Send + Sync + std::fmt::Debug {
    /// Height h(s) in m.
    fn height(&self, s: f64) -> f64;
    /// Slope dh/ds (m/m). At a jump (an abrupt edge) the slope is taken as the one-sided
    /// value of the smooth part (zero for a step): the Dirac part is not represented.
    fn slope(&self, s: f64) -> f64;
    /// Distances (m, ascending) where the profile or one of its first two derivatives
    /// jumps. Empty for a profile that is smooth everywhere.
    fn breakpoints(&self) -> Vec<f64>;
}
