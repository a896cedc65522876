//! In-process iceoryx2 ports of the tests: subscribers that keep what they receive, the port
//! counts of a service, and waiting for a condition.

use std::time::{Duration, Instant};

use iceoryx2::prelude::PortFactory as _;
use rt_node::ipc::{create_node, open_or_create_pubsub, InputSubscriber, IpcNode, ServiceSettings};
use rt_node::messages::{EmgFrame, TorqueSample};

use super::TestEnv;

/// A subscriber in the test process that keeps everything it receives.
pub struct Tap<T: core::fmt::Debug + Copy + iceoryx2::prelude::ZeroCopySend + 'static> {
    pub subscriber: InputSubscriber<T>,
    pub received: Vec<T>,
}

impl<T: core::fmt::Debug + Copy + iceoryx2::prelude::ZeroCopySend + 'static> Tap<T> {
    pub fn new(node: &IpcNode, service: &str, settings: &ServiceSettings) -> Self {
        Self {
            subscriber: InputSubscriber::create(node, service, settings).expect("subscriber"),
            received: Vec::new(),
        }
    }

    /// Takes what is waiting; returns how many.
    pub fn poll(&mut self) -> usize {
        let before = self.received.len();
        let received = &mut self.received;
        self.subscriber.receive_each(|s| received.push(*s));
        self.received.len() - before
    }

    /// Polls every millisecond until `done(received so far)` or `timeout`; returns whether done.
    pub fn poll_until(&mut self, timeout: Duration, mut done: impl FnMut(&[T]) -> bool) -> bool {
        let deadline = Instant::now() + timeout;
        loop {
            self.poll();
            if done(&self.received) {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Polls for `duration`.
    pub fn poll_for(&mut self, duration: Duration) {
        self.poll_until(duration, |_| false);
    }
}

/// The test process's own iceoryx2 node.
pub fn test_node(name: &str) -> IpcNode {
    create_node(&format!("rt-node-svc-test-{name}"))
        .expect("node")
        .0
}

pub fn torque_tap(node: &IpcNode, env: &TestEnv) -> Tap<TorqueSample> {
    Tap::new(node, &env.torque_service, &ServiceSettings::TORQUE)
}

pub fn emg_tap(node: &IpcNode, env: &TestEnv) -> Tap<EmgFrame> {
    Tap::new(node, &env.emg_service, &ServiceSettings::EMG)
}

/// Subscribers and publishers now registered on a service carrying `T`.
pub fn port_counts<T: core::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static>(
    node: &IpcNode,
    service: &str,
    settings: &ServiceSettings,
) -> (usize, usize) {
    let factory = open_or_create_pubsub::<T>(node, service, settings).expect("service");
    let dynamic = factory.dynamic_config();
    (
        dynamic.number_of_subscribers(),
        dynamic.number_of_publishers(),
    )
}

/// Polls `condition` every 5 ms until it holds or `timeout` passes.
pub fn wait_for(timeout: Duration, mut condition: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if condition() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    condition()
}
