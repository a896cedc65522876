//! What every geometry computes: one muscle's path length and moment arm at one angle.

/// Path length and signed moment arm of one muscle at one elbow angle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MusclePath {
    /// Muscle–tendon (origin to insertion) length, m.
    pub mtu_length_m: f64,
    /// Moment arm about the elbow flexion axis, m; extensors negative.
    pub moment_arm_m: f64,
}
