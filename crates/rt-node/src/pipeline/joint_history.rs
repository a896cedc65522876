//! The last joint states, oldest first, in a fixed ring: each stream tick takes the newest one
//! stamped at or before its own time, so a joint state that arrives early is not used too soon.

use super::joint_check::CheckedJoint;

/// Joint states kept: every one the node's joint-state queue can hold (256, the subscriber
/// buffer of `elbow/joint_state`), plus 16 for a source running 16 ms ahead of the EMG. After a
/// stall the loop drains all waiting joint states before the EMG frames that waited with them,
/// so the EMG ticks from the start of the stall must still find the joint states stamped at
/// their own time, not the oldest of the newest few. `tests/ipc_queue_depths.rs` checks this
/// against the service settings.
pub const JOINT_HISTORY: usize = 256 + 16;

#[derive(Debug, Clone, Copy)]
pub(super) struct JointHistory {
    ring: [CheckedJoint; JOINT_HISTORY],
    len: usize,
    /// Index of the oldest entry.
    start: usize,
}

impl Default for JointHistory {
    fn default() -> Self {
        Self {
            ring: [CheckedJoint::default(); JOINT_HISTORY],
            len: 0,
            start: 0,
        }
    }
}

impl JointHistory {
    pub(super) fn push(&mut self, joint: CheckedJoint) {
        if self.len == JOINT_HISTORY {
            self.ring[self.start] = joint;
            self.start = (self.start + 1) % JOINT_HISTORY;
        } else {
            self.ring[(self.start + self.len) % JOINT_HISTORY] = joint;
            self.len += 1;
        }
    }

    fn iter(&self) -> impl DoubleEndedIterator<Item = &CheckedJoint> {
        (0..self.len).map(move |k| &self.ring[(self.start + k) % JOINT_HISTORY])
    }

    /// The newest state stamped at or before `t_ns`, else the oldest one kept.
    pub(super) fn at(&self, t_ns: u64) -> Option<&CheckedJoint> {
        self.iter()
            .rev()
            .find(|j| j.state.t_ns <= t_ns)
            .or_else(|| self.iter().next())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::JointState;

    fn joint(t_ns: u64) -> CheckedJoint {
        CheckedJoint {
            state: JointState {
                t_ns,
                angle_rad: t_ns as f64,
                ..JointState::default()
            },
            ..CheckedJoint::default()
        }
    }

    #[test]
    fn a_tick_takes_the_newest_state_at_or_before_it_else_the_oldest() {
        let mut h = JointHistory::default();
        assert!(h.at(5).is_none());
        [10, 20, 30].into_iter().for_each(|t| h.push(joint(t)));
        assert_eq!(h.at(25).map(|j| j.state.t_ns), Some(20));
        assert_eq!(h.at(30).map(|j| j.state.t_ns), Some(30));
        assert_eq!(h.at(5).map(|j| j.state.t_ns), Some(10));
    }

    #[test]
    fn a_full_ring_drops_the_oldest() {
        let mut h = JointHistory::default();
        (1..=JOINT_HISTORY as u64 + 2).for_each(|t| h.push(joint(t)));
        assert_eq!(h.at(0).map(|j| j.state.t_ns), Some(3));
        assert_eq!(
            h.at(u64::MAX).map(|j| j.state.t_ns),
            Some(JOINT_HISTORY as u64 + 2)
        );
    }
}
