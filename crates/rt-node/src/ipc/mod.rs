//! The node's side of iceoryx2: one node per thread, the three publish-subscribe services of
//! `interfaces.md` with their same-named event services, and the ports the real-time loop and
//! the replay/record commands use.
//!
//! Everything here is set-up code: it allocates, touches the file system and may fail with an
//! [`IpcError`] that names the service. The only calls meant for the 1 kHz thread are
//! [`NotifyingPublisher::publish`] and [`InputSubscriber`]'s receive calls.
//!
//! iceoryx2's `ipc::Service` ports are not `Send` (they share state through `Rc`), so a port is
//! created on the thread that uses it: the real-time loop builds its own node and ports inside
//! its thread.

mod error;
mod node;
mod node_counter;
mod publisher;
mod root_dir;
mod service;
mod settings;
mod source_publishers;
mod subscriber;

pub use error::{IpcError, PublishError};
pub use node::{cleanup_dead_nodes, create_node, DeadNodeCleanup};
pub use publisher::{NotifyingPublisher, PublisherRole};
pub use root_dir::UnsafeRoot;
pub use service::{open_or_create_event, open_or_create_pubsub};
pub use settings::{ServiceSettings, SettingMismatch};
pub use source_publishers::SourcePublishers;
pub use subscriber::{InputSubscriber, ReceiveSummary};

/// The iceoryx2 service variant used everywhere: inter-process, shared memory.
pub type Ipc = iceoryx2::service::ipc::Service;

/// An iceoryx2 node of the [`Ipc`] variant.
pub type IpcNode = iceoryx2::node::Node<Ipc>;
