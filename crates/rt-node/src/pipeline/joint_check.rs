//! Whether a joint state is physically plausible, judged as it arrives: finite, inside the
//! configured range of the elbow, and not moving faster than the configured bound (as
//! reported, and as implied by the step from the last plausible state). A state that fails is
//! kept with the last plausible angle in its place, so the model never runs outside the range
//! it was made for, and flagged ANGLE_FAULT for the ticks that use it.

use crate::messages::JointState;

/// The plausible range and speed of the elbow, radians (what `[limits]` configures).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointBounds {
    pub min_angle_rad: f64,
    pub max_angle_rad: f64,
    pub max_velocity_rad_s: f64,
}

/// A joint state as the ticks use it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct CheckedJoint {
    /// The state received, its angle replaced by the last plausible one if it failed.
    pub state: JointState,
    /// It failed a check: every tick that uses it is ANGLE_FAULT.
    pub fault: bool,
    /// Arrival time minus stamp, ns: how late it arrived on the stamp's clock, to compare with
    /// the EMG's (a clock skew).
    pub delay_ns: i128,
}

/// The checks, with the last plausible state to measure the speed from.
#[derive(Debug, Clone, Copy)]
pub(super) struct JointCheck {
    bounds: JointBounds,
    last_plausible: Option<JointState>,
}

impl JointCheck {
    pub(super) fn new(bounds: JointBounds) -> Self {
        Self {
            bounds,
            last_plausible: None,
        }
    }

    /// Checks `joint`, which arrived at `arrival_ns`.
    pub(super) fn check(&mut self, joint: &JointState, arrival_ns: u64) -> CheckedJoint {
        let delay_ns = i128::from(arrival_ns) - i128::from(joint.t_ns);
        let b = &self.bounds;
        let in_range = joint.angle_rad >= b.min_angle_rad && joint.angle_rad <= b.max_angle_rad;
        let slow_enough = joint.velocity_rad_s.abs() <= b.max_velocity_rad_s
            && self.last_plausible.is_none_or(|last| {
                // Only a later stamp measures a speed; a repeated or older stamp is a clock
                // question, judged by the skew.
                let dt_s = joint.t_ns.saturating_sub(last.t_ns) as f64 * 1e-9;
                dt_s == 0.0
                    || (joint.angle_rad - last.angle_rad).abs() <= b.max_velocity_rad_s * dt_s
            });
        // NaN fails both comparisons above, so a non-finite angle or velocity is caught too.
        if in_range && slow_enough {
            self.last_plausible = Some(*joint);
            return CheckedJoint {
                state: *joint,
                fault: false,
                delay_ns,
            };
        }
        let held_angle_rad = match self.last_plausible {
            Some(last) => last.angle_rad,
            None if joint.angle_rad.is_nan() => b.min_angle_rad.max(0.0),
            None => joint.angle_rad.clamp(b.min_angle_rad, b.max_angle_rad),
        };
        CheckedJoint {
            state: JointState {
                angle_rad: held_angle_rad,
                ..*joint
            },
            fault: true,
            delay_ns,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOUNDS: JointBounds = JointBounds {
        min_angle_rad: -0.2,
        max_angle_rad: 2.6,
        max_velocity_rad_s: 20.0,
    };

    fn joint(t_ms: u64, angle_rad: f64) -> JointState {
        JointState {
            t_ns: t_ms * 1_000_000,
            angle_rad,
            ..JointState::default()
        }
    }

    #[test]
    fn a_failed_state_carries_the_last_plausible_angle() {
        let mut c = JointCheck::new(BOUNDS);
        assert!(!c.check(&joint(0, 1.0), 0).fault);
        for bad in [f64::NAN, f64::INFINITY, 3.0, -1.0] {
            let checked = c.check(&joint(10, bad), 0);
            assert!(checked.fault, "{bad}");
            assert_eq!(checked.state.angle_rad, 1.0, "{bad}");
        }
    }

    #[test]
    fn the_speed_is_measured_from_the_last_plausible_state() {
        let mut c = JointCheck::new(BOUNDS);
        c.check(&joint(0, 1.0), 0);
        // 0.5 rad in 10 ms is 50 rad/s: too fast; 20 ms later it is 16.7 rad/s from 1.0.
        assert!(c.check(&joint(10, 1.5), 0).fault);
        assert!(!c.check(&joint(30, 1.5), 0).fault);
    }

    #[test]
    fn the_delay_is_signed() {
        let mut c = JointCheck::new(BOUNDS);
        assert_eq!(c.check(&joint(5, 1.0), 2_000_000).delay_ns, -3_000_000);
    }

    #[test]
    fn before_any_plausible_state_the_angle_is_clamped_into_the_range() {
        let mut c = JointCheck::new(BOUNDS);
        assert_eq!(c.check(&joint(0, 9.0), 0).state.angle_rad, 2.6);
        assert_eq!(c.check(&joint(0, f64::NAN), 0).state.angle_rad, 0.0);
    }
}
