//! Creating a node, and removing what killed processes left behind.

use iceoryx2::prelude::{
    set_log_level_from_env_or, LogLevel, NodeBuilder, NodeName, SignalHandlingMode,
};

use iceoryx2::config::Config;
use iceoryx2::node::NodeCreationFailure;

use super::node_counter::describe_node_counter;
use super::root_dir::ensure_private_root;
use super::{IpcError, IpcNode};

/// What a dead-node cleanup achieved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DeadNodeCleanup {
    /// Dead nodes whose resources were removed.
    pub removed: u64,
    /// Dead nodes that could not be removed (no permission, or another process is at it).
    pub failed: u64,
}

/// Creates a node named `name`, in an iceoryx2 root that is this user's alone (see
/// [`super::UnsafeRoot`]), and removes the resources of every dead node first, so that a
/// publisher or subscriber killed with SIGKILL leaves no stale port behind: otherwise a
/// restarted rt-node would find the dead publisher still registered on `elbow/torque` and be
/// refused as a second publisher. iceoryx2 0.10's default configuration does the same on node
/// creation and on service open (`cleanup-dead-nodes-on-creation`, `cleanup-dead-nodes-on-open`);
/// doing it here as well keeps the restart working under an iceoryx2 config that turns those off.
///
/// Signal handling is left to the caller (the command's control plane), so iceoryx2 installs
/// no SIGINT/SIGTERM handler of its own. iceoryx2's own log goes at level `IOX2_LOG_LEVEL` if
/// set, else Error: every failure reaches the caller as an [`IpcError`] anyway, and its
/// warnings (no config file loaded) would only be noise on a terminal.
pub fn create_node(name: &str) -> Result<(IpcNode, DeadNodeCleanup), IpcError> {
    set_log_level_from_env_or(LogLevel::Error);
    let node_name = NodeName::new(name).map_err(|_| IpcError::InvalidName {
        name: name.to_owned(),
    })?;
    // The configuration the builder uses: iceoryx2.toml of the working directory's `config/`,
    // the user's or the system's, else the built-in defaults.
    let config = Config::global_config();
    ensure_private_root(config)?;
    let node = NodeBuilder::new()
        .name(&node_name)
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<super::Ipc>()
        .map_err(|reason| match reason {
            NodeCreationFailure::UnableToGenerateUniqueNodeId => IpcError::NodeCounter {
                node: name.to_owned(),
                counter: describe_node_counter(config),
            },
            reason => IpcError::Node {
                node: name.to_owned(),
                reason,
            },
        })?;
    let cleanup = cleanup_dead_nodes(&node);
    Ok((node, cleanup))
}

/// Removes the resources of every dead iceoryx2 node (of this configuration) from every service
/// it had joined. Cheap when nothing is dead; call it from a control thread now and then, never
/// from the real-time thread (it walks the file system).
pub fn cleanup_dead_nodes(node: &IpcNode) -> DeadNodeCleanup {
    let state = node.try_cleanup_dead_nodes();
    DeadNodeCleanup {
        removed: state.cleanups,
        failed: state.failed_cleanups,
    }
}
