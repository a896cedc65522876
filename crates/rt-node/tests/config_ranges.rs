//! Issue 15 #7: a `[limits]` value outside its range used to be taken as it was;
//! `emg_timeout_ms = 1e30` switched EMG_STALE off, so a frozen stream stayed VALID. `offline`
//! and `run` now refuse it before they read a sample or open a service: one line naming the
//! key and its range, exit code 2.

mod support;

use std::fs;
use std::time::Duration;

use support::TestEnv;

#[test]
fn offline_and_run_refuse_an_emg_timeout_out_of_range_with_one_line() {
    support::watchdog(120);
    let mut env = TestEnv::new("ranges");
    let input = env.synth("trial.csv", 0.5);
    let mut layer = fs::read_to_string(&env.config).unwrap();
    layer += "[limits]\nemg_timeout_ms = 1e30\n";
    fs::write(&env.config, layer).unwrap();
    let output = env.path("out.csv");
    let offline = [
        "offline",
        "--input",
        input.to_str().unwrap(),
        "--output",
        output.to_str().unwrap(),
    ];
    for args in [&offline[..], &["run"]] {
        let mut proc = env.spawn(args[0], args);
        let status = proc.wait(Duration::from_secs(30));
        let stderr = proc.stderr_text();
        assert_eq!(status.code(), Some(2), "{}: {stderr}", proc.name);
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{}: one line expected: {stderr}", proc.name);
        assert!(
            lines[0].contains("[limits] emg_timeout_ms = 1e30")
                && lines[0].contains("[1, 1000] ms"),
            "{}: {stderr}",
            proc.name
        );
    }
    assert!(!output.exists(), "offline wrote its output before refusing");
}
