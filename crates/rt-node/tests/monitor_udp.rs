//! Issue 14, acceptance 3: `rt-node monitor --udp` sends every torque sample of the live node as
//! one JSON datagram (interfaces.md: `seq`, `t_s`, `net_torque_nm`, `status`, `activations` by
//! muscle name), equal to what an iceoryx2 subscriber of the test receives.

mod support;

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use support::{MonitorChain, MUSCLES};

/// Datagrams compared: two seconds of the node's output.
const DATAGRAMS: usize = 2000;

#[test]
fn udp_datagrams_are_every_torque_sample_as_json() {
    support::watchdog(120);
    let _serial = support::serial();
    let socket = UdpSocket::bind("127.0.0.1:0").expect("bind");
    socket
        .set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let target = socket.local_addr().unwrap().to_string();
    let mut chain =
        MonitorChain::start("monitor-udp", &["--udp", &target, "--http", "127.0.0.1:0"]);

    // The tap is drained between datagrams; both queues outlast any stall of the loop.
    let mut datagrams: Vec<serde_json::Value> = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut buffer = [0u8; 2048];
    while datagrams.len() < DATAGRAMS && Instant::now() < deadline {
        chain.tap.poll();
        if let Ok(n) = socket.recv(&mut buffer) {
            let text = std::str::from_utf8(&buffer[..n]).expect("UTF-8");
            datagrams.push(serde_json::from_str(text).unwrap_or_else(|e| panic!("{text}: {e}")));
        }
    }
    chain.tap.poll_for(Duration::from_millis(100));
    assert_eq!(
        datagrams.len(),
        DATAGRAMS,
        "datagrams within 60 s; monitor:\n{}",
        chain.monitor.stderr_text()
    );

    let (mut valid, mut with_muscles) = (0, 0);
    for pair in datagrams.windows(2) {
        assert_eq!(
            pair[1]["seq"].as_u64(),
            pair[0]["seq"].as_u64().map(|s| s + 1),
            "every sample is sent, in order"
        );
    }
    for d in &datagrams {
        let seq = d["seq"].as_u64().expect("seq");
        let s = chain
            .tapped(seq)
            .unwrap_or_else(|| panic!("seq {seq}: sent by the monitor, never seen by the tap"));
        // Exact: f64 round-trips through serde_json's shortest representation, and each
        // activation was written as the f32 it is.
        assert_eq!(d["t_s"].as_f64(), Some(s.t_ns as f64 * 1e-9), "seq {seq}");
        assert_eq!(d["net_torque_nm"].as_f64(), Some(s.torque_nm), "seq {seq}");
        assert_eq!(d["flexor_nm"].as_f64(), Some(s.flexor_nm), "seq {seq}");
        assert_eq!(d["extensor_nm"].as_f64(), Some(s.extensor_nm), "seq {seq}");
        assert_eq!(
            d["angle_deg"].as_f64(),
            Some(s.angle_rad.to_degrees()),
            "seq {seq}"
        );
        assert_eq!(d["status"].as_u64(), Some(u64::from(s.status)), "seq {seq}");
        // Before the first EMG stream the node reports no muscle; after it, all six.
        let activations = d["activations"].as_object().expect("activations");
        assert_eq!(activations.len(), s.muscles_in_use(), "seq {seq}");
        for (m, name) in MUSCLES.iter().enumerate().take(s.muscles_in_use()) {
            let sent = activations[*name].as_f64().expect(name) as f32;
            assert_eq!(sent, s.activation[m], "seq {seq} {name}");
        }
        with_muscles += usize::from(s.muscles_in_use() == MUSCLES.len());
        valid += usize::from(s.is_valid());
    }
    assert!(
        with_muscles > DATAGRAMS / 4,
        "only {with_muscles} samples name the muscles"
    );
    // The replay loops the bundled recording: most of two seconds is VALID, so the torques
    // compared are not all the fail-safe 0.
    assert!(
        valid > DATAGRAMS / 4,
        "only {valid} VALID samples of {DATAGRAMS}: the test compared little"
    );
}
