//! Issue 15 #5: a process that creates one of the node's services first, with settings of its
//! own, must not get a node that starts on it. With room for two publishers on `elbow/torque` a
//! second process could forge VALID samples; on `emg/raw` it could interleave frames and hold
//! the stream in WARMUP; a torque queue of one sample drops what a lagging controller needs.
//! In each case `rt-node run` must refuse to start: one line naming the service, the setting,
//! what it found and what it needs, and the process holding the service; exit code 2.

mod support;

use iceoryx2::prelude::{PortFactory as _, ZeroCopySend};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use rt_node::ipc::{open_or_create_pubsub, Ipc, ServiceSettings};
use rt_node::messages::{EmgFrame, TorqueSample};
use support::{test_node, TestEnv};

/// What a squatting test saw: the service it created (kept open while the node starts), the
/// service's name, and the node's refusal.
struct Squatted<T: core::fmt::Debug + ZeroCopySend + 'static> {
    service: PortFactory<Ipc, T, ()>,
    name: String,
    line: String,
}

/// Creates the service `service_of(env)` carrying `T` with `settings` in this test process,
/// then starts `rt-node run` on it and returns its refusal, which must name this process as
/// the one holding the service open.
fn squat_then_run<T: core::fmt::Debug + ZeroCopySend + 'static>(
    test: &str,
    service_of: fn(&TestEnv) -> &str,
    settings: ServiceSettings,
) -> Squatted<T> {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new(test);
    let node = test_node(test);
    let name = service_of(&env).to_owned();
    let service = open_or_create_pubsub::<T>(&node, &name, &settings)
        .expect("the test creates the service first");
    let line = support::refusal_line(env.spawn("run", &["run"]));
    assert!(
        line.contains(&name) && line.contains(&format!("pids [{}]", std::process::id())),
        "the service or its holder is not named: {line}"
    );
    Squatted {
        service,
        name,
        line,
    }
}

#[test]
fn a_torque_service_created_with_room_for_two_publishers_is_refused() {
    let squatted = squat_then_run::<TorqueSample>(
        "squat_torque_pubs",
        |env| &env.torque_service,
        ServiceSettings {
            max_publishers: 2,
            ..ServiceSettings::TORQUE
        },
    );
    assert_eq!(squatted.service.static_config().max_publishers(), 2);
    assert!(
        squatted.line.contains("max_publishers = 2")
            && squatted.line.contains("needs max_publishers = 1"),
        "{}",
        squatted.line
    );
    assert_eq!(
        squatted.service.dynamic_config().number_of_publishers(),
        0,
        "the refused node left a publisher on {}",
        squatted.name
    );
}

#[test]
fn an_emg_service_created_with_room_for_a_second_source_is_refused() {
    let squatted = squat_then_run::<EmgFrame>(
        "squat_emg_pubs",
        |env| &env.emg_service,
        ServiceSettings {
            max_publishers: 4,
            ..ServiceSettings::EMG
        },
    );
    assert!(
        squatted.line.contains("max_publishers = 4")
            && squatted.line.contains("needs max_publishers = 1"),
        "{}",
        squatted.line
    );
}

#[test]
fn a_torque_service_created_with_a_one_sample_queue_is_refused() {
    let squatted = squat_then_run::<TorqueSample>(
        "squat_torque_queue",
        |env| &env.torque_service,
        ServiceSettings {
            subscriber_max_buffer_size: 1,
            ..ServiceSettings::TORQUE
        },
    );
    let needed = ServiceSettings::TORQUE.subscriber_max_buffer_size;
    assert!(
        squatted.line.contains("subscriber_max_buffer_size = 1")
            && squatted
                .line
                .contains(&format!("needs subscriber_max_buffer_size = {needed}")),
        "{}",
        squatted.line
    );
}
