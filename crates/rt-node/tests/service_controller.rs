//! Issue 12, acceptance 4: the Rust controller of `examples/rust-controller`, which depends on
//! the contract crate `elbow-msgs` alone, subscribed to a real `rt-node run` fed by
//! `rt-node replay` of the shared synthetic flexion recording, receives every tick with `seq`
//! contiguous, and commands exactly `offline`'s torque on the VALID ticks and 0 on the others.

#[path = "../../../tests/common/mod.rs"]
mod common;
mod support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use rt_node::ipc::ServiceSettings;
use rt_node::messages::{status, EmgFrame, TorqueSample};
use support::{port_counts, stream_tick, test_node, TestEnv};

/// The controller's binary, which Cargo builds into the same folder as rt-node's: this test
/// uses what Cargo built and never builds anything itself.
fn controller_binary() -> PathBuf {
    let rt_node = Path::new(env!("CARGO_BIN_EXE_rt-node"));
    let controller = rt_node.with_file_name("elbow-controller");
    let release = rt_node
        .parent()
        .and_then(Path::file_name)
        .is_some_and(|profile| profile == "release");
    assert!(
        controller.is_file(),
        "{}: not built; run `cargo build{} -p elbow-controller` first \
         (`cargo test --workspace` builds it)",
        controller.display(),
        if release { " --release" } else { "" }
    );
    controller
}

/// One line of the controller's stdout.
struct Commanded {
    seq: u64,
    emg_t_ns: u64,
    status: u32,
    command_nm: f64,
}

fn read_commands(stdout: &str) -> Vec<Commanded> {
    let mut lines = stdout.lines();
    assert_eq!(
        lines.next(),
        Some("seq\tt_ns\temg_t_ns\tstatus\tflags\tcommand_nm"),
        "the controller's header"
    );
    lines
        .map(|line| {
            let fields: Vec<&str> = line.split('\t').collect();
            assert_eq!(fields.len(), 6, "{line:?}");
            Commanded {
                seq: fields[0].parse().expect("seq"),
                emg_t_ns: fields[2].parse().expect("emg_t_ns"),
                status: fields[3].parse().expect("status"),
                command_nm: fields[5].parse().expect("command_nm"),
            }
        })
        .collect()
}

#[test]
fn rust_controller_on_the_live_node_commands_offlines_torque_when_valid_and_zero_otherwise() {
    support::watchdog(120);
    let _serial = support::serial();
    let controller = controller_binary();
    let Some(input) = common::shared_file("reference/synthetic_emg/paper_flexion_emg.csv") else {
        return;
    };
    let input = input.to_str().unwrap();
    let mut env = TestEnv::new("controller");
    let node = test_node("controller");

    let mut run = env.spawn("run", &["run"]);
    let torque_service = env.torque_service.clone();
    // The time limit only bounds a hung test; the controller is stopped with SIGTERM below.
    let mut control = env.spawn_program(
        "controller",
        &controller,
        &[&torque_service, "--seconds", "90"],
    );
    // The stream's first EMG time, on which offline's ticks are laid: taken by a tap of the test.
    let mut emg = support::emg_tap(&node, &env);
    let ready = support::wait_for(Duration::from_secs(20), || {
        port_counts::<EmgFrame>(&node, &env.emg_service, &ServiceSettings::EMG).0 == 2
            && port_counts::<TorqueSample>(&node, &torque_service, &ServiceSettings::TORQUE)
                == (1, 1)
    });
    assert!(
        ready,
        "run and the controller did not come up:\n{}\n{}",
        run.stderr_text(),
        control.stderr_text()
    );

    let mut replay = env.spawn("replay", &["replay", "--input", input]);
    assert!(
        emg.poll_until(Duration::from_secs(20), |frames| !frames.is_empty()),
        "no EMG frame from the replay: {}",
        replay.stderr_text()
    );
    let t0_ns = emg.received[0].t_ns;
    drop(emg);
    assert!(
        replay.wait(Duration::from_secs(30)).success(),
        "replay: {}",
        replay.stderr_text()
    );
    // A few ticks past the end (they go EMG_STALE), then stop the controller as a user would.
    std::thread::sleep(Duration::from_millis(100));
    control.signal(libc::SIGTERM);
    assert!(
        control.wait(Duration::from_secs(10)).success(),
        "the controller failed: {}",
        control.stderr_text()
    );
    assert!(run.is_running(), "the node ended:\n{}", run.stderr_text());
    run.signal(libc::SIGTERM);
    run.wait(Duration::from_secs(10));
    let closing = control.stderr_text();
    eprintln!("{}", closing.trim());

    let offline = env.offline(input.as_ref(), "controller");
    let commands = read_commands(&control.stdout_text());
    assert!(
        commands.len() > offline.len(),
        "{} samples for {} ticks of recording: the controller missed some",
        commands.len(),
        offline.len()
    );
    for pair in commands.windows(2) {
        assert_eq!(pair[1].seq, pair[0].seq + 1, "the controller lost samples");
    }
    assert!(
        closing.contains(" 0 seq gaps (0 samples lost), 0 node restarts"),
        "the controller's own count disagrees: {closing}"
    );

    let (mut valid_equal, mut fail_safe) = (0, 0);
    for c in &commands {
        if c.status & status::VALID == 0 {
            assert_eq!(c.command_nm, 0.0, "seq {}: not VALID but commanded", c.seq);
            fail_safe += 1;
            continue;
        }
        let row = stream_tick(c.emg_t_ns, t0_ns)
            .and_then(|tick| offline.get(tick))
            .unwrap_or_else(|| panic!("seq {}: VALID without a stream tick of offline", c.seq));
        assert_eq!(
            c.status & !status::OVERRUN,
            row.status,
            "seq {}: status differs from offline",
            c.seq
        );
        assert_eq!(
            c.command_nm, row.net_torque_nm,
            "seq {}: commanded torque differs from offline",
            c.seq
        );
        valid_equal += 1;
    }
    eprintln!(
        "{} samples commanded: {valid_equal} VALID and equal to offline, {fail_safe} fail-safe 0",
        commands.len()
    );
    let offline_valid = offline
        .iter()
        .filter(|row| row.status & status::VALID != 0)
        .count();
    // Inputs late at publication on a loaded machine make a sample stale, never all of them.
    assert!(
        valid_equal > offline_valid / 2,
        "only {valid_equal} VALID samples where offline has {offline_valid}: the test checked little"
    );
}
