//! The demo chain with a monitor attached, for the `monitor_*` tests: `run`, `monitor` and
//! `replay --loop` of the bundled recording as real processes on the test's own services, and a
//! torque tap of the test's own to compare with what the monitor sent.

use std::path::{Path, PathBuf};
use std::time::Duration;

use rt_node::ipc::{IpcNode, ServiceSettings};
use rt_node::messages::TorqueSample;

use super::{port_counts, test_node, torque_tap, wait_for, Proc, Tap, TestEnv};

/// The recording `rt-node demo` replays, as it is in the repository.
pub fn demo_recording() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/demo_flexion.csv")
}

/// The chain's processes (killed when dropped) and the test's tap.
pub struct MonitorChain {
    pub env: TestEnv,
    pub node: IpcNode,
    pub run: Proc,
    pub monitor: Proc,
    pub replay: Option<Proc>,
    pub tap: Tap<TorqueSample>,
}

impl MonitorChain {
    /// Starts `run` and `monitor <monitor_args>`, waits until both are subscribed to the
    /// torque, then starts the looping replay.
    pub fn start(name: &str, monitor_args: &[&str]) -> Self {
        let mut env = TestEnv::new(name);
        let node = test_node(name);
        let tap = torque_tap(&node, &env);
        let run = env.spawn("run", &["run"]);
        let mut args = vec!["monitor"];
        args.extend_from_slice(monitor_args);
        let monitor = env.spawn("monitor", &args);
        let ready = wait_for(Duration::from_secs(20), || {
            port_counts::<TorqueSample>(&node, &env.torque_service, &ServiceSettings::TORQUE)
                == (2, 1)
        });
        assert!(
            ready,
            "run and monitor did not both come up:\n{}\n{}",
            run.stderr_text(),
            monitor.stderr_text()
        );
        let mut chain = Self {
            env,
            node,
            run,
            monitor,
            replay: None,
            tap,
        };
        chain.start_replay();
        chain
    }

    pub fn start_replay(&mut self) {
        let recording = demo_recording();
        let replay = self.env.spawn(
            "replay",
            &["replay", "--loop", "--input", recording.to_str().unwrap()],
        );
        self.replay = Some(replay);
    }

    /// The address the monitor printed after `prefix` on its stdout (`"page http://"`, say),
    /// waiting up to 20 s for the line.
    pub fn printed_address(&self, prefix: &str) -> String {
        let mut found = None;
        wait_for(Duration::from_secs(20), || {
            found = self.monitor.stdout_text().lines().find_map(|line| {
                line.strip_prefix("monitor: ")
                    .and_then(|rest| rest.strip_prefix(prefix))
                    .map(|rest| rest.trim_end_matches('/').to_owned())
            });
            found.is_some()
        });
        found.unwrap_or_else(|| {
            panic!(
                "the monitor printed no {prefix:?} line:\n{}\n{}",
                self.monitor.stdout_text(),
                self.monitor.stderr_text()
            )
        })
    }

    /// The tap's sample with sequence number `seq`, if it received one (the node runs once
    /// per chain, so `seq` only grows).
    pub fn tapped(&self, seq: u64) -> Option<&TorqueSample> {
        let received = &self.tap.received;
        received
            .binary_search_by_key(&seq, |s| s.seq)
            .ok()
            .map(|k| &received[k])
    }
}
