//! Issue 14, item 2 and acceptance 5: the monitor's page and its WebSocket. The points are the
//! node's samples (every tenth, status bits OR-ed over the ten), the hello names every status
//! bit, the quality table covers every channel; and the server survives what browsers do to
//! it: a disconnect mid-frame, 20 at once, a flood of messages, clients that never read.

mod support;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use rt_node::messages::status_names;
use support::page_client::{
    connect, connect_with_small_receive_buffer, http_get, of_type, read_for,
};
use support::MonitorChain;
use tokio_tungstenite::tungstenite::Message;

fn start(name: &str) -> (MonitorChain, String) {
    let chain = MonitorChain::start(name, &["--http", "127.0.0.1:0"]);
    let address = chain.printed_address("page http://");
    (chain, address)
}

#[test]
fn the_page_is_served_and_its_points_are_the_nodes_samples() {
    support::watchdog(180);
    let _serial = support::serial();
    let (mut chain, address) = start("monitor-web");

    let (status, page) = http_get(&address, "/");
    assert_eq!(status, "HTTP/1.1 200 OK");
    assert!(
        page.contains("<canvas") && page.contains("monitor.js"),
        "{page}"
    );
    let (status, script) = http_get(&address, "/monitor.js");
    assert_eq!(status, "HTTP/1.1 200 OK");
    assert!(script.contains("new WebSocket"), "the page's own script");
    assert_eq!(http_get(&address, "/nothing").0, "HTTP/1.1 404 Not Found");

    // Warm-up and the first stream are over after a second of replay; the tap is drained
    // meanwhile, here, while a thread reads the page's WebSocket.
    let reader = std::thread::spawn(move || {
        let mut socket = connect(&address);
        read_for(&mut socket, Duration::from_millis(1500));
        read_for(&mut socket, Duration::from_secs(3))
    });
    chain
        .tap
        .poll_until(Duration::from_secs(30), |_| reader.is_finished());
    let messages = reader.join().unwrap();
    chain.tap.poll_for(Duration::from_millis(100));

    let points: Vec<_> = of_type(&messages, "point").collect();
    // 3 s at 100 points/s; a stalled machine may deliver fewer in the window, never many fewer.
    assert!(points.len() > 150, "{} points in 3 s", points.len());
    for pair in points.windows(2) {
        assert_eq!(
            pair[1]["seq"].as_u64().unwrap(),
            pair[0]["seq"].as_u64().unwrap() + 10,
            "one point per 10 samples, none skipped"
        );
    }
    let mut valid = 0;
    for p in &points {
        let seq = p["seq"].as_u64().unwrap();
        let s = *chain
            .tapped(seq)
            .unwrap_or_else(|| panic!("seq {seq}: not tapped"));
        // Exact: f64 round-trips through serde_json.
        assert_eq!(p["net_nm"].as_f64(), Some(s.torque_nm), "seq {seq}");
        assert_eq!(p["flexor_nm"].as_f64(), Some(s.flexor_nm), "seq {seq}");
        assert_eq!(
            p["angle_deg"].as_f64(),
            Some(s.angle_rad.to_degrees()),
            "seq {seq}"
        );
        assert_eq!(p["status"].as_u64(), Some(u64::from(s.status)), "seq {seq}");
        let any = (seq - 9..=seq)
            .map(|k| chain.tapped(k).expect("the point's samples").status)
            .fold(0, |a, b| a | b);
        assert_eq!(p["status_any"].as_u64(), Some(u64::from(any)), "seq {seq}");
        assert_eq!(
            p["envelopes_v"].as_array().unwrap().len(),
            6,
            "six channels"
        );
        valid += usize::from(s.is_valid());
    }
    assert!(
        valid > points.len() / 4,
        "only {valid} VALID points: compared little"
    );

    let quality: Vec<_> = of_type(&messages, "quality").collect();
    // Four tables a second.
    assert!(
        quality.len() >= 8,
        "{} quality tables in 3 s",
        quality.len()
    );
    let rows = quality.last().unwrap()["channels"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    for row in rows {
        assert!(row["rest_rms_v"].as_f64().unwrap() > 0.0, "{row}");
        let share = row["mains_share"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&share), "{row}");
        assert!(row["mvc_ratio"].as_f64().unwrap() >= 0.0, "{row}");
    }
}

#[test]
fn the_hello_names_every_status_bit_and_the_channels_muscles() {
    support::watchdog(180);
    let _serial = support::serial();
    let (_chain, address) = start("monitor-hello");
    let mut socket = connect(&address);
    let hello = read_for(&mut socket, Duration::from_millis(300))
        .into_iter()
        .next()
        .expect("a first message");
    assert_eq!(hello["type"], "hello");
    let bits = hello["status_bits"].as_array().unwrap();
    for bit in bits {
        let (value, name) = (bit[0].as_u64().unwrap() as u32, bit[1].as_str().unwrap());
        assert_eq!(status_names(value), name);
    }
    let all: u32 = bits.iter().map(|b| b[0].as_u64().unwrap() as u32).sum();
    assert_eq!(status_names(all).split('|').count(), bits.len());
    assert!(
        bits.iter().any(|b| b[1] == "EMG_STALE") && bits.iter().any(|b| b[1] == "CHANNEL_FAULT")
    );
    assert_eq!(
        hello["channel_muscles"][3][0], "BIClong",
        "the default channel map"
    );
}

/// RSS of a process, bytes.
fn resident_bytes(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("proc status");
    let kib: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmRSS");
    kib * 1024
}

#[test]
fn the_server_survives_broken_many_flooding_and_slow_clients_in_bounded_memory() {
    support::watchdog(240);
    let _serial = support::serial();
    let (mut chain, address) = start("monitor-limits");
    let pid = chain.monitor.pid();
    // Past start-up (runtime, first stream) before the baseline is taken.
    read_for(&mut connect(&address), Duration::from_secs(1));
    let rss_before = resident_bytes(pid);
    let started = Instant::now();
    let step = |what: &str| eprintln!("{:6.2} s: {what}", started.elapsed().as_secs_f64());

    // Clients that never read: the server must drop them, not buffer for them.
    let slow: Vec<TcpStream> = (0..3)
        .map(|_| {
            let mut socket = connect_with_small_receive_buffer(&address);
            socket.read().expect("the hello");
            socket.into_inner()
        })
        .collect();

    step("slow clients connected");
    // Disconnects mid-frame: half a request head; a frame header promising 1000 bytes, then 10.
    let mut half_request = TcpStream::connect(&address).unwrap();
    half_request
        .write_all(b"GET /ws HTTP/1.1\r\nHost: x\r\nUpgr")
        .unwrap();
    drop(half_request);
    let mut half_frame = connect(&address).into_inner();
    half_frame
        .write_all(&[
            0x81, 0xFE, 0x03, 0xE8, 1, 2, 3, 4, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9,
        ])
        .unwrap();
    drop(half_frame);
    // Disconnects while the server is writing: gone with data unread (a reset).
    for _ in 0..5 {
        let mut socket = connect(&address);
        socket.read().expect("the hello");
        drop(socket);
    }

    step("broken clients gone");
    // A flood: 20 000 messages as fast as the socket takes them, then one past the 64 KiB
    // limit, which closes that connection.
    let flood_address = address.clone();
    let flood = std::thread::spawn(move || {
        let mut socket = connect(&flood_address);
        for k in 0..20_000 {
            if socket
                .send(Message::text(format!("flood {k} {}", "x".repeat(200))))
                .is_err()
            {
                return false;
            }
        }
        let _ = socket.send(Message::text("y".repeat(100 * 1024)));
        // The server closes: reading ends with an error or a close frame within the timeout.
        let end = Instant::now() + Duration::from_secs(20);
        while Instant::now() < end {
            match socket.read() {
                Ok(Message::Close(_)) | Err(_) => return true,
                Ok(_) => {}
            }
        }
        false
    });

    // 20 browsers at once, each reading for 2 s.
    let readers: Vec<_> = (0..20)
        .map(|_| {
            let address = address.clone();
            std::thread::spawn(move || {
                let messages = read_for(&mut connect(&address), Duration::from_secs(2));
                of_type(&messages, "point").count()
            })
        })
        .collect();
    for reader in readers {
        let points = reader.join().unwrap();
        // 200 points in 2 s; half leaves room for a stalled, shared machine.
        assert!(points > 100, "a reader of 20 got {points} points in 2 s");
    }
    assert!(
        flood.join().unwrap(),
        "the oversize message did not end the flooding client"
    );

    step("flood done");
    // The slow clients are dropped: their sockets end after what the kernel had buffered (the
    // server's 128 KiB send buffer and the client's few KiB of window); what tungstenite had
    // not written yet goes with the connection.
    // Left unread long enough to fill those buffers at ~50 kB/s and then lag 256 messages or
    // stall a send for 2 s: 12 s is twice that.
    std::thread::sleep(Duration::from_secs(12).saturating_sub(started.elapsed()));
    for (k, mut stream) in slow.into_iter().enumerate() {
        stream
            .set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
        let (mut held, mut ended) = (0, false);
        let deadline = Instant::now() + Duration::from_secs(5);
        let mut buffer = [0u8; 16 * 1024];
        while !ended && Instant::now() < deadline {
            match stream.read(&mut buffer) {
                Ok(0) => ended = true,
                Ok(n) => held += n,
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => ended = true,
                Err(_) => {}
            }
        }
        assert!(ended, "slow client {k}: not dropped ({held} bytes read)");
        // Those buffers, with room to spare: an unbounded queue would deliver all 12 s of
        // messages, 600 kB and more.
        assert!(held < 256 << 10, "slow client {k} held {held} bytes");
    }
    step("slow clients dropped");
    // Still serving, and memory did not grow with what the clients did: the bound is generous
    // for the allocator's arenas of 30 client tasks, far below 30 unbounded queues.
    assert!(
        chain.monitor.is_running(),
        "the monitor died:\n{}",
        chain.monitor.stderr_text()
    );
    let late = read_for(&mut connect(&address), Duration::from_secs(1));
    assert!(
        of_type(&late, "point").count() > 50,
        "no points after the storm"
    );
    let grown = resident_bytes(pid).saturating_sub(rss_before);
    assert!(
        grown < 64 << 20,
        "the monitor's RSS grew by {} MiB",
        grown >> 20
    );
}
