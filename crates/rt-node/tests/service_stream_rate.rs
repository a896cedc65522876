//! Issue 15 #18: `run` designed its filters for an assumed 2 kHz and so refused, at start-up,
//! `bandpass.high_hz = 1200`, which a 4 kHz amplifier needs. The band is now checked against
//! the rate of the stream when it starts: with such a layer the node starts, a 4 kHz replay
//! is VALID, and a 2 kHz one (whose Nyquist frequency is 1 kHz) is never VALID and is named
//! once in the log.
//!
//! Timing: nothing here bounds wall time; the VALID count allows for the stalls of a shared
//! machine (see the bound below).

mod support;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Duration;

use rt_node::messages::{status, TorqueSample};
use support::{torque_tap, TestEnv, MUSCLES};

const WAIT: Duration = Duration::from_secs(15);
const SECONDS: f64 = 2.0;

/// A recording at `rate_hz`: the elbow at 60°, and on every channel about 0.5 mV of sEMG-like
/// signal (three incommensurate tones in the band, amplitude-modulated at 1.3 Hz).
fn write_recording(path: &Path, rate_hz: f64) -> PathBuf {
    let mut text = String::from("time_s,elbow_angle_deg");
    for m in MUSCLES {
        write!(text, ",{m}_emg_v").unwrap();
    }
    text.push('\n');
    let tau = std::f64::consts::TAU;
    for n in 0..(SECONDS * rate_hz) as usize {
        let t = n as f64 / rate_hz;
        write!(text, "{t},60").unwrap();
        for c in 0..MUSCLES.len() {
            let phase = c as f64;
            let tones = (tau * 61.0 * t + phase).sin()
                + (tau * 157.0 * t + 2.0 * phase).sin()
                + (tau * 331.0 * t + 3.0 * phase).sin();
            let x = 0.5e-3 / 3.0 * tones * (1.0 + 0.5 * (tau * 1.3 * t).sin());
            write!(text, ",{x:e}").unwrap();
        }
        text.push('\n');
    }
    std::fs::write(path, text).unwrap();
    path.to_path_buf()
}

/// Replays `recording` to its end and returns the samples the node published meanwhile, and
/// for 100 ms after (the last ticks of the replay).
fn replay(
    env: &mut TestEnv,
    tap: &mut support::Tap<TorqueSample>,
    recording: &Path,
) -> Vec<TorqueSample> {
    tap.poll();
    tap.received.clear();
    let mut replay = env.spawn(
        "replay",
        &["replay", "--input", recording.to_str().unwrap()],
    );
    while replay.is_running() {
        tap.poll_for(Duration::from_millis(10));
    }
    let status = replay.wait(WAIT);
    assert!(status.success(), "replay failed: {}", replay.stderr_text());
    tap.poll_for(Duration::from_millis(100));
    std::mem::take(&mut tap.received)
}

#[test]
fn a_band_for_a_4_khz_amplifier_starts_and_is_valid_on_a_4_khz_stream_only() {
    support::watchdog(150);
    let _serial = support::serial();
    let mut env = TestEnv::new("rate");
    let layer =
        std::fs::read_to_string(&env.config).unwrap() + "[filter.bandpass]\nhigh_hz = 1200.0\n";
    std::fs::write(&env.config, layer).unwrap();
    let at_4_khz = write_recording(&env.path("4khz.csv"), 4000.0);
    let at_2_khz = write_recording(&env.path("2khz.csv"), 2000.0);

    let node = support::test_node("rate");
    let mut tap = torque_tap(&node, &env);
    let mut run = env.spawn("run", &["run"]);
    let heard = tap.poll_until(WAIT, |r| !r.is_empty());
    assert!(
        heard,
        "run with high_hz = 1200 did not start ({:?}): {}",
        run.is_running(),
        run.stderr_text()
    );

    let fast = replay(&mut env, &mut tap, &at_4_khz);
    let valid = fast
        .iter()
        .filter(|s| s.status & status::VALID != 0)
        .count();
    // 2 s of stream less the 200 ms warm-up could give 1800 VALID samples; a stall of the
    // shared machine makes some EMG_STALE, but hardly two thirds of them.
    assert!(
        valid >= 600,
        "4 kHz: {valid} VALID samples of {}",
        fast.len()
    );

    let slow = replay(&mut env, &mut tap, &at_2_khz);
    assert!(!slow.is_empty());
    for s in &slow {
        assert_eq!(s.status & status::VALID, 0, "2 kHz: VALID, {:#x}", s.status);
        assert_eq!(s.torque_nm, 0.0);
    }
    let faulted = slow
        .iter()
        .filter(|s| s.status & status::CHANNEL_FAULT != 0)
        .count();
    assert!(
        faulted * 2 > slow.len(),
        "2 kHz: only {faulted} of {} samples CHANNEL_FAULT",
        slow.len()
    );
    run.signal(libc::SIGTERM);
    assert!(run.wait(WAIT).success(), "{}", run.stderr_text());
    let log = run.stderr_text();
    let named: Vec<_> = log
        .lines()
        .filter(|l| l.contains("2000 Hz") && l.contains("1200 Hz"))
        .collect();
    eprintln!(
        "4 kHz: {valid} VALID of {}; 2 kHz: none VALID, {faulted} CHANNEL_FAULT of {}; {named:?}",
        fast.len(),
        slow.len()
    );
    assert_eq!(named.len(), 1, "the 2 kHz stream is named once:\n{log}");
    assert!(named[0].contains(&env.emg_service), "{}", named[0]);
}
