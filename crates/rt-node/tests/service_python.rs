//! Issue 4, acceptance 4: `examples/python/subscribe_torque.py` (PyPI iceoryx2 0.10.0) against
//! a real `rt-node run` fed by `rt-node replay --loop` of the bundled recording receives the
//! 1 kHz stream with contiguous seq and exactly the values a Rust subscriber received.

mod support;

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use rt_node::child::OwnedChild;
use support::{test_node, torque_tap, TestEnv, NS_PER_MS};

const SECONDS: u64 = 3;

/// Whether python3 can import iceoryx2; says loudly that the test checked nothing if not,
/// and fails under REQUIRE_SHARED=1 (CI must `pip install iceoryx2==0.10.0`).
fn python_iceoryx2_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import iceoryx2"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        if std::env::var_os("REQUIRE_SHARED").is_some_and(|v| v == "1") {
            panic!(
                "REQUIRE_SHARED=1 but python3 cannot import iceoryx2: pip install iceoryx2==0.10.0"
            );
        }
        eprintln!("SKIPPED: python3 cannot import iceoryx2 (pip install iceoryx2==0.10.0); this test checked nothing");
    }
    ok
}

#[test]
fn python_example_receives_the_live_node_at_1khz_with_the_values_rust_received() {
    support::watchdog(120);
    if !python_iceoryx2_available() {
        return;
    }
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let script = manifest.join("../../examples/python/subscribe_torque.py");
    let demo = manifest.join("data/demo_flexion.csv");
    let mut env = TestEnv::new("python");
    let node = test_node("python");
    let mut tap = torque_tap(&node, &env);
    let mut run = env.spawn("run", &["run"]);
    assert!(
        tap.poll_until(Duration::from_secs(15), |r| !r.is_empty()),
        "{}",
        run.stderr_text()
    );
    let _replay = env.spawn(
        "replay",
        &["replay", "--input", demo.to_str().unwrap(), "--loop"],
    );

    // The Rust subscriber keeps draining here while Python runs (its output goes to files:
    // the JSON summary is larger than a pipe holds).
    let (out_path, err_path) = (env.path("python.stdout"), env.path("python.stderr"));
    let mut child = OwnedChild::spawn(
        Command::new("python3")
            .arg(&script)
            .arg(&env.torque_service)
            .args(["--seconds", &SECONDS.to_string(), "--json-summary"])
            .stdout(std::fs::File::create(&out_path).unwrap())
            .stderr(std::fs::File::create(&err_path).unwrap()),
    )
    .expect("python3 runs");
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    let status = loop {
        tap.poll();
        if let Some(status) = child.try_status().unwrap() {
            break status;
        }
        // Dropped by the panic, the child is killed and reaped.
        assert!(
            std::time::Instant::now() <= deadline,
            "the Python subscriber hung"
        );
        std::thread::sleep(Duration::from_millis(1));
    };
    tap.poll_for(Duration::from_millis(20));
    let python_stdout = std::fs::read(&out_path).unwrap();
    let python_stderr = std::fs::read_to_string(&err_path).unwrap();
    assert!(run.is_running(), "the node ended: {}", run.stderr_text());
    assert!(
        status.success(),
        "the Python subscriber failed:\n{python_stderr}"
    );
    let summary: serde_json::Value = serde_json::from_slice(&python_stdout).unwrap_or_else(|e| {
        panic!(
            "no JSON summary ({e}):\n{}",
            String::from_utf8_lossy(&python_stdout)
        )
    });
    let count = summary["count"].as_u64().unwrap();
    let (first_seq, last_seq) = (
        summary["first_seq"].as_u64().unwrap(),
        summary["last_seq"].as_u64().unwrap(),
    );
    let rust: HashMap<u64, &rt_node::messages::TorqueSample> =
        tap.received.iter().map(|s| (s.seq, s)).collect();
    // Ticks the node skipped inside Python's window (stalls of the node's thread on a loaded
    // machine; legal, each skip shows as a step of more than 1 ms in t_ns).
    let (t_first, t_last) = (rust[&first_seq].t_ns, rust[&last_seq].t_ns);
    let grid_ticks = (t_last - t_first) / NS_PER_MS + 1;
    let missed = grid_ticks - (last_seq - first_seq + 1);
    eprintln!(
        "Python received {count} samples in {:.3} s = {:.1}/s, seq {first_seq}..{last_seq}, valid {}; \
         the node's grid in that window: {grid_ticks} ticks, {missed} skipped; Rust received {}",
        summary["elapsed_s"].as_f64().unwrap(),
        summary["rate_hz"].as_f64().unwrap(),
        summary["valid_count"],
        tap.received.len()
    );
    assert_eq!(summary["seq_contiguous"], true, "Python saw a gap in seq");
    assert_eq!(summary["publisher_restarts"], 0);
    assert_eq!(summary["all_finite"], true);
    assert_eq!(count, last_seq - first_seq + 1);
    // >= 950 per second for 3 s, counting the ticks the node skipped (not the subscriber's
    // fault; see tests/ipc_python_subscriber.rs): a slow script or lost samples fail this.
    assert!(
        count + missed >= 950 * SECONDS,
        "only {count} samples received and {missed} ticks skipped in {SECONDS} s"
    );
    assert!(
        summary["valid_count"].as_u64().unwrap() > 0,
        "the replay never made the node VALID"
    );
    // Value by value: Python's decoded torque is bit for bit what Rust received for the seq.
    let pairs = summary["samples"].as_array().unwrap();
    assert_eq!(pairs.len() as u64, count);
    for pair in pairs {
        let seq = pair[0].as_u64().unwrap();
        let torque_nm = pair[1].as_f64().unwrap();
        let rust_sample = rust
            .get(&seq)
            .unwrap_or_else(|| panic!("seq {seq}: Python got it, Rust did not"));
        assert_eq!(torque_nm, rust_sample.torque_nm, "seq {seq}");
    }
}
