//! Issue 15 #5: a process that creates one of the node's services first, with settings of its
//! own, must not get a node that starts on it. With room for two publishers on `elbow/torque` a
//! second process could forge VALID samples; on `emg/raw` it could interleave frames and hold
//! the stream in WARMUP; a torque queue of one sample drops what a lagging controller needs.
//! In each case `rt-node run` must refuse to start: one line naming the service, the setting,
//! what it found and what it needs, exit code 2.

mod support;

use std::time::Duration;

use iceoryx2::prelude::PortFactory as _;
use rt_node::ipc::{open_or_create_pubsub, ServiceSettings};
use rt_node::messages::{EmgFrame, TorqueSample};
use support::{test_node, TestEnv};

/// Generous: the node refuses during its set-up, before its first tick; the bound only keeps a
/// node that (wrongly) started from hanging the test.
const REFUSAL_WAIT: Duration = Duration::from_secs(30);

/// Starts `rt-node run` on services the test created first and returns its stderr, asserting
/// that it ended by itself with exit code 2 and printed exactly one line, which names this test
/// process as the one holding the service open.
fn run_is_refused(env: &mut TestEnv) -> String {
    let mut run = env.spawn("run", &["run"]);
    let status = run.wait(REFUSAL_WAIT);
    let stderr = run.stderr_text();
    assert_eq!(
        status.code(),
        Some(2),
        "exit status {status}; stderr:\n{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "not one line:\n{stderr}");
    assert!(
        stderr.contains(&format!("pids [{}]", std::process::id())),
        "the holder is not named: {stderr}"
    );
    eprintln!("refused: {stderr}");
    stderr
}

#[test]
fn a_torque_service_created_with_room_for_two_publishers_is_refused() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("squat_torque_pubs");
    let node = test_node("squat_torque_pubs");
    let roomy = ServiceSettings {
        max_publishers: 2,
        ..ServiceSettings::TORQUE
    };
    let squatted = open_or_create_pubsub::<TorqueSample>(&node, &env.torque_service, &roomy)
        .expect("the test creates the service first");
    assert_eq!(squatted.static_config().max_publishers(), 2);
    let line = run_is_refused(&mut env);
    assert!(
        line.contains(&env.torque_service)
            && line.contains("max_publishers = 2")
            && line.contains("needs max_publishers = 1"),
        "{line}"
    );
    assert_eq!(
        squatted.dynamic_config().number_of_publishers(),
        0,
        "the refused node left a publisher behind"
    );
}

#[test]
fn an_emg_service_created_with_room_for_a_second_source_is_refused() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("squat_emg_pubs");
    let node = test_node("squat_emg_pubs");
    let roomy = ServiceSettings {
        max_publishers: 4,
        ..ServiceSettings::EMG
    };
    let _squatted = open_or_create_pubsub::<EmgFrame>(&node, &env.emg_service, &roomy)
        .expect("the test creates the service first");
    let line = run_is_refused(&mut env);
    assert!(
        line.contains(&env.emg_service)
            && line.contains("max_publishers = 4")
            && line.contains("needs max_publishers = 1"),
        "{line}"
    );
}

#[test]
fn a_torque_service_created_with_a_one_sample_queue_is_refused() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("squat_torque_queue");
    let node = test_node("squat_torque_queue");
    let shallow = ServiceSettings {
        subscriber_max_buffer_size: 1,
        ..ServiceSettings::TORQUE
    };
    let _squatted = open_or_create_pubsub::<TorqueSample>(&node, &env.torque_service, &shallow)
        .expect("the test creates the service first");
    let line = run_is_refused(&mut env);
    assert!(
        line.contains(&env.torque_service)
            && line.contains("subscriber_max_buffer_size = 1")
            && line.contains(&format!(
                "needs subscriber_max_buffer_size = {}",
                ServiceSettings::TORQUE.subscriber_max_buffer_size
            )),
        "{line}"
    );
}
