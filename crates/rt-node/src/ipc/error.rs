//! Errors of the iceoryx2 set-up (one enum, each variant naming the service at fault) and of
//! the real-time publish call (a `Copy` enum, so the 1 kHz thread can count it without
//! allocating).

use super::root_dir::UnsafeRoot;
use super::SettingMismatch;
use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::notifier::NotifierCreateError;
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::port::subscriber::SubscriberCreateError;
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError,
};

/// Why a node, service or port could not be set up.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IpcError {
    /// The iceoryx2 root directory is not this user's alone.
    #[error(transparent)]
    UnsafeRoot(#[from] UnsafeRoot),
    /// iceoryx2's node counter in shared memory could not be opened or created.
    #[error("cannot create the iceoryx2 node \"{node}\": {counter}")]
    NodeCounter { node: String, counter: String },
    /// The iceoryx2 node could not be created (shared-memory or file-system permissions, say).
    #[error("cannot create the iceoryx2 node \"{node}\": {reason:?}")]
    Node {
        node: String,
        reason: NodeCreationFailure,
    },
    /// The name is not a valid iceoryx2 service or node name.
    #[error("invalid iceoryx2 name \"{name}\" (at most 255 printable characters, not empty)")]
    InvalidName { name: String },
    /// An existing service carries another payload type (or another layout of it).
    #[error(
        "service {service} carries another payload type than {payload} (MSG_VERSION {})",
        crate::messages::MSG_VERSION
    )]
    PayloadMismatch {
        service: String,
        payload: &'static str,
    },
    /// An existing service was created (by another process) with settings the node would not
    /// have chosen: it could let a second publisher forge samples, or drop or hold back data.
    #[error(
        "service {service} has {mismatch}: another process created it first, with settings of \
         its own; stop the processes holding it open (pids {held_by:?}), see SECURITY.md"
    )]
    Settings {
        service: String,
        mismatch: SettingMismatch,
        /// Pids of the other live processes that have the service open.
        held_by: Vec<i32>,
    },
    /// An existing service could not be opened.
    #[error("cannot open service {service}: {reason:?}")]
    Open {
        service: String,
        reason: PublishSubscribeOpenError,
    },
    /// The service did not exist and could not be created.
    #[error("cannot create service {service}: {reason:?}")]
    Create {
        service: String,
        reason: PublishSubscribeCreateError,
    },
    /// Other processes kept creating and removing the service while we tried to open it.
    #[error("service {service} kept appearing and disappearing while opening it; try again")]
    InFlux { service: String },
    /// The same-named event service could not be opened or created.
    #[error("cannot open or create the event service {service}: {reason:?}")]
    Event {
        service: String,
        reason: EventOpenOrCreateError,
    },
    /// The notifier on the event service could not be created.
    #[error("cannot create a notifier on the event service {service}: {reason:?}")]
    Notifier {
        service: String,
        reason: NotifierCreateError,
    },
    /// A live publisher already owns a service that allows only one.
    #[error("another rt-node is already publishing on {service}")]
    AlreadyPublished { service: String },
    /// The publisher could not be created for another reason.
    #[error("cannot create a publisher on {service}: {reason:?}")]
    Publisher {
        service: String,
        reason: PublisherCreateError,
    },
    /// The subscriber could not be created.
    #[error("cannot create a subscriber on {service}: {reason:?}")]
    Subscriber {
        service: String,
        reason: SubscriberCreateError,
    },
}

/// Why one publish did not reach the subscribers; counted by the real-time loop, never fatal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PublishError {
    /// No free sample in the publisher's shared-memory pool.
    #[error("no free sample to loan")]
    Loan,
    /// The sample was written but could not be delivered.
    #[error("the sample could not be delivered")]
    Send,
    /// The sample was delivered but the event listeners could not be woken.
    #[error("the event listeners could not be notified")]
    Notify,
}
