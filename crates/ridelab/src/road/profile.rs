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
    /// value of the smooth part (zero for a step); the Dirac part is applied as an impulse
    /// at the jump (see [`Profile::jumps`] and `Plant::apply_jump`).
    fn slope(&self, s: f64) -> f64;
    /// Height and slope together, `(height(s), slope(s))` bit for bit; profiles that share
    /// work between the two (an interpolant, a fade of an inner profile) override it, since
    /// the right-hand side asks for both at every evaluation.
    fn height_slope(&self, s: f64) -> (f64, f64) {
        (self.height(s), self.slope(s))
    }
    /// Distances (m, ascending) where the profile or one of its first two derivatives
    /// jumps. Empty for a profile that is smooth everywhere.
    fn breakpoints(&self) -> Vec<f64>;
    /// The breakpoints where the height itself jumps (abrupt edges, steps), with the jump
    /// Δh = h(s) − h(s⁻) in m. Found from the heights on both sides of each breakpoint,
    /// so every profile has it; a jump below [`MIN_JUMP`] is not one.
    fn jumps(&self) -> Vec<(f64, f64)> {
        self.breakpoints()
            .into_iter()
            .filter_map(|s| {
                let dh = self.height(s) - self.height(s.next_down());
                (dh.abs() > MIN_JUMP).then_some((s, dh))
            })
            .collect()
    }
}

/// The smallest height jump (m) treated as an abrupt edge: 0.1 nm, far below any road
/// step and far above the rounding of a smooth profile across one ulp of distance.
pub const MIN_JUMP: f64 = 1e-10;
