//! Helpers shared by the `tests/ipc_*.rs` integration tests.
#![allow(dead_code)] // each test binary uses its own subset

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use rt_node::ipc::{create_node, PublisherRole, SourcePublishers};
use rt_node::messages::{EmgFrame, JointState};
use rt_node::rt::{RtLoopConfig, RtSetup};

/// A service name no other test (or test run) shares: `test/<pid>/<test>/<service>`.
pub fn unique_service(test: &str, service: &str) -> String {
    format!("rt-node-test/{}/{test}/{service}", std::process::id())
}

/// A loop configuration on this test's own services, 1 kHz, no real-time measures (tests
/// share the machine; SCHED_FIFO would starve the other tests) unless
/// `RT_NODE_TEST_FIFO_PRIORITY=N` asks for SCHED_FIFO priority N, to measure the rate a
/// real-time thread achieves on a loaded machine.
pub fn loop_config(test: &str) -> RtLoopConfig {
    let fifo_priority = std::env::var("RT_NODE_TEST_FIFO_PRIORITY")
        .ok()
        .and_then(|v| v.parse().ok());
    RtLoopConfig {
        node_name: format!("rt-node-test-{test}"),
        emg_service: unique_service(test, "emg/raw"),
        joint_state_service: unique_service(test, "elbow/joint_state"),
        torque_service: unique_service(test, "elbow/torque"),
        period_ns: 1_000_000,
        setup: RtSetup {
            fifo_priority,
            ..RtSetup::default()
        },
        max_ticks: None,
    }
}

/// Publishes an EmgFrame (2 samples x 6 channels of a known ramp) and a JointState every
/// millisecond on the loop's input services until dropped.
pub struct InputFeeder {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<u64>>,
}

impl InputFeeder {
    pub fn start(config: &RtLoopConfig) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let (emg_service, joint_service) = (
            config.emg_service.clone(),
            config.joint_state_service.clone(),
        );
        let thread = std::thread::spawn({
            let stop = stop.clone();
            move || {
                let (node, _) = create_node("rt-node-test-feeder").unwrap();
                let SourcePublishers {
                    emg,
                    joint_state: joint,
                } = SourcePublishers::create(
                    &node,
                    &emg_service,
                    &joint_service,
                    PublisherRole::Exclusive,
                )
                .unwrap();
                let mut seq = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    let mut frame = EmgFrame {
                        seq,
                        t_ns: rt_node::rt::clock::monotonic_now_ns(),
                        sample_rate_hz: 2000.0,
                        n_channels: 6,
                        n_samples: 2,
                        ..EmgFrame::zeroed()
                    };
                    for s in 0..2 {
                        for c in 0..6 {
                            frame.set_sample(s, c, (seq as f32) * 1e-6 + c as f32 * 1e-3);
                        }
                    }
                    let _ = emg.publish(&frame);
                    let _ = joint.publish(&JointState {
                        seq,
                        t_ns: frame.t_ns,
                        angle_rad: 1.0,
                        velocity_rad_s: 0.0,
                    });
                    seq += 1;
                    std::thread::sleep(Duration::from_millis(1));
                }
                seq
            }
        });
        Self {
            stop,
            thread: Some(thread),
        }
    }

    /// Stops publishing; returns how many frames were published.
    pub fn stop(mut self) -> u64 {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().unwrap()
    }
}

impl Drop for InputFeeder {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Torque = seq × 1 mN·m, VALID: a deterministic stream a subscriber can check value by value.
pub struct SeqTorque;

impl rt_node::rt::TickHandler for SeqTorque {
    fn on_emg_frame(&mut self, _frame: &EmgFrame) {}

    fn on_tick(
        &mut self,
        tick: &rt_node::rt::TickInfo,
        _joint_state: Option<&JointState>,
        out: &mut rt_node::messages::TorqueSample,
    ) {
        out.torque_nm = seq_torque_nm(tick.seq);
        out.status = rt_node::messages::status::VALID;
    }
}

/// What [`SeqTorque`] publishes for `seq`.
pub fn seq_torque_nm(seq: u64) -> f64 {
    seq as f64 * 0.001
}

/// Whether `python3 -c "import iceoryx2"` works. When it does not, says loudly that the calling
/// test checked nothing, or panics under `REQUIRE_SHARED=1` (CI must `pip install iceoryx2==0.10.0`).
pub fn python_iceoryx2_available() -> bool {
    let ok = std::process::Command::new("python3")
        .args(["-c", "import iceoryx2"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        if std::env::var_os("REQUIRE_SHARED").is_some_and(|v| v == "1") {
            panic!("REQUIRE_SHARED=1 but python3 cannot import iceoryx2: run `pip install iceoryx2==0.10.0`");
        }
        eprintln!("SKIPPED: python3 cannot import iceoryx2 (pip install iceoryx2==0.10.0); this test checked nothing");
    }
    ok
}

/// `examples/python/subscribe_torque.py` in this checkout.
pub fn python_subscriber_script() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/python/subscribe_torque.py")
}
