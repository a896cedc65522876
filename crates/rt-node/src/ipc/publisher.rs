//! A publisher that wakes its subscribers: send a sample, then notify the same-named event service.

use core::fmt::Debug;

use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::prelude::{PortFactory as _, ZeroCopySend};

use super::service::{open_or_create_event, open_or_create_pubsub};
use super::{Ipc, IpcError, IpcNode, PublishError, ServiceSettings};

/// Whether other publishers may share the service.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PublisherRole {
    /// The only publisher (rt-node on `elbow/torque`): a second one is refused with
    /// [`IpcError::AlreadyPublished`]. (A service with room for more is refused before that,
    /// by [`ServiceSettings::verify`].)
    Exclusive,
    /// One of possibly several publishers, up to what the service admits.
    Shared,
}

/// Publisher of `T` on one service plus the notifier of its event service.
pub struct NotifyingPublisher<T: Debug + ZeroCopySend + 'static> {
    service: String,
    publisher: Publisher<Ipc, T, ()>,
    notifier: Notifier<Ipc>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> NotifyingPublisher<T> {
    /// Opens or creates service `name` (with `settings` if created) and its event service, and
    /// creates the publisher and the notifier. Call [`super::create_node`] first, which removes
    /// dead nodes: a killed predecessor's publisher would otherwise still count as live.
    pub fn create(
        node: &IpcNode,
        name: &str,
        settings: &ServiceSettings,
        role: PublisherRole,
    ) -> Result<Self, IpcError> {
        let factory = open_or_create_pubsub::<T>(node, name, settings)?;
        let already_published = || IpcError::AlreadyPublished {
            service: name.to_owned(),
        };
        if role == PublisherRole::Exclusive && factory.dynamic_config().number_of_publishers() > 0 {
            return Err(already_published());
        }
        let publisher = factory
            .publisher_builder()
            .create()
            .map_err(|reason| match reason {
                PublisherCreateError::ExceedsMaxSupportedPublishers => already_published(),
                reason => IpcError::Publisher {
                    service: name.to_owned(),
                    reason,
                },
            })?;
        let notifier = open_or_create_event(node, name)?
            .notifier_builder()
            .create()
            .map_err(|reason| IpcError::Notifier {
                service: name.to_owned(),
                reason,
            })?;
        Ok(Self {
            service: name.to_owned(),
            publisher,
            notifier,
        })
    }

    /// The service this publishes on.
    pub fn service(&self) -> &str {
        &self.service
    }

    /// Sends `value` through the zero-copy path (loan an uninitialised sample in shared memory,
    /// write it once, send) and then notifies the event listeners.
    ///
    /// Real-time use: no lock and no blocking call; delivery is a write into each subscriber's
    /// shared-memory queue (the oldest entry is overwritten when a subscriber lags), and the
    /// notification is a non-blocking datagram per listener. iceoryx2 0.10 allocates one small
    /// reference-counted block per loan (`ChunkMutSharedState`); on a thread marked with
    /// [`crate::rt::pool::mark_current_thread_real_time`] that block comes from the
    /// preallocated pool, not the system allocator.
    pub fn publish(&self, value: &T) -> Result<usize, PublishError> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|_| PublishError::Loan)?;
        let delivered = sample
            .write_payload(*value)
            .send()
            .map_err(|_| PublishError::Send)?;
        self.notifier.notify().map_err(|_| PublishError::Notify)?;
        Ok(delivered)
    }
}
