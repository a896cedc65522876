//! Issue 15 #8: the iceoryx2 root directory (`/tmp/iceoryx2` by default) must be the node's
//! own. If another local user created it first, writable by all or owned by them, that user can
//! delete or replace the node's service files; `rt-node run` must refuse it with one line
//! saying what is wrong and how to fix it, exit code 2, and start in a private one. A damaged
//! iceoryx2 node counter (the `global_mgmt` segment in /dev/shm) must give a clear line too,
//! not iceoryx2's bare `UnableToGenerateUniqueNodeId`.
//!
//! Each test gives iceoryx2 a root and a file prefix of its own through `config/iceoryx2.toml`
//! in the node's working directory (the first place iceoryx2 0.10 looks for its configuration),
//! so it touches neither /tmp/iceoryx2 nor another test's shared-memory names.

mod support;

use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use support::{Proc, TestEnv};

/// Generous bound on the node's start: only there to keep a node that does the wrong thing
/// from hanging the test; nothing here measures time.
const SETUP_WAIT: Duration = Duration::from_secs(30);

/// An iceoryx2 instance of one test: `<cwd>/config/iceoryx2.toml` roots iceoryx2 at `root` and
/// names its shared-memory files `<prefix>…`.
struct PrivateIceoryx2 {
    cwd: PathBuf,
    root: PathBuf,
    prefix: String,
}

impl PrivateIceoryx2 {
    fn new(env: &TestEnv, root: PathBuf) -> Self {
        let cwd = env.path("cwd");
        fs::create_dir_all(cwd.join("config")).unwrap();
        let prefix = format!("t{}_{}_", std::process::id(), env.name);
        fs::write(
            cwd.join("config/iceoryx2.toml"),
            format!(
                "[global]\nroot-path = \"{}/\"\nprefix = \"{prefix}\"\n",
                root.display()
            ),
        )
        .unwrap();
        Self { cwd, root, prefix }
    }

    /// Its files in /dev/shm whose names end in `suffix`.
    fn shm_files(&self, suffix: &str) -> Vec<PathBuf> {
        fs::read_dir("/dev/shm")
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| {
                let name = p.file_name().unwrap().to_string_lossy();
                name.starts_with(&self.prefix) && name.ends_with(suffix)
            })
            .collect()
    }
}

impl Drop for PrivateIceoryx2 {
    fn drop(&mut self) {
        // The node counter outlives every process by design; leave no file of this test behind.
        for file in self.shm_files("") {
            let _ = fs::remove_file(file);
        }
    }
}

fn make_dir(path: &Path, mode: u32) {
    fs::create_dir_all(path).unwrap();
    fs::set_permissions(path, fs::Permissions::from_mode(mode)).unwrap();
}

/// Starts `rt-node run` in the private instance and returns its refusal.
fn run_is_refused(env: &mut TestEnv, iox: &PrivateIceoryx2) -> String {
    support::refusal_line(env.spawn_in("run", &iox.cwd, &["run"]))
}

/// Starts `rt-node run` in the private instance and waits until it says it publishes.
fn run_starts(env: &mut TestEnv, iox: &PrivateIceoryx2) -> Proc {
    let mut run = env.spawn_in("run", &iox.cwd, &["run"]);
    let start = Instant::now();
    while !run.stderr_text().contains("publishing") {
        assert!(
            run.is_running(),
            "run ended instead of starting:\n{}",
            run.stderr_text()
        );
        assert!(start.elapsed() < SETUP_WAIT, "run never started publishing");
        std::thread::sleep(Duration::from_millis(20));
    }
    run
}

/// SIGTERM, and the clean exit `run` owes it.
fn stop(mut run: Proc) {
    run.signal(libc::SIGTERM);
    let status = run.wait(SETUP_WAIT);
    assert!(status.success(), "{status}: {}", run.stderr_text());
}

#[test]
fn a_root_writable_by_everyone_is_refused_and_nothing_is_created_in_it() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("root_0777");
    let iox = PrivateIceoryx2::new(&env, env.path("iox2-root"));
    make_dir(&iox.root, 0o777);
    let line = run_is_refused(&mut env, &iox);
    assert!(
        line.contains(&iox.root.display().to_string())
            && line.contains("writable by group or others (mode 0777)")
            && line.contains("chmod"),
        "{line}"
    );
    assert_eq!(
        fs::read_dir(&iox.root).unwrap().count(),
        0,
        "iceoryx2 files were created in the refused root"
    );
}

#[test]
fn a_private_root_is_used() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("root_0700");
    let iox = PrivateIceoryx2::new(&env, env.path("iox2-root"));
    make_dir(&iox.root, 0o700);
    let run = run_starts(&mut env, &iox);
    let services = fs::read_dir(iox.root.join("services"))
        .expect("the node's services live in the configured root")
        .count();
    assert!(services > 0, "no service file in the configured root");
    stop(run);
}

#[test]
fn a_root_inside_a_directory_writable_by_everyone_is_refused() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("root_parent_0777");
    let open = env.path("open");
    // Not sticky: anyone may rename or replace what is in it, the root included.
    make_dir(&open, 0o777);
    let iox = PrivateIceoryx2::new(&env, open.join("iox2-root"));
    make_dir(&iox.root, 0o700);
    let line = run_is_refused(&mut env, &iox);
    assert!(
        line.contains(&open.display().to_string())
            && line.contains("writable by group or others (mode 0777)"),
        "{line}"
    );
}

#[test]
fn a_root_owned_by_another_user_is_refused() {
    support::watchdog(120);
    // SAFETY: geteuid(2) has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("SKIPPED: only root can make a directory another user owns");
        return;
    }
    let _serial = support::serial();
    let mut env = TestEnv::new("root_foreign");
    let iox = PrivateIceoryx2::new(&env, env.path("iox2-root"));
    make_dir(&iox.root, 0o700);
    const NOBODY: u32 = 65534;
    std::os::unix::fs::chown(&iox.root, Some(NOBODY), Some(NOBODY)).unwrap();
    let line = run_is_refused(&mut env, &iox);
    assert!(
        line.contains(&iox.root.display().to_string())
            && line.contains("owned by uid 65534, not by this user (uid 0)"),
        "{line}"
    );
}

#[test]
fn a_damaged_node_counter_gets_a_line_that_names_it() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("node_counter");
    let iox = PrivateIceoryx2::new(&env, env.path("iox2-root"));
    make_dir(&iox.root, 0o700);
    // A first run creates the counter, which outlives it by design.
    stop(run_starts(&mut env, &iox));
    let counters = iox.shm_files(".global_mgmt");
    assert_eq!(counters.len(), 1, "{counters:?}");
    // Owner-write only is how iceoryx2 marks a segment still being created: one left so (by a
    // process killed while creating it, or by another user on purpose) is never usable.
    fs::set_permissions(&counters[0], fs::Permissions::from_mode(0o200)).unwrap();
    let line = run_is_refused(&mut env, &iox);
    assert!(
        line.contains(&counters[0].display().to_string())
            && line.contains("mode 0200")
            && line.contains("remove it"),
        "{line}"
    );
}

/// Issue 15 #22: SECURITY.md states the modes of the node's iceoryx2 files: its services'
/// shared-memory segments 0600, the node counter 0666 (iceoryx2's design, documented there with
/// what a deployment should do). Measured on a running node, so that the document cannot
/// drift from what iceoryx2 does.
#[test]
fn the_file_modes_security_md_states_are_those_of_a_running_node() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("file_modes");
    let iox = PrivateIceoryx2::new(&env, env.path("iox2-root"));
    make_dir(&iox.root, 0o700);
    let run = run_starts(&mut env, &iox);
    let mode = |path: &Path| fs::metadata(path).unwrap().permissions().mode() & 0o777;
    let counters = iox.shm_files(".global_mgmt");
    assert_eq!(counters.len(), 1, "{counters:?}");
    assert_eq!(mode(&counters[0]), 0o666, "{}", counters[0].display());
    let segments: Vec<PathBuf> = iox
        .shm_files("")
        .into_iter()
        .filter(|p| !p.to_string_lossy().ends_with(".global_mgmt"))
        .collect();
    assert!(!segments.is_empty(), "the node's services have segments");
    for segment in &segments {
        assert_eq!(mode(segment), 0o600, "{}", segment.display());
    }
    stop(run);
    let security = include_str!("../../../SECURITY.md");
    assert!(
        security.contains("`/dev/shm` 0600") && security.contains("node counter segment is 0666"),
        "SECURITY.md states both modes"
    );
}
