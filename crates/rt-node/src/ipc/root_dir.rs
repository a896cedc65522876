//! The iceoryx2 root directory must be this user's own before any node is created in it.
//!
//! Every service of an iceoryx2 instance is a set of files under one root (`global.root-path`,
//! `/tmp/iceoryx2/` unless an `iceoryx2.toml` says otherwise). Whoever can write to that root,
//! or to a directory above it, can delete or replace those files: make a service vanish under
//! the node, or put one of their own in its place. A root that another local user created
//! first, open to all, is exactly that (issue 15 #8). So the node creates the root itself if it
//! is missing, then refuses to start in one that it does not own or that others can write to.

use std::fs;
use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};

use iceoryx2::config::Config;

/// The mode iceoryx2 itself gives the directories it creates (without its `dev_permissions`
/// feature): the owner's alone, readable by the group.
const CREATE_MODE: u32 = 0o750;

/// Write permission for the group or for others.
const GROUP_OR_OTHER_WRITE: u32 = 0o022;

/// Why the iceoryx2 root is not safe to use; each says what to do about it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum UnsafeRoot {
    #[error(
        "the iceoryx2 root {path} {problem}: another local user could delete or replace \
         rt-node's service files; fix it (chmod 0750, chown to this user), or remove it so that \
         rt-node creates it, or set global.root-path in config/iceoryx2.toml to a directory of \
         this user's own (see SECURITY.md)"
    )]
    Root { path: PathBuf, problem: String },
    #[error(
        "the iceoryx2 root {root} lies in {path}, which {problem}: another local user could \
         move the root away and put their own in its place; make {path} writable only by its \
         owner (or sticky, as /tmp is), or set global.root-path in config/iceoryx2.toml to a \
         directory of this user's own (see SECURITY.md)"
    )]
    Ancestor {
        root: PathBuf,
        path: PathBuf,
        problem: String,
    },
    #[error("cannot create or inspect the iceoryx2 root {path}: {reason}")]
    Io { path: PathBuf, reason: String },
}

/// Creates the root of `config` if it is missing and checks it, the service and node
/// directories inside it, and every directory above it.
pub fn ensure_private_root(config: &Config) -> Result<(), UnsafeRoot> {
    // Without its trailing slash, so that a symbolic link is seen as one, not followed.
    let root: PathBuf = Path::new(&config.global.root_path().to_string())
        .components()
        .collect();
    let io = |path: &Path| {
        let path = path.to_owned();
        move |e: std::io::Error| UnsafeRoot::Io {
            path,
            reason: e.to_string(),
        }
    };
    fs::DirBuilder::new()
        .recursive(true)
        .mode(CREATE_MODE)
        .create(&root)
        .map_err(io(&root))?;
    // SAFETY: geteuid(2) has no preconditions and cannot fail.
    let user = unsafe { libc::geteuid() };
    let inside = [config.global.service_dir(), config.global.node_dir()];
    for dir in std::iter::once(root.clone()).chain(inside.iter().map(|d| d.to_string().into())) {
        let meta = match fs::symlink_metadata(&dir) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound && dir != root => continue,
            meta => meta.map_err(io(&dir))?,
        };
        if let Some(problem) = own_problem(&meta, user) {
            return Err(UnsafeRoot::Root { path: dir, problem });
        }
    }
    for ancestor in root.ancestors().skip(1) {
        let meta = fs::metadata(ancestor).map_err(io(ancestor))?;
        if let Some(problem) = ancestor_problem(&meta, user) {
            return Err(UnsafeRoot::Ancestor {
                root: root.clone(),
                path: ancestor.to_owned(),
                problem,
            });
        }
    }
    Ok(())
}

/// What is wrong with a directory that must be this user's alone (`None`: nothing).
fn own_problem(meta: &fs::Metadata, user: u32) -> Option<String> {
    let mode = meta.permissions().mode() & 0o7777;
    if meta.file_type().is_symlink() {
        Some("is a symbolic link".to_owned())
    } else if !meta.is_dir() {
        Some("is not a directory".to_owned())
    } else if meta.uid() != user {
        Some(format!(
            "is owned by uid {}, not by this user (uid {user})",
            meta.uid()
        ))
    } else if mode & GROUP_OR_OTHER_WRITE != 0 {
        Some(format!("is writable by group or others (mode {mode:04o})"))
    } else {
        None
    }
}

/// What is wrong with a directory above the root (`None`: nothing). It may belong to root as
/// well as to this user, and others may write to it if it is sticky (then only an entry's owner
/// can remove or rename it, and the root is this user's: checked above).
fn ancestor_problem(meta: &fs::Metadata, user: u32) -> Option<String> {
    let mode = meta.permissions().mode() & 0o7777;
    const STICKY: u32 = 0o1000;
    if meta.uid() != user && meta.uid() != 0 {
        Some(format!(
            "is owned by uid {}, neither this user (uid {user}) nor root",
            meta.uid()
        ))
    } else if mode & GROUP_OR_OTHER_WRITE != 0 && mode & STICKY == 0 {
        Some(format!(
            "is writable by group or others (mode {mode:04o}) and not sticky"
        ))
    } else {
        None
    }
}
