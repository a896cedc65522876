//! What each publish-subscribe service must look like, and the check that an existing one does.
//!
//! Whoever creates a service first fixes its settings for good. A process that creates
//! `elbow/torque` with room for two publishers could publish forged samples beside the node; one
//! that does so on `emg/raw` could interleave frames of its own; a one-sample queue silently
//! drops what a lagging controller needs; without safe overflow a stalled subscriber would
//! block the 1 kHz publisher. So the node uses a service only if it is exactly what the node
//! would have created (issue 15 #5).

use core::mem::align_of;

use iceoryx2::service::static_config::publish_subscribe::StaticConfig;

/// One setting of an existing service that differs from what the node creates.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{setting} = {found}, but rt-node needs {setting} = {needed}")]
pub struct SettingMismatch {
    pub setting: &'static str,
    pub found: String,
    pub needed: String,
}

/// Quality-of-service settings a service is created with, and which an existing service must
/// have for the node (or `replay`, `record`) to use it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServiceSettings {
    /// Publishers the service admits; 1 makes a second publisher fail to start.
    pub max_publishers: usize,
    /// Samples each subscriber can queue before the oldest is overwritten.
    pub subscriber_max_buffer_size: usize,
    /// Subscribers the service admits.
    pub max_subscribers: usize,
    /// Processes that may have the service open at once: iceoryx2's default of 20 covers the
    /// publisher and every subscriber (at most 16) each in its own process.
    pub max_nodes: usize,
    /// Samples a new subscriber is handed from before it subscribed: none, so a controller that
    /// starts late never acts on old torques.
    pub history_size: usize,
    /// Samples a subscriber may hold at once; the node holds one at a time.
    pub subscriber_max_borrowed_samples: usize,
    /// A full subscriber queue drops its oldest sample instead of making the publisher wait or
    /// fail: a stalled controller must never stall the 1 kHz loop.
    pub safe_overflow: bool,
}

impl ServiceSettings {
    /// `emg/raw`: one amplifier driver or replay, a few recorders; up to 256 frames queued, i.e.
    /// at least 256 ms of EMG at one frame per millisecond: a lost frame restarts the node's
    /// stream (filters from zero, WARMUP), so the queue rides out the stalls of a shared machine.
    pub const EMG: Self = Self::with(1, 256, 8);
    /// `elbow/joint_state`: the node picks, per tick, the newest state stamped at or before the
    /// tick, and a recorder keeps every one; 256 covers a 1 kHz encoder across a long stall.
    pub const JOINT_STATE: Self = Self::with(1, 256, 8);
    /// `elbow/torque`: exactly one rt-node; each subscriber may lag up to 256 ms (a Python
    /// script, a recorder flushing to disk) before it loses samples.
    pub const TORQUE: Self = Self::with(1, 256, 16);

    /// The settings that differ between services; the rest are the same for all three.
    const fn with(
        max_publishers: usize,
        subscriber_max_buffer_size: usize,
        max_subscribers: usize,
    ) -> Self {
        Self {
            max_publishers,
            subscriber_max_buffer_size,
            max_subscribers,
            max_nodes: 20,
            history_size: 0,
            subscriber_max_borrowed_samples: 2,
            safe_overflow: true,
        }
    }

    /// Checks the static configuration of an open service carrying `T` against these settings;
    /// the first that differs is the error. The payload's type name, size and the user
    /// header were already matched by iceoryx2 when it opened the service, but it accepts a
    /// larger payload alignment, which the node would never create.
    pub fn verify<T>(&self, found: &StaticConfig) -> Result<(), SettingMismatch> {
        let usize_settings = [
            (
                "max_publishers",
                found.max_publishers(),
                self.max_publishers,
            ),
            (
                "subscriber_max_buffer_size",
                found.subscriber_max_buffer_size(),
                self.subscriber_max_buffer_size,
            ),
            (
                "max_subscribers",
                found.max_subscribers(),
                self.max_subscribers,
            ),
            ("max_nodes", found.max_nodes(), self.max_nodes),
            ("history_size", found.history_size(), self.history_size),
            (
                "subscriber_max_borrowed_samples",
                found.subscriber_max_borrowed_samples(),
                self.subscriber_max_borrowed_samples,
            ),
            (
                "payload alignment",
                found.message_type_details().payload.alignment(),
                align_of::<T>(),
            ),
        ];
        let mismatch = |setting: &'static str, found: String, needed: String| {
            Err(SettingMismatch {
                setting,
                found,
                needed,
            })
        };
        for (setting, found, needed) in usize_settings {
            if found != needed {
                return mismatch(setting, found.to_string(), needed.to_string());
            }
        }
        if found.has_safe_overflow() != self.safe_overflow {
            return mismatch(
                "safe_overflow",
                found.has_safe_overflow().to_string(),
                self.safe_overflow.to_string(),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use iceoryx2::prelude::PortFactory as _;

    use super::ServiceSettings;
    use crate::ipc::{create_node, open_or_create_pubsub};
    use crate::messages::TorqueSample;

    /// Every setting the node creates with is one that a service created otherwise is refused
    /// for, by that setting's name.
    #[test]
    fn each_setting_that_differs_is_named() {
        let (node, _) = create_node("rt-node-unit-settings").unwrap();
        let base = ServiceSettings::TORQUE;
        let variants = [
            (
                "max_publishers",
                ServiceSettings {
                    max_publishers: 3,
                    ..base
                },
            ),
            (
                "subscriber_max_buffer_size",
                ServiceSettings {
                    subscriber_max_buffer_size: 8,
                    ..base
                },
            ),
            (
                "max_subscribers",
                ServiceSettings {
                    max_subscribers: 2,
                    ..base
                },
            ),
            (
                "max_nodes",
                ServiceSettings {
                    max_nodes: 40,
                    ..base
                },
            ),
            (
                "history_size",
                ServiceSettings {
                    history_size: 4,
                    ..base
                },
            ),
            (
                "subscriber_max_borrowed_samples",
                ServiceSettings {
                    subscriber_max_borrowed_samples: 1,
                    ..base
                },
            ),
            (
                "safe_overflow",
                ServiceSettings {
                    safe_overflow: false,
                    ..base
                },
            ),
        ];
        for (setting, variant) in variants {
            let name = format!("rt-node-unit/{}/settings/{setting}", std::process::id());
            let service = open_or_create_pubsub::<TorqueSample>(&node, &name, &variant).unwrap();
            assert_eq!(
                variant.verify::<TorqueSample>(service.static_config()),
                Ok(())
            );
            let mismatch = base
                .verify::<TorqueSample>(service.static_config())
                .expect_err(setting);
            assert_eq!(mismatch.setting, setting);
        }
        let name = format!("rt-node-unit/{}/settings/same", std::process::id());
        let service = open_or_create_pubsub::<TorqueSample>(&node, &name, &base).unwrap();
        assert_eq!(base.verify::<TorqueSample>(service.static_config()), Ok(()));
    }
}
