//! Issue 15 #1 and #17 with real processes: an EMG flood must not stop the 1 kHz output nor
//! the node's response to SIGTERM, and after a stall each overdue tick carries its own estimate
//! from the EMG that waited, not one value repeated.
//!
//! Timing: the node's ticks are judged on its own clock (the `t_ns` it publishes). The two
//! wall-clock bounds are the issue's own (SIGTERM within 100 ms; ≥ 99 % of the ticks).

mod support;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rt_node::ipc::{create_node, PublisherRole, SourcePublishers};
use rt_node::messages::{status, EmgFrame, TorqueSample, MAX_CHANNELS, MAX_SAMPLES_PER_FRAME};
use rt_node::rt::clock::{monotonic_now_ns, sleep_until_ns};
use support::{test_node, torque_tap, Proc, Tap, TestEnv, NS_PER_MS};

const WAIT: Duration = Duration::from_secs(15);

/// Starts `rt-node run` and waits until `tap` hears it.
fn start_run(env: &mut TestEnv, tap: &mut Tap<TorqueSample>) -> Proc {
    let run = env.spawn("run", &["run"]);
    assert!(
        tap.poll_until(WAIT, |r| !r.is_empty()),
        "the node was not heard: {}",
        run.stderr_text()
    );
    run
}

/// Publishes full frames (32 samples × 16 channels) on `service` at `frames_per_ms` until
/// `stop`: the flood of the issue (about 50 000 frames/s), contiguous `seq`, stamped now.
fn flood(service: String, frames_per_ms: u64, stop: Arc<AtomicBool>) {
    let node = create_node("rt-node-svc-test-flooder").unwrap().0;
    // The joint-state service is unused; a private name keeps it out of the node's way.
    let publishers = SourcePublishers::create(
        &node,
        &service,
        &format!("{service}-flood-unused"),
        PublisherRole::Shared,
    )
    .unwrap();
    let mut frame = EmgFrame {
        sample_rate_hz: 2000.0,
        n_channels: MAX_CHANNELS as u32,
        n_samples: MAX_SAMPLES_PER_FRAME as u32,
        ..EmgFrame::zeroed()
    };
    frame.samples.fill(1e-4);
    let mut next_ms = monotonic_now_ns();
    while !stop.load(Ordering::Relaxed) {
        for _ in 0..frames_per_ms {
            frame.t_ns = monotonic_now_ns();
            let _ = publishers.emg.publish(&frame);
            frame.seq += 1;
        }
        next_ms += NS_PER_MS;
        sleep_until_ns(next_ms);
    }
}

/// Issue 15 #1: 32 × 16 frames at ~50 000 frames/s gave 13 published samples in 8 s, and
/// SIGTERM took 6.2 s. The loop now bounds its EMG work per tick.
#[test]
fn an_emg_flood_neither_stops_the_output_nor_delays_sigterm() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("flood");
    let node = test_node("flood");
    let mut tap = torque_tap(&node, &env);
    let mut run = start_run(&mut env, &mut tap);

    let stop = Arc::new(AtomicBool::new(false));
    let flooder = std::thread::spawn({
        let (service, stop) = (env.emg_service.clone(), stop.clone());
        move || flood(service, 50, stop)
    });
    // 0.5 s for the flood to fill the queue, then a 2 s window on the node's clock.
    tap.poll_for(Duration::from_millis(500));
    let window_start_ns = tap.received.last().unwrap().t_ns;
    let window_ns = 2000 * NS_PER_MS;
    tap.poll_until(Duration::from_secs(10), |r| {
        r.last().unwrap().t_ns >= window_start_ns + window_ns
    });
    let in_window: Vec<&TorqueSample> = tap
        .received
        .iter()
        .filter(|s| s.t_ns > window_start_ns && s.t_ns <= window_start_ns + window_ns)
        .collect();
    // Every tick publishes one sample with its scheduled time, so a 2 s window holds 2000
    // ticks; a skipped tick (after a stall over 200 ms) or one never published is missing.
    let published = in_window.len();
    let overrun = in_window
        .iter()
        .filter(|s| s.status & status::OVERRUN != 0)
        .count();
    eprintln!("under the flood: {published} of 2000 ticks published, {overrun} OVERRUN");
    assert!(
        published as f64 >= 0.99 * 2000.0,
        "{published} of 2000 ticks published under the flood"
    );
    assert!(
        in_window.iter().all(|s| s.status & status::VALID == 0),
        "a flood of frames breaking the stream's time base is never VALID"
    );
    assert!(
        in_window
            .iter()
            .any(|s| s.status & status::EMG_OVERFLOW != 0),
        "the flood is flagged"
    );

    let sent = Instant::now();
    run.signal(libc::SIGTERM);
    let exit = run.wait(Duration::from_secs(10));
    let took = sent.elapsed();
    stop.store(true, Ordering::Relaxed);
    flooder.join().unwrap();
    eprintln!("SIGTERM under the flood: exit after {took:?}");
    assert!(exit.success(), "{exit}: {}", run.stderr_text());
    assert!(
        took <= Duration::from_millis(100),
        "SIGTERM under the flood took {took:?}"
    );
}

/// Issue 15 #17: after a 50 ms stop, 51 OVERRUN samples carried the same torque and
/// `emg_t_ns` up to 49 ms after `t_ns`. Each overdue tick must take the EMG of its own time.
#[test]
fn after_a_stall_each_overdue_tick_carries_its_own_estimate() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("stall");
    let input = env.synth("synth.csv", 2.0);
    let node = test_node("stall");
    let mut tap = torque_tap(&node, &env);
    let run = start_run(&mut env, &mut tap);
    let _replay = env.spawn(
        "replay",
        &["replay", "--input", input.to_str().unwrap(), "--loop"],
    );
    assert!(tap.poll_until(WAIT, |r| r
        .last()
        .is_some_and(|s| s.status & status::VALID != 0)));

    tap.poll();
    let before_ns = tap.received.last().unwrap().t_ns;
    run.signal(libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(50));
    run.signal(libc::SIGCONT);
    tap.poll_until(WAIT, |r| {
        r.last().unwrap().t_ns > before_ns + 300 * NS_PER_MS
    });

    // The ticks due while the node was stopped (allowing 5 ms on each side for the signals).
    let overdue: Vec<&TorqueSample> = tap
        .received
        .iter()
        .filter(|s| s.t_ns > before_ns + 5 * NS_PER_MS && s.t_ns <= before_ns + 45 * NS_PER_MS)
        .collect();
    assert!(overdue.len() >= 30, "{} overdue ticks", overdue.len());
    for s in &overdue {
        // The replay's frames span 1 ms; the tick takes EMG through its own time, so at most
        // the one frame that reaches past it: 2 ms allows for the frame's phase.
        assert!(
            s.emg_t_ns <= s.t_ns + 2 * NS_PER_MS,
            "tick at {} used EMG of {} ms later",
            s.t_ns,
            (s.emg_t_ns as f64 - s.t_ns as f64) / 1e6
        );
    }
    let distinct = overdue
        .windows(2)
        .filter(|p| p[1].emg_t_ns > p[0].emg_t_ns)
        .count();
    eprintln!(
        "{} overdue ticks, {distinct} steps forward in the EMG",
        overdue.len()
    );
    assert!(
        distinct + 1 >= overdue.len(),
        "only {distinct} of {} overdue ticks moved on in the EMG",
        overdue.len()
    );
}
