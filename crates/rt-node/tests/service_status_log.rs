//! Issue 15 #20: a stream held in WARMUP or CHANNEL_FAULT by a hostile publisher logged nothing
//! about why. `run` now says each cause once, off the 1 kHz thread, with real processes here.

mod support;

use std::time::Duration;

use rt_node::ipc::{create_node, PublisherRole, SourcePublishers};
use rt_node::messages::{EmgFrame, JointState, MAX_CHANNELS};
use rt_node::rt::clock::{monotonic_now_ns, sleep_until_ns};
use support::{test_node, torque_tap, TestEnv, NS_PER_MS};

/// Publishes one 2-sample frame and one joint state per millisecond for `seconds`; `seq_step`
/// is the step of the frames' `seq` (2: every frame follows a lost one), and channel 2 is NaN
/// when `nan_on_2`.
fn publish(env: &TestEnv, seconds: u64, seq_step: u64, nan_on_2: bool) {
    let node = create_node("rt-node-svc-test-hostile").unwrap().0;
    let publishers = SourcePublishers::create(
        &node,
        &env.emg_service,
        &env.joint_service,
        PublisherRole::Shared,
    )
    .unwrap();
    let start = monotonic_now_ns();
    for k in 0..seconds * 1000 {
        let t_ns = start + k * NS_PER_MS;
        sleep_until_ns(t_ns);
        let mut frame = EmgFrame {
            seq: k * seq_step,
            t_ns,
            sample_rate_hz: 2000.0,
            n_channels: 6,
            n_samples: 2,
            ..EmgFrame::zeroed()
        };
        for s in 0..2 {
            for c in 0..6 {
                let v = 5e-4 * (0.3 * (2 * k + s) as f32 + c as f32).sin();
                frame.samples[s as usize * MAX_CHANNELS + c] =
                    if nan_on_2 && c == 2 { f32::NAN } else { v };
            }
        }
        let joint = JointState {
            seq: k,
            t_ns,
            angle_rad: 1.0,
            velocity_rad_s: 0.0,
        };
        let _ = publishers.joint_state.publish(&joint);
        let _ = publishers.emg.publish(&frame);
    }
}

fn count(text: &str, needle: &str) -> usize {
    text.lines().filter(|l| l.contains(needle)).count()
}

#[test]
fn run_says_once_why_a_hostile_stream_is_never_valid() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("status_log");
    let node = test_node("status_log");
    let mut tap = torque_tap(&node, &env);
    let mut run = env.spawn("run", &["run"]);
    assert!(tap.poll_until(Duration::from_secs(15), |r| !r.is_empty()));

    // Every frame after a lost one: the stream restarts at each frame, WARMUP for good.
    publish(&env, 3, 2, false);
    // Then a clean stream whose channel 2 is NaN: CHANNEL_FAULT on channel 2 for good.
    publish(&env, 3, 1, true);
    run.signal(libc::SIGTERM);
    run.wait(Duration::from_secs(10));
    let log = run.stderr_text();
    eprintln!("{log}");
    assert_eq!(count(&log, "VALID clear: WARMUP"), 1, "WARMUP said once");
    assert!(
        count(&log, "the EMG stream restarted") >= 2,
        "the restarts are said each second they happen"
    );
    assert_eq!(
        count(&log, "VALID clear: CHANNEL_FAULT on channel 2"),
        1,
        "the NaN channel is named once"
    );
}
