//! The publishing side of the node's inputs, as every EMG source needs it: an amplifier driver,
//! `rt-node replay`, the benchmark's source and the tests' feeders.

use super::{IpcError, IpcNode, NotifyingPublisher, PublisherRole, ServiceSettings};
use crate::messages::{EmgFrame, JointState};

/// An `EmgFrame` publisher and a `JointState` publisher, with the settings the node
/// subscribes with; each publish also notifies the same-named event service.
pub struct SourcePublishers {
    pub emg: NotifyingPublisher<EmgFrame>,
    pub joint_state: NotifyingPublisher<JointState>,
}

impl SourcePublishers {
    /// Opens or creates both services and their publishers.
    pub fn create(
        node: &IpcNode,
        emg_service: &str,
        joint_state_service: &str,
        role: PublisherRole,
    ) -> Result<Self, IpcError> {
        Ok(Self {
            emg: NotifyingPublisher::create(node, emg_service, &ServiceSettings::EMG, role)?,
            joint_state: NotifyingPublisher::create(
                node,
                joint_state_service,
                &ServiceSettings::JOINT_STATE,
                role,
            )?,
        })
    }
}
