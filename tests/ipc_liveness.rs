//! Faults the node must survive: a second publisher, a node restarted, a publisher or a
//! subscriber killed with SIGKILL. Killed processes are real child processes: this test binary
//! re-runs itself with one of the `child_*` entry points below selected by an environment
//! variable. Every wait is guarded by a watchdog, so a regression fails instead of hanging.

mod ipc_support;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::prelude::PortFactory as _;
use rt_node::child::OwnedChild;
use rt_node::ipc::{
    cleanup_dead_nodes, create_node, open_or_create_pubsub, InputSubscriber, IpcError, IpcNode,
    ServiceSettings,
};
use rt_node::messages::TorqueSample;
use rt_node::rt::{spawn_rt_loop, RtLoopConfig, RtLoopError};

/// Longest any wait below may take before the test fails (the machine may be very loaded).
const WATCHDOG: Duration = Duration::from_secs(60);

const CHILD_NODE_ENV: &str = "RT_NODE_TEST_CHILD_NODE_SERVICES";
const CHILD_SUBSCRIBER_ENV: &str = "RT_NODE_TEST_CHILD_SUBSCRIBER_SERVICE";

/// Polls `condition` every millisecond until it holds; panics with `what` after [`WATCHDOG`].
fn wait_until(what: &str, mut condition: impl FnMut() -> bool) {
    let start = Instant::now();
    while !condition() {
        assert!(
            start.elapsed() < WATCHDOG,
            "watchdog: {what} did not happen"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn torque_subscriber(node: &IpcNode, config: &RtLoopConfig) -> InputSubscriber<TorqueSample> {
    InputSubscriber::create(node, &config.torque_service, &ServiceSettings::TORQUE).unwrap()
}

/// Receives until a sample with `seq >= until_seq` arrives; returns every seq seen.
fn receive_until(sub: &InputSubscriber<TorqueSample>, until_seq: u64) -> Vec<u64> {
    let mut seqs = Vec::new();
    wait_until("torque samples arriving", || {
        sub.receive_each(|s| seqs.push(s.seq));
        seqs.last().is_some_and(|last| *last >= until_seq)
    });
    seqs
}

/// Runs one `child_*` entry point of this test binary; killed and reaped if the test fails.
fn spawn_child(entry: &str, env: (&str, String)) -> OwnedChild {
    OwnedChild::spawn(
        Command::new(std::env::current_exe().unwrap())
            .args([
                "--ignored",
                "--exact",
                entry,
                "--nocapture",
                "--test-threads=1",
            ])
            .env(env.0, env.1)
            .stdout(Stdio::null())
            .stderr(Stdio::inherit()),
    )
    .unwrap()
}

#[test]
fn a_second_publisher_on_the_torque_service_is_refused_clearly() {
    let config = ipc_support::loop_config("second_publisher");
    let first = spawn_rt_loop(config.clone(), ipc_support::SeqTorque).unwrap();
    let second = spawn_rt_loop(config.clone(), ipc_support::SeqTorque);
    match second {
        Err(RtLoopError::Ipc(err @ IpcError::AlreadyPublished { .. })) => assert_eq!(
            err.to_string(),
            format!(
                "another rt-node is already publishing on {}",
                config.torque_service
            )
        ),
        Err(other) => panic!("refused for the wrong reason: {other}"),
        Ok(_) => panic!("a second publisher was accepted"),
    }
    let stats = first.stats().clone();
    let ticks = stats.snapshot().ticks;
    wait_until("the first node ticking on", || {
        stats.snapshot().ticks > ticks + 10
    });
    first.stop().unwrap();
}

#[test]
fn a_service_created_with_room_for_more_publishers_is_refused_before_the_node_publishes() {
    // A tool (or a Python script using open_or_create) created the service first, admitting
    // four publishers: a second process could publish beside the node, so the node must not
    // start on it at all (issue 15 #5).
    let config = ipc_support::loop_config("second_publisher_roomy");
    let (node, _) = create_node("rt-node-test-creator").unwrap();
    let roomy = ServiceSettings {
        max_publishers: 4,
        ..ServiceSettings::TORQUE
    };
    let service =
        open_or_create_pubsub::<TorqueSample>(&node, &config.torque_service, &roomy).unwrap();
    let refused = spawn_rt_loop(config.clone(), ipc_support::SeqTorque);
    match refused {
        Err(RtLoopError::Ipc(IpcError::Settings { mismatch, .. })) => {
            assert_eq!(
                (
                    mismatch.setting,
                    mismatch.found.as_str(),
                    mismatch.needed.as_str()
                ),
                ("max_publishers", "4", "1")
            )
        }
        other => panic!("the roomy service was not refused: {:?}", other.err()),
    }
    assert_eq!(service.dynamic_config().number_of_publishers(), 0);
}

#[test]
fn a_restarted_node_is_picked_up_by_an_existing_subscriber_from_seq_0() {
    let config = ipc_support::loop_config("restart");
    let (node, _) = create_node("rt-node-test-reader").unwrap();
    let sub = torque_subscriber(&node, &config);
    let first = spawn_rt_loop(config.clone(), ipc_support::SeqTorque).unwrap();
    let mut seen = receive_until(&sub, 20);
    first.stop().unwrap();
    sub.receive_each(|s| seen.push(s.seq)); // what the first run left queued
    assert!(
        seen.windows(2).all(|w| w[1] == w[0] + 1),
        "first run not contiguous"
    );

    let second = spawn_rt_loop(config.clone(), ipc_support::SeqTorque).unwrap();
    let mut seen = Vec::new();
    wait_until("the restarted node's samples", || {
        sub.receive_each(|s| seen.push((s.seq, s.torque_nm)));
        seen.last().is_some_and(|(seq, _)| *seq >= 20)
    });
    second.stop().unwrap();
    // The restarted run begins at seq 0 and is contiguous from there.
    let seqs: Vec<u64> = seen.iter().map(|(seq, _)| *seq).collect();
    assert_eq!(seqs, (0..seqs.len() as u64).collect::<Vec<_>>());
    assert_eq!(seen[5].1, ipc_support::seq_torque_nm(5));
}

#[test]
fn a_publisher_killed_with_sigkill_is_cleaned_up_and_a_new_node_takes_over() {
    let config = ipc_support::loop_config("killed_publisher");
    let (node, _) = create_node("rt-node-test-reader").unwrap();
    let sub = torque_subscriber(&node, &config);
    let services = format!(
        "{};{};{}",
        config.emg_service, config.joint_state_service, config.torque_service
    );
    let mut child = spawn_child("child_node_process", (CHILD_NODE_ENV, services));
    receive_until(&sub, 20);
    child.kill().unwrap(); // SIGKILL: no destructor runs, the node's resources stay behind
    sub.receive_each(|_| {}); // what the killed node left queued

    // Without a dead-node cleanup the killed publisher would still be registered on a service
    // admitting one publisher, and this would fail with AlreadyPublished. Which call removes
    // the dead node is not asserted: `create_node` does, and so do iceoryx2 0.10's defaults on
    // node creation and service open, in this process or a test running in parallel.
    let successor = spawn_rt_loop(config.clone(), ipc_support::SeqTorque).unwrap();
    let service = open_or_create_pubsub::<TorqueSample>(
        &node,
        &config.torque_service,
        &ServiceSettings::TORQUE,
    )
    .unwrap();
    assert_eq!(
        service.dynamic_config().number_of_publishers(),
        1,
        "the dead publisher is still registered"
    );
    let mut seen = Vec::new();
    wait_until("the new node's samples", || {
        sub.receive_each(|s| seen.push(s.seq));
        seen.last().is_some_and(|last| *last >= 10)
    });
    successor.stop().unwrap();
    assert_eq!(
        seen,
        (0..seen.len() as u64).collect::<Vec<_>>(),
        "the new node starts at seq 0"
    );
}

#[test]
fn a_subscriber_killed_with_sigkill_leaves_the_publisher_running_and_is_removed() {
    let config = ipc_support::loop_config("killed_subscriber");
    let publisher = spawn_rt_loop(config.clone(), ipc_support::SeqTorque).unwrap();
    let (node, _) = create_node("rt-node-test-observer").unwrap();
    let service = open_or_create_pubsub::<TorqueSample>(
        &node,
        &config.torque_service,
        &ServiceSettings::TORQUE,
    )
    .unwrap();
    let subscribers = || service.dynamic_config().number_of_subscribers();
    assert_eq!(subscribers(), 0);
    let mut child = spawn_child(
        "child_subscriber_process",
        (CHILD_SUBSCRIBER_ENV, config.torque_service.clone()),
    );
    wait_until("the child subscribing", || subscribers() == 1);
    child.kill().unwrap();

    // The publisher goes on: ticks keep coming, none fails to publish.
    let stats = publisher.stats().clone();
    let ticks_at_kill = stats.snapshot().ticks;
    wait_until("ticks after the kill", || {
        stats.snapshot().ticks > ticks_at_kill + 200
    });
    assert_eq!(stats.snapshot().publish_errors, 0);

    // The dead subscriber's port is removed from the service.
    // (Another test's node creation may have removed it first; either way it must be gone.)
    let _ = cleanup_dead_nodes(&node);
    assert_eq!(subscribers(), 0, "the dead subscriber is still registered");

    // And a new subscriber is served as before.
    let sub = torque_subscriber(&node, &config);
    let seqs = receive_until(&sub, ticks_at_kill + 300);
    assert!(seqs.windows(2).all(|w| w[1] == w[0] + 1));
    assert_eq!(stats.snapshot().publish_errors, 0);
    publisher.stop().unwrap();
}

/// Child-process entry point (not a test of its own: it only acts when the parent test sets
/// its environment variable): runs a node on the given services until killed.
#[test]
#[ignore = "child process of a_publisher_killed_with_sigkill_is_cleaned_up_and_a_new_node_takes_over"]
fn child_node_process() {
    let Ok(services) = std::env::var(CHILD_NODE_ENV) else {
        return;
    };
    let names: Vec<&str> = services.split(';').collect();
    let config = RtLoopConfig {
        emg_service: names[0].to_owned(),
        joint_state_service: names[1].to_owned(),
        torque_service: names[2].to_owned(),
        ..ipc_support::loop_config("child_node")
    };
    let _running = spawn_rt_loop(config, ipc_support::SeqTorque).unwrap();
    loop {
        std::thread::sleep(Duration::from_secs(1));
    }
}

/// Child-process entry point: subscribes to the given torque service and drains it until killed.
#[test]
#[ignore = "child process of a_subscriber_killed_with_sigkill_leaves_the_publisher_running_and_is_removed"]
fn child_subscriber_process() {
    let Ok(service) = std::env::var(CHILD_SUBSCRIBER_ENV) else {
        return;
    };
    let (node, _) = create_node("rt-node-test-child-subscriber").unwrap();
    let sub =
        InputSubscriber::<TorqueSample>::create(&node, &service, &ServiceSettings::TORQUE).unwrap();
    loop {
        sub.receive_each(|_| {});
        std::thread::sleep(Duration::from_millis(5));
    }
}
