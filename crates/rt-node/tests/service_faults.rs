//! Issue 4, acceptance 2: faults with real processes. A killed replay makes the node fail
//! safe (EMG_STALE, torque 0) and a new replay makes it VALID again; a killed subscriber
//! leaves the node and the other subscribers alone and its ports are cleaned; NaN on one
//! channel flags CHANNEL_FAULT and touches only that muscle; a killed and restarted node is
//! heard again by a subscriber that stayed; a second node on the same services is refused.
//!
//! Timing: the machine is shared and stalls of tens of ms happen, so nothing here bounds wall
//! time. The one functional deadline (stale within emg_timeout + 2 ms) is measured on the
//! node's own clock, from the `t_ns` of the samples it published, allowing for ticks the node
//! skipped after a stall (legal, and visible as a step of more than 1 ms in `t_ns`).

mod support;

use std::time::Duration;

use rt_node::ipc::ServiceSettings;
use rt_node::messages::{status, TorqueSample};
use support::{port_counts, stream_tick, test_node, torque_tap, Proc, Tap, TestEnv, NS_PER_MS};

/// `[limits] emg_timeout_ms` of the default config.
const EMG_TIMEOUT_NS: u64 = 20 * NS_PER_MS;
const WAIT: Duration = Duration::from_secs(15);

fn is_valid(s: &TorqueSample) -> bool {
    s.status & status::VALID != 0
}

/// Starts `rt-node run` and waits until `tap` holds `samples` samples in all, i.e. the new
/// node is heard; fails with the node's stderr otherwise.
fn start_run(env: &mut TestEnv, label: &str, tap: &mut Tap<TorqueSample>, samples: usize) -> Proc {
    let run = env.spawn(label, &["run"]);
    assert!(
        tap.poll_until(WAIT, |r| r.len() >= samples),
        "{label} was not heard: {}",
        run.stderr_text()
    );
    run
}

/// Asserts the samples have contiguous seq (none lost between node and subscriber).
fn assert_contiguous(samples: &[TorqueSample], what: &str) {
    for pair in samples.windows(2) {
        assert_eq!(pair[1].seq, pair[0].seq + 1, "{what}: seq gap");
    }
}

#[test]
fn killed_replay_fails_safe_in_time_and_a_new_replay_makes_it_valid_again() {
    support::watchdog(150);
    let _serial = support::serial();
    let mut env = TestEnv::new("replay_kill");
    let input = env.synth("synth.csv", 2.0);
    let input = input.to_str().unwrap();
    let node = test_node("replay_kill");
    let mut tap = torque_tap(&node, &env);
    let mut run = start_run(&mut env, "run", &mut tap, 1);

    // (a) a replay that is SIGKILLed while it streams.
    let mut replay = env.spawn("replay1", &["replay", "--input", input, "--loop"]);
    assert!(
        tap.poll_until(WAIT, |r| r.iter().any(is_valid)),
        "never VALID: {}",
        replay.stderr_text()
    );
    tap.poll_for(Duration::from_millis(100));
    replay.kill();
    let killed_at = tap.received.len();
    // Collect until the node has published 200 ticks past the kill (node time, not wall).
    let t_kill = tap.received.last().unwrap().t_ns;
    assert!(tap.poll_until(WAIT, |r| r.last().unwrap().t_ns > t_kill + 200 * NS_PER_MS));
    assert!(run.is_running(), "the node ended: {}", run.stderr_text());
    let samples = tap.received.clone();
    assert_contiguous(&samples, "after the replay was killed");

    // The newest EMG the node ever used, and the first published sample that used it: the
    // node received that frame while working on that tick.
    let final_emg = samples.last().unwrap().emg_t_ns;
    let u = samples
        .iter()
        .position(|s| s.emg_t_ns == final_emg)
        .unwrap();
    assert!(
        u >= killed_at.saturating_sub(200),
        "EMG kept flowing after the kill?"
    );
    let s = u + samples[u..]
        .iter()
        .position(|s| s.status & status::EMG_STALE != 0)
        .expect("EMG_STALE never came after the replay was killed");
    let (t_u, t_s, t_p) = (samples[u].t_ns, samples[s].t_ns, samples[s - 1].t_ns);
    eprintln!(
        "last EMG used at node tick t+0 (seq {}), first EMG_STALE at t+{:.1} ms (seq {}), the \
         sample before it at t+{:.1} ms; tick of the last EMG overran: {}",
        samples[u].seq,
        (t_s - t_u) as f64 / 1e6,
        samples[s].seq,
        (t_p - t_u) as f64 / 1e6,
        samples[u].status & status::OVERRUN != 0
    );
    // Not before the timeout: the frame arrived no earlier than its tick's scheduled time.
    assert!(t_s - t_u > EMG_TIMEOUT_NS, "EMG_STALE before emg_timeout");
    // Not later than timeout + 2 ms: the frame arrived before the end of its tick (unless that
    // tick overran), so the first tick past the timeout is at most t_u + 22 ms; if the node
    // skipped ticks right before it (a stall), the last sample it did publish must be in time.
    if samples[u].status & status::OVERRUN == 0 {
        let skipped_before = t_s - t_p > NS_PER_MS;
        assert!(
            t_s - t_u <= EMG_TIMEOUT_NS + 2 * NS_PER_MS
                || (skipped_before && t_p - t_u <= EMG_TIMEOUT_NS + 2 * NS_PER_MS),
            "EMG_STALE came {} ms after the last EMG",
            (t_s - t_u) as f64 / 1e6
        );
    }
    for later in &samples[s..] {
        assert_ne!(later.status & status::EMG_STALE, 0, "seq {}", later.seq);
        assert_eq!(later.status & status::VALID, 0, "seq {}", later.seq);
        assert_eq!(later.torque_nm, 0.0, "fail-safe torque, seq {}", later.seq);
        assert_eq!((later.flexor_nm, later.extensor_nm), (0.0, 0.0));
    }
    assert!(
        samples.len() - s >= 100,
        "the node must keep ticking while stale"
    );

    // (b) a new replay, same node: VALID again after a fresh warm-up.
    let resumed_from = tap.received.len();
    let node_pid = run.pid();
    let _replay2 = env.spawn("replay2", &["replay", "--input", input, "--loop"]);
    assert!(
        tap.poll_until(WAIT, |r| r[resumed_from..].iter().any(is_valid)),
        "never VALID again after the new replay"
    );
    assert!(
        run.is_running() && run.pid() == node_pid,
        "the node restarted"
    );
    let after = &tap.received[resumed_from..];
    assert_contiguous(&tap.received, "across the new replay");
    let first_new = after
        .iter()
        .position(|s| s.emg_t_ns != final_emg)
        .expect("new EMG");
    let first_valid = after.iter().position(is_valid).unwrap();
    assert_ne!(
        after[first_new].status & status::WARMUP,
        0,
        "a new stream starts with WARMUP"
    );
    eprintln!(
        "new replay: first new EMG at seq {}, VALID again at seq {} ({:.0} ms of node time later)",
        after[first_new].seq,
        after[first_valid].seq,
        (after[first_valid].t_ns - after[first_new].t_ns) as f64 / 1e6
    );
}

#[test]
fn killed_subscriber_leaves_the_node_alone_and_its_ports_are_removed() {
    support::watchdog(150);
    let _serial = support::serial();
    let mut env = TestEnv::new("sub_kill");
    let node = test_node("sub_kill");
    let mut tap = torque_tap(&node, &env);
    let mut run = start_run(&mut env, "run", &mut tap, 1);
    let out = env.path("killed.rtn");
    let mut record = env.spawn("record", &["record", "--output", out.to_str().unwrap()]);
    let counts =
        |node| port_counts::<TorqueSample>(node, &env.torque_service, &ServiceSettings::TORQUE);
    assert!(
        tap.poll_until(WAIT, |_| counts(&node).0 == 2),
        "the recorder never subscribed"
    );
    tap.poll_for(Duration::from_millis(200));
    record.kill();
    let at_kill = tap.received.len();
    // The node's control plane removes dead nodes once a second; the dead recorder's port is
    // counted until then.
    let cleaned = tap.poll_until(WAIT, |_| counts(&node).0 == 1);
    let t_kill = tap.received[at_kill - 1].t_ns;
    assert!(tap.poll_until(WAIT, |r| r.last().unwrap().t_ns > t_kill + 500 * NS_PER_MS));
    eprintln!(
        "subscriber killed: {} samples before, {} after, contiguous; torque subscribers now {:?}",
        at_kill,
        tap.received.len() - at_kill,
        counts(&node)
    );
    assert!(
        cleaned,
        "the dead recorder's subscriber port was never removed"
    );
    assert_eq!(
        counts(&node),
        (1, 1),
        "one subscriber (this test), one publisher (the node)"
    );
    assert!(run.is_running(), "the node ended: {}", run.stderr_text());
    assert_contiguous(&tap.received, "the other subscriber");
}

#[test]
fn nan_on_one_channel_flags_channel_fault_and_changes_only_that_muscle() {
    support::watchdog(150);
    let _serial = support::serial();
    let mut env = TestEnv::new("nan");
    let clean = env.synth("clean.csv", 2.0);
    // BIClong's column (muscle 3, EMG channel 3) is NaN for 0.8 s <= time_s < 1.0 s.
    const MUSCLE: usize = 3;
    let (nan_from_s, nan_to_s) = (0.8, 1.0);
    let text = std::fs::read_to_string(&clean).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let column = header
        .split(',')
        .position(|h| h == "BIClong_emg_v")
        .expect("BIClong_emg_v column");
    let mut nan_text = format!("{header}\n");
    for line in lines {
        let mut fields: Vec<&str> = line.split(',').collect();
        let t: f64 = fields[0].parse().unwrap();
        if (nan_from_s..nan_to_s).contains(&t) {
            fields[column] = "NaN";
        }
        nan_text.push_str(&fields.join(","));
        nan_text.push('\n');
    }
    let nan_file = env.path("nan.csv");
    std::fs::write(&nan_file, nan_text).unwrap();
    let offline_clean = env.offline(&clean, "clean");
    let t0_s = offline_clean[0].time_s;

    let node = test_node("nan");
    let mut tap = torque_tap(&node, &env);
    let mut emg = support::emg_tap(&node, &env);
    let _run = start_run(&mut env, "run", &mut tap, 1);
    assert!(support::wait_for(WAIT, || {
        port_counts::<rt_node::messages::EmgFrame>(&node, &env.emg_service, &ServiceSettings::EMG).0
            == 2
    }));
    let mut replay = env.spawn("replay", &["replay", "--input", nan_file.to_str().unwrap()]);
    let last_tick = offline_clean.len() - 1;
    let done = tap.poll_until(Duration::from_secs(30), |r| {
        emg.poll();
        r.last().is_some_and(|s| s.emg_t_ns != 0)
            && emg
                .received
                .first()
                .and_then(|f| stream_tick(r.last().unwrap().emg_t_ns, f.t_ns))
                == Some(last_tick)
    });
    assert!(
        done,
        "the replay's last tick never came: {}",
        replay.stderr_text()
    );
    replay.wait(WAIT);
    let t0_ns = emg.received[0].t_ns;
    assert_eq!(emg.received[0].seq, 0, "the first frame was missed");

    let (mut in_stretch, mut faulted, mut other_equal, mut this_differs) = (0, 0, 0, 0);
    for s in tap.received.iter().filter(|s| s.emg_t_ns != 0) {
        let tick = stream_tick(s.emg_t_ns, t0_ns).expect("on the grid");
        let row = &offline_clean[tick];
        let time_s = t0_s + tick as f64 / 1000.0;
        // Ticks using a NaN sample: the fault is seen in the ticks whose samples include one.
        if time_s >= nan_from_s && time_s < nan_to_s - 0.0005 {
            in_stretch += 1;
            if s.status & status::CHANNEL_FAULT != 0 {
                faulted += 1;
                assert_eq!(s.status & status::VALID, 0, "a fault clears VALID");
                assert_eq!(s.torque_nm, 0.0);
            }
        }
        for m in 0..6 {
            let same = s.activation[m] == row.activation[m] as f32;
            if m == MUSCLE {
                this_differs += usize::from(!same);
                if time_s < nan_from_s {
                    assert!(same, "tick {tick}: BIClong differs before its NaN");
                }
            } else {
                assert!(
                    same,
                    "tick {tick}: {} differs from the clean run",
                    support::MUSCLES[m]
                );
                other_equal += 1;
            }
        }
    }
    let after_stretch: Vec<_> = tap
        .received
        .iter()
        .filter(|s| s.emg_t_ns >= t0_ns + ((nan_to_s - t0_s) * 1e9) as u64 + 300 * NS_PER_MS)
        .map(|s| s.status)
        .collect();
    eprintln!(
        "NaN on BIClong: {in_stretch} samples in the NaN stretch, {faulted} with CHANNEL_FAULT; \
         {this_differs} samples where BIClong's activation differs from the clean run, {other_equal} \
         other-muscle values all equal; status 300 ms after the stretch: {:x?}",
        after_stretch.iter().collect::<BTreeSet<_>>()
    );
    assert!(
        in_stretch > 0,
        "no sample from the NaN stretch was published"
    );
    assert_eq!(
        faulted, in_stretch,
        "every tick using a NaN sample has CHANNEL_FAULT"
    );
    assert!(this_differs > 0, "the NaNs changed nothing");
}

use std::collections::BTreeSet;

#[test]
fn a_subscriber_that_stays_hears_a_killed_and_restarted_node_from_seq_0() {
    support::watchdog(150);
    let _serial = support::serial();
    let mut env = TestEnv::new("node_restart");
    let node = test_node("node_restart");
    let mut tap = torque_tap(&node, &env);
    let mut run = start_run(&mut env, "run1", &mut tap, 100);
    run.kill();
    tap.poll_for(Duration::from_millis(50));
    let before = tap.received.len();
    let last_seq = tap.received.last().unwrap().seq;
    let mut run2 = start_run(&mut env, "run2", &mut tap, before + 100);
    let after = &tap.received[before..];
    eprintln!(
        "old node up to seq {last_seq}; restarted node heard from seq {} ({} samples)",
        after[0].seq,
        after.len()
    );
    assert_eq!(after[0].seq, 0, "the restarted node's first sample");
    assert_contiguous(after, "the restarted node");
    assert!(run2.is_running());
}

#[test]
fn a_second_node_on_the_same_services_is_refused_and_the_first_keeps_running() {
    support::watchdog(150);
    let _serial = support::serial();
    let mut env = TestEnv::new("second_run");
    let node = test_node("second_run");
    let mut tap = torque_tap(&node, &env);
    let mut first = start_run(&mut env, "run1", &mut tap, 1);
    let mut second = env.spawn("run2", &["run"]);
    let code = second.wait(WAIT).code();
    let stderr = second.stderr_text();
    eprintln!("second run: exit {code:?}, stderr {stderr:?}");
    assert_eq!(code, Some(2));
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "one line: {stderr:?}");
    assert!(
        lines[0].contains(&format!(
            "another rt-node is already publishing on {}",
            env.torque_service
        )),
        "{stderr:?}"
    );
    let at = tap.received.len();
    let t = tap.received.last().unwrap().t_ns;
    assert!(tap.poll_until(WAIT, |r| r.last().unwrap().t_ns > t + 200 * NS_PER_MS));
    assert!(
        first.is_running(),
        "the first node ended: {}",
        first.stderr_text()
    );
    assert_contiguous(&tap.received[at - 1..], "the first node after the refusal");
}
