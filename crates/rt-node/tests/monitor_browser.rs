//! Issue 14, acceptance 1: headless Debian Chromium opens the monitor's page while the demo
//! chain runs. What the page plotted (its `window.monitorView`) over 2 s equals the torque a
//! subscriber of the test received; killing the replay shows EMG_STALE on the page within
//! 100 ms of the node's flag; and the page's screenshot is saved as `docs/monitor.png`.

mod support;

use std::net::TcpListener;
use std::path::Path;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use rt_node::messages::status;
use rt_node::rt::clock::monotonic_now_ns;
use support::webdriver::{browser, chromium_args, Session};
use support::{wait_for, MonitorChain};

/// The bound from the node's EMG_STALE to the page's.
const STALE_SHOWN_WITHIN_MS: f64 = 100.0;

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port()
}

fn wall_ms() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
        * 1e3
}

#[test]
fn chromium_plots_the_nodes_torque_and_shows_emg_stale_within_100_ms() {
    support::watchdog(240);
    let _serial = support::serial();
    let Some((chromium, chromedriver)) = browser() else {
        return;
    };
    let mut chain = MonitorChain::start("monitor-browser", &["--http", "127.0.0.1:0"]);
    let page = chain.printed_address("page http://");
    let driver_port = free_port();
    let _driver = chain.env.spawn_program(
        "chromedriver",
        &chromedriver,
        &[&format!("--port={driver_port}")],
    );
    let driver = format!("127.0.0.1:{driver_port}");
    assert!(
        wait_for(Duration::from_secs(20), || std::net::TcpStream::connect(
            &driver
        )
        .is_ok()),
        "chromedriver did not listen"
    );
    let profile = chain.env.path("chromium-profile");
    std::fs::create_dir_all(&profile).unwrap();
    let session = Session::start(&driver, &chromium, chromium_args(&profile));
    session.navigate(&format!("http://{page}/"));

    // 3 s of points in the page, the tap drained all along.
    let mut plotted = 0;
    let deadline = Instant::now() + Duration::from_secs(60);
    while plotted < 300 && Instant::now() < deadline {
        chain.tap.poll_for(Duration::from_millis(50));
        plotted = session
            .run("return window.monitorView.points.length;")
            .as_u64()
            .unwrap_or(0);
    }
    assert!(plotted >= 300, "the page plotted {plotted} points in 60 s");
    let points = session.run(
        "return window.monitorView.points.slice(-200).map(p => [p.seq, p.net_nm, p.flexor_nm, p.extensor_nm, p.angle_deg, p.status]);",
    );
    chain.tap.poll_for(Duration::from_millis(100));
    let points = points.as_array().expect("points");
    assert_eq!(points.len(), 200, "2 s of points");
    let mut valid = 0;
    for p in points {
        let seq = p[0].as_u64().unwrap();
        let s = chain
            .tapped(seq)
            .unwrap_or_else(|| panic!("seq {seq}: plotted, never tapped"));
        // Exact: the page parses the shortest representation of each f64 back to the same
        // double (display precision, 0.01 N·m, is far coarser).
        assert_eq!(p[1].as_f64(), Some(s.torque_nm), "seq {seq} net");
        assert_eq!(p[2].as_f64(), Some(s.flexor_nm), "seq {seq} flexor");
        assert_eq!(p[3].as_f64(), Some(s.extensor_nm), "seq {seq} extensor");
        assert_eq!(
            p[4].as_f64(),
            Some(s.angle_rad.to_degrees()),
            "seq {seq} angle"
        );
        assert_eq!(p[5].as_u64(), Some(u64::from(s.status)), "seq {seq} status");
        valid += usize::from(s.is_valid());
    }
    assert!(
        valid > 50,
        "only {valid} VALID points of 200: compared little"
    );

    let screenshot = session.screenshot();
    assert_eq!(&screenshot[1..4], b"PNG", "a PNG");
    let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/monitor.png");
    std::fs::write(&docs, &screenshot).expect("docs/monitor.png");

    // Kill the replay; the tap sees the node's first EMG_STALE sample, dated on the wall clock
    // (the page's Date.now()) from its CLOCK_MONOTONIC stamp.
    let killed_at_ms = wall_ms();
    chain.replay.as_mut().expect("the replay").kill();
    let mut node_stale_ms = None;
    let deadline = Instant::now() + Duration::from_secs(10);
    while node_stale_ms.is_none() && Instant::now() < deadline {
        chain.tap.poll();
        if let Some(s) = chain
            .tap
            .received
            .iter()
            .rev()
            .take_while(|s| s.status & status::EMG_STALE != 0)
            .last()
        {
            let age_ms = monotonic_now_ns().saturating_sub(s.t_ns) as f64 / 1e6;
            node_stale_ms = Some(wall_ms() - age_ms);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let node_stale_ms = node_stale_ms.expect("the node flagged EMG_STALE");
    let mut page_stale_ms = None;
    let deadline = Instant::now() + Duration::from_secs(10);
    while page_stale_ms.is_none() && Instant::now() < deadline {
        let log = session.run(&format!(
            "return window.monitorView.statusLog.filter(e => e.wallMs >= {} && (e.status & {}) !== 0).map(e => e.wallMs);",
            killed_at_ms.floor(),
            status::EMG_STALE
        ));
        page_stale_ms = log
            .as_array()
            .and_then(|l| l.first())
            .and_then(|v| v.as_f64());
    }
    let page_stale_ms = page_stale_ms.expect("the page showed EMG_STALE");
    let shown = session.run(
        "const s = document.querySelector('#status-strip [data-name=EMG_STALE]'); return s.classList.contains('on');",
    );
    assert_eq!(shown, true, "the strip's EMG_STALE is lit");
    let delay_ms = page_stale_ms - node_stale_ms;
    eprintln!("EMG_STALE: node at {node_stale_ms:.0} ms, page {delay_ms:.1} ms later");
    // Both on this machine's wall clock; Date.now() counts whole milliseconds.
    assert!(
        delay_ms <= STALE_SHOWN_WITHIN_MS,
        "the page showed EMG_STALE {delay_ms:.1} ms after the node"
    );
}
