//! The live source of the monitor: its own iceoryx2 node, subscribed to the node's torque and
//! to the raw EMG, drained on the monitor's thread (a process of its own, never the 1 kHz
//! thread of `run`).

use std::time::Duration;

use crate::config::Services;
use crate::ipc::{create_node, InputSubscriber, IpcNode, ServiceSettings};
use crate::messages::{EmgFrame, TorqueSample};
use crate::shutdown;

use super::outputs::Outputs;

/// How often the subscribers are drained: each queue holds 256 ms (`ServiceSettings`), so a
/// millisecond's sleep leaves a wide margin for a stalled machine.
const POLL: Duration = Duration::from_millis(1);

/// The monitor's two subscribers.
pub struct LiveSubscription {
    // Kept alive for the ports' sake.
    _node: IpcNode,
    torque: InputSubscriber<TorqueSample>,
    emg: InputSubscriber<EmgFrame>,
}

impl LiveSubscription {
    /// Subscribes to `services.torque` and `services.emg` (creating them if the node and the
    /// source are not up yet: they connect when they come).
    pub fn open(services: &Services) -> anyhow::Result<Self> {
        let (node, _) = create_node("rt-node-monitor")?;
        let torque = InputSubscriber::create(&node, &services.torque, &ServiceSettings::TORQUE)?;
        let emg = InputSubscriber::create(&node, &services.emg, &ServiceSettings::EMG)?;
        Ok(Self {
            _node: node,
            torque,
            emg,
        })
    }

    /// Hands every frame and sample to `outputs` as it arrives, EMG first in each pass so that
    /// the envelopes shown with a sample are as new as the sample, until SIGINT/SIGTERM.
    pub fn run(&self, outputs: &mut Outputs) {
        while !shutdown::requested() {
            self.emg.receive_each(|frame| outputs.emg(frame));
            self.torque.receive_each(|sample| outputs.torque(sample));
            std::thread::sleep(POLL);
        }
    }
}
