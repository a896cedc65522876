//! iceoryx2's node counter: the one shared-memory segment every node of an instance opens first
//! (`/dev/shm/<prefix>…<global_mgmt_suffix>`, mode 0666 by iceoryx2's design, and kept when the
//! last process ends). When it cannot be opened iceoryx2 says only
//! `UnableToGenerateUniqueNodeId`; this names the file and what is wrong with it.

use std::fs;
use std::os::unix::fs::{MetadataExt, PermissionsExt};

use iceoryx2::config::Config;

/// Where POSIX shared memory lives on Linux.
const SHM_DIR: &str = "/dev/shm";

/// Owner write without owner read is how iceoryx2 marks a segment still being created; left so
/// (by a process killed while creating it, or by someone on purpose), it is never usable.
const OWNER_READ: u32 = 0o400;

/// The node counter's files of `config`'s instance, each with its owner, mode and size, and
/// what to do: a human-readable clause for a one-line error.
pub fn describe_node_counter(config: &Config) -> String {
    let prefix = config.global.prefix.to_string();
    let suffix = config.global.node.global_mgmt_suffix.to_string();
    let mut files = Vec::new();
    if let Ok(entries) = fs::read_dir(SHM_DIR) {
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if !(name.starts_with(&prefix) && name.ends_with(&suffix)) {
                continue;
            }
            let path = entry.path();
            files.push(match entry.metadata() {
                Ok(meta) => {
                    let mode = meta.permissions().mode() & 0o7777;
                    let state = if mode & OWNER_READ == 0 {
                        ", marked as still being created"
                    } else {
                        ""
                    };
                    format!(
                        "{} (owner uid {}, mode {mode:04o}, {} bytes{state})",
                        path.display(),
                        meta.uid(),
                        meta.len()
                    )
                }
                Err(e) => format!("{} ({e})", path.display()),
            });
        }
    }
    if files.is_empty() {
        format!(
            "iceoryx2 could not create its node counter {SHM_DIR}/{prefix}*{suffix} (is {SHM_DIR} \
             writable?)"
        )
    } else {
        format!(
            "iceoryx2's node counter {} cannot be used; if no iceoryx2 process of this instance is \
             running, remove it (it is created again), and if another user made it, see SECURITY.md",
            files.join(", ")
        )
    }
}
