//! Issue 14, item 5: `rt-node monitor --input F` shows a recording through `offline`'s
//! pipeline: every sample the monitor sends (here over UDP, what the page gets too, 10:1) is
//! `offline`'s row of the same tick, bit for bit.

mod support;

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use support::{demo_recording, TestEnv};

#[test]
fn a_recording_replayed_into_the_monitor_is_offlines_torque() {
    support::watchdog(120);
    let _serial = support::serial();
    let mut env = TestEnv::new("monitor-input");
    let input = demo_recording();
    let offline = env.offline(&input, "monitor-input");
    let socket = UdpSocket::bind("127.0.0.1:0").expect("bind");
    socket
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let target = socket.local_addr().unwrap().to_string();
    // Ten times real time: the 4 s recording in 0.4 s.
    let mut monitor = env.spawn(
        "monitor",
        &[
            "monitor",
            "--input",
            input.to_str().unwrap(),
            "--speed",
            "10",
            "--http",
            "127.0.0.1:0",
            "--udp",
            &target,
        ],
    );
    let mut datagrams: Vec<serde_json::Value> = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut buffer = [0u8; 2048];
    while datagrams.len() < offline.len() && Instant::now() < deadline {
        if let Ok(n) = socket.recv(&mut buffer) {
            datagrams.push(serde_json::from_slice(&buffer[..n]).expect("JSON"));
        }
    }
    assert!(
        monitor.is_running(),
        "the monitor ended: {}",
        monitor.stderr_text()
    );
    monitor.signal(libc::SIGTERM);
    assert!(monitor.wait(Duration::from_secs(10)).success());
    assert_eq!(
        datagrams.len(),
        offline.len(),
        "one datagram per tick of offline"
    );
    for d in &datagrams {
        let tick = d["seq"].as_u64().unwrap() as usize;
        let row = &offline[tick];
        assert_eq!(
            d["net_torque_nm"].as_f64(),
            Some(row.net_torque_nm),
            "tick {tick}"
        );
        assert_eq!(
            d["status"].as_u64(),
            Some(u64::from(row.status)),
            "tick {tick}"
        );
        assert_eq!(
            d["angle_deg"].as_f64(),
            Some(row.elbow_angle_deg),
            "tick {tick}"
        );
    }
    assert!(monitor.stdout_text().contains("monitor: end of"));
}

#[test]
fn a_speed_without_an_input_or_out_of_range_is_one_line_and_exit_2() {
    let mut env = TestEnv::new("monitor-speed");
    for args in [
        vec!["monitor", "--speed", "2"],
        vec!["monitor", "--input", "x.csv", "--speed", "0"],
        vec!["monitor", "--udp", "no-such-host-name.invalid:1"],
    ] {
        let mut proc = env.spawn("bad", &args);
        let status = proc.wait(Duration::from_secs(30));
        assert_eq!(status.code(), Some(2), "{args:?}");
        assert_eq!(
            proc.stderr_text().trim().lines().count(),
            1,
            "{args:?}: {}",
            proc.stderr_text()
        );
    }
}
