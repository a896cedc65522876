//! Issue 15, defects 11, 15 and 16: every duration and speed flag has a documented range that
//! is checked at start-up (one line naming the flag and its range, exit 2), a value inside it
//! never overflows a deadline, and `replay` at its slowest speed still ends on SIGTERM at once.

mod support;

use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use rt_node::child::OwnedChild;
use support::{emg_tap, test_node, TestEnv};

/// Longest any refusal may take: it happens before the command does anything.
const REFUSAL_TIMEOUT: Duration = Duration::from_secs(30);

/// Runs `rt-node <args>` with its output in files under `dir`; kills it after `timeout`.
fn run_with_timeout(dir: &Path, args: &[&str], timeout: Duration) -> (Option<ExitStatus>, String) {
    let stderr = dir.join(format!("{}.stderr", args.join("_").replace('/', "_")));
    let mut command = Command::new(env!("CARGO_BIN_EXE_rt-node"));
    command
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&stderr).expect("stderr file"));
    let mut child = OwnedChild::spawn(&mut command).expect("rt-node starts");
    let status = child.wait_timeout(timeout).expect("wait");
    if status.is_none() {
        let _ = child.kill();
    }
    (status, std::fs::read_to_string(&stderr).unwrap_or_default())
}

/// Asserts that `rt-node <args>` is refused with exit 2 and one stderr line holding every one
/// of `expected`.
fn assert_refused(dir: &Path, args: &[&str], expected: &[&str]) {
    let (status, stderr) = run_with_timeout(dir, args, REFUSAL_TIMEOUT);
    let shown = args.join(" ");
    let status = status.unwrap_or_else(|| panic!("rt-node {shown}: still running"));
    assert_eq!(
        status.code(),
        Some(2),
        "rt-node {shown}: {status}; {stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "rt-node {shown}: {stderr:?}");
    for text in expected {
        assert!(
            stderr.contains(text),
            "rt-node {shown}: {stderr:?} does not say {text:?}"
        );
    }
}

/// Values no duration or speed flag accepts.
const ALWAYS_BAD: [&str; 7] = ["NaN", "-1", "0", "inf", "-inf", "1e300", "x"];

#[test]
fn every_duration_and_speed_flag_refuses_bad_values_naming_the_flag_and_its_range() {
    support::watchdog(300);
    let _serial = support::serial();
    let mut env = TestEnv::new("durations");
    let input = env.synth("small.csv", 0.2);
    let input = input.to_str().unwrap();
    let output = env.path("out.emgrec");
    let output = output.to_str().unwrap();
    let config = env.config.to_str().unwrap().to_owned();
    // (command before the flag, the flag, its range as the error shows it, extra bad values)
    let cases: [(&[&str], &str, &str, &[&str]); 5] = [
        (&["demo"], "--seconds", "(0, 3600]", &["3601"]),
        (
            &["synth", "--output", output],
            "--seconds",
            "(0, 3600]",
            &["3601"],
        ),
        (
            &["record", "--config", &config, "--output", output],
            "--seconds",
            "(0, 604800]",
            &["604801", "1e20"],
        ),
        (
            &["replay", "--config", &config, "--input", input],
            "--speed",
            "[0.001, 1000]",
            &["1e-300", "1e-12", "0.0009", "1001"],
        ),
        (
            &["bench-latency"],
            "--seconds",
            "[1, 86400]",
            &["0.5", "86401"],
        ),
    ];
    for (command, flag, range, extra) in cases {
        for value in ALWAYS_BAD.iter().chain(extra) {
            // `--flag=value`: clap would take a lone `-1` for a flag.
            let flag_value = format!("{flag}={value}");
            let mut args = command.to_vec();
            args.push(&flag_value);
            assert_refused(&env.dir, &args, &[flag, range]);
        }
        // As users type it: a negative number is the flag's value, not another flag.
        let mut args = command.to_vec();
        args.extend([flag, "-1"]);
        assert_refused(&env.dir, &args, &[flag, range]);
    }
}

/// The top of `record`'s range is a deadline a week away, not one that wrapped into the past.
#[test]
fn record_for_the_longest_allowed_time_keeps_recording_until_sigterm() {
    support::watchdog(300);
    let _serial = support::serial();
    let mut env = TestEnv::new("record_week");
    let output = env.path("week.emgrec");
    let mut record = env.spawn(
        "record",
        &[
            "record",
            "--output",
            output.to_str().unwrap(),
            "--seconds",
            "604800",
        ],
    );
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        record.is_running(),
        "record ended: {}",
        record.stderr_text()
    );
    record.signal(libc::SIGTERM);
    let status = record.wait(Duration::from_secs(10));
    // Ended by the signal: nothing was published, so there is nothing to record and no file
    // (issue 15, defect 14: a file without EMG would be unreadable).
    let stderr = record.stderr_text();
    assert_eq!(status.code(), Some(2), "{status}: {stderr}");
    assert!(stderr.contains("no EMG frame arrived"), "{stderr}");
}

/// Issue 15, defect 16. At the slowest speed allowed (0.001) a tick is due every second, so a
/// replay that sleeps through SIGTERM ends about a second after it. The design target is
/// 100 ms (the sleep wakes every 20 ms to look at the flag); the test allows 500 ms because
/// this shared machine stalls for tens of ms at times, which still tells a replay that looks
/// at the flag from one that waits for its next tick.
#[test]
fn replay_at_the_slowest_speed_ends_on_sigterm_without_waiting_for_its_next_tick() {
    const BOUND: Duration = Duration::from_millis(500);
    support::watchdog(300);
    let _serial = support::serial();
    let mut env = TestEnv::new("replay_sigterm");
    let input = env.synth("small.csv", 0.2);
    let node = test_node("replay_sigterm");
    let mut emg = emg_tap(&node, &env);
    let mut replay = env.spawn(
        "replay",
        &[
            "replay",
            "--input",
            input.to_str().unwrap(),
            "--speed",
            "0.001",
        ],
    );
    // The first tick is published 2 ms after the start; the next is due a second later.
    assert!(
        emg.poll_until(Duration::from_secs(15), |frames| !frames.is_empty()),
        "the replay published nothing: {}",
        replay.stderr_text()
    );
    std::thread::sleep(Duration::from_millis(50));
    let sent = Instant::now();
    replay.signal(libc::SIGTERM);
    let status = replay.wait(Duration::from_secs(10));
    let took = sent.elapsed();
    println!("replay --speed 0.001 ended {took:?} after SIGTERM");
    assert!(status.success(), "{status}: {}", replay.stderr_text());
    assert!(took < BOUND, "replay took {took:?} to end after SIGTERM");
}
