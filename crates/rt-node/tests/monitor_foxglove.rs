//! Issue 14, acceptance 2: a Python client of the Foxglove WebSocket protocol (`websockets`)
//! subscribed to `rt-node monitor --foxglove`'s `/torque` channel decodes at least 99 % of 3 s
//! of samples, each equal to what an iceoryx2 subscriber of the test received, and the channel
//! advertises a JSON schema naming the fields.

mod support;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use support::MonitorChain;

/// The seconds the client listens.
const SECONDS: f64 = 3.0;

/// Whether `python3` has `websockets`; under CI or REQUIRE_SHARED=1 it must (`.ci/run`
/// installs it), elsewhere the test skips loudly.
fn python_with_websockets() -> bool {
    let found = Command::new("python3")
        .args(["-c", "import websockets"])
        .status()
        .is_ok_and(|s| s.success());
    if !found {
        let required = std::env::var_os("REQUIRE_SHARED").is_some_and(|v| v == "1")
            || std::env::var_os("CI").is_some_and(|v| v == "true");
        assert!(
            !required,
            "python3 -m pip install websockets (.ci/run does)"
        );
        eprintln!("SKIPPED: python3 has no websockets module; this test checked nothing");
    }
    found
}

#[test]
fn a_foxglove_client_decodes_the_torque_channel_equal_to_the_nodes_samples() {
    support::watchdog(180);
    let _serial = support::serial();
    if !python_with_websockets() {
        return;
    }
    let mut chain = MonitorChain::start(
        "monitor-foxglove",
        &["--foxglove", "127.0.0.1:0", "--http", "127.0.0.1:0"],
    );
    let url = chain.printed_address("foxglove ");
    // Past the warm-up, so that most samples are VALID.
    chain.tap.poll_for(Duration::from_secs(1));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/foxglove_client.py");
    let mut client = chain.env.spawn_program(
        "foxglove-client",
        Path::new("python3"),
        &[
            script.to_str().unwrap(),
            &url,
            "/torque",
            &SECONDS.to_string(),
        ],
    );
    chain
        .tap
        .poll_until(Duration::from_secs(60), |_| !client.is_running());
    chain.tap.poll_for(Duration::from_millis(100));
    assert!(
        client.wait(Duration::from_secs(5)).success(),
        "the client failed: {}",
        client.stderr_text()
    );

    let output = client.stdout_text();
    let mut lines = output.lines();
    let advertised: serde_json::Value =
        serde_json::from_str(lines.next().expect("the schema line")).unwrap();
    let channel = &advertised["schema"];
    assert_eq!(channel["encoding"], "json");
    assert_eq!(channel["schemaEncoding"], "jsonschema");
    let schema: serde_json::Value =
        serde_json::from_str(channel["schema"].as_str().expect("schema text")).unwrap();
    for field in ["seq", "t_s", "net_torque_nm", "status", "activations"] {
        assert!(
            schema["properties"].get(field).is_some(),
            "schema lacks {field}"
        );
    }

    let messages: Vec<serde_json::Value> = lines
        .filter(|l| !l.is_empty())
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect();
    let seqs: Vec<u64> = messages
        .iter()
        .map(|m| m["seq"].as_u64().unwrap())
        .collect();
    let (first, last) = (seqs[0], *seqs.last().unwrap());
    let span = (last - first + 1) as f64;
    // 3 s of 1 kHz; a stalled start may shorten the window, never below 2 s.
    assert!(span > 2000.0, "{span} samples spanned");
    let decoded = seqs.len() as f64 / span;
    assert!(
        decoded >= 0.99,
        "decoded {:.2} % of the span",
        100.0 * decoded
    );
    let mut valid = 0;
    for m in &messages {
        let seq = m["seq"].as_u64().unwrap();
        let s = chain
            .tapped(seq)
            .unwrap_or_else(|| panic!("seq {seq}: sent, never tapped"));
        // Exact: f64 round-trips through JSON's shortest representation.
        assert_eq!(m["net_torque_nm"].as_f64(), Some(s.torque_nm), "seq {seq}");
        assert_eq!(m["status"].as_u64(), Some(u64::from(s.status)), "seq {seq}");
        assert_eq!(m["t_s"].as_f64(), Some(s.t_ns as f64 * 1e-9), "seq {seq}");
        valid += usize::from(s.is_valid());
    }
    eprintln!(
        "foxglove: {} of {span} samples decoded, {valid} VALID",
        messages.len()
    );
    assert!(
        valid > messages.len() / 4,
        "only {valid} VALID: compared little"
    );
}
