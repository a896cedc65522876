//! A subscriber to one of the node's input services.

use core::fmt::Debug;
use core::ops::ControlFlow;

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ZeroCopySend;

use super::service::open_or_create_pubsub;
use super::{Ipc, IpcError, IpcNode, ServiceSettings};

/// What one [`InputSubscriber::receive_each`] call saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReceiveSummary {
    /// Samples handed to the callback.
    pub received: u32,
    /// Whether receiving stopped on an error (the rest stays queued for the next call).
    pub failed: bool,
    /// Whether the callback asked to stop (the rest stays queued for the next call).
    pub stopped: bool,
}

/// Subscriber of `T` on one service.
pub struct InputSubscriber<T: Debug + ZeroCopySend + 'static> {
    service: String,
    subscriber: Subscriber<Ipc, T, ()>,
}

impl<T: Debug + ZeroCopySend + 'static> InputSubscriber<T> {
    /// Opens or creates service `name` (with `settings` if created) and subscribes to it. The
    /// publisher may come later, go away and come back (a replay restarted): iceoryx2 connects
    /// it on the next receive.
    pub fn create(
        node: &IpcNode,
        name: &str,
        settings: &ServiceSettings,
    ) -> Result<Self, IpcError> {
        let subscriber = open_or_create_pubsub::<T>(node, name, settings)?
            .subscriber_builder()
            .create()
            .map_err(|reason| IpcError::Subscriber {
                service: name.to_owned(),
                reason,
            })?;
        Ok(Self {
            service: name.to_owned(),
            subscriber,
        })
    }

    /// The service this subscribes to.
    pub fn service(&self) -> &str {
        &self.service
    }

    /// Hands every waiting sample to `on_sample`, oldest first, reading it in place in shared
    /// memory; returns how many there were.
    ///
    /// Real-time use: `receive` takes the next offset from a lock-free shared-memory queue and
    /// never blocks. It allocates only while it connects a newly appeared publisher (mapping
    /// that publisher's data segment), which happens once per publisher start, not per sample.
    pub fn receive_each(&self, mut on_sample: impl FnMut(&T)) -> ReceiveSummary {
        self.receive_until(|sample| {
            on_sample(sample);
            ControlFlow::Continue(())
        })
    }

    /// As [`Self::receive_each`], but stops after a sample for which `on_sample` breaks: the
    /// real-time loop bounds its work per tick this way, whatever a publisher sends.
    pub fn receive_until(
        &self,
        mut on_sample: impl FnMut(&T) -> ControlFlow<()>,
    ) -> ReceiveSummary {
        let mut summary = ReceiveSummary::default();
        loop {
            match self.subscriber.receive() {
                Ok(Some(sample)) => {
                    summary.received += 1;
                    if on_sample(&sample).is_break() {
                        summary.stopped = true;
                        return summary;
                    }
                }
                Ok(None) => return summary,
                Err(_) => {
                    summary.failed = true;
                    return summary;
                }
            }
        }
    }

    /// Whether samples are waiting (an error counts as none). Real-time use: like `receive`,
    /// a look at the lock-free queue.
    pub fn has_waiting(&self) -> bool {
        self.subscriber.has_samples().unwrap_or(false)
    }
}
