//! `rt-node demo`: the whole chain on one machine with nothing but this binary. It stands in
//! for three terminals: `rt-node run`, `rt-node replay --loop` of the bundled recording
//! (`crates/rt-node/data/demo_flexion.csv`, made by `rt-node synth`), and a controller
//! subscribed to the torque, which this process plays. Services get a per-run suffix, so the
//! demo never meets a real node.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use anyhow::Context;

use crate::child::{OwnedChild, TERMINATE_GRACE};
use crate::cli::DemoArgs;
use crate::ipc::{create_node, InputSubscriber, ServiceSettings};
use crate::messages::{status, status_names, TorqueSample};
use crate::rt::clock::{deadline_ns, monotonic_now_ns};
use crate::shutdown;

/// The recording the demo replays, built into the binary.
const BUNDLED_RECORDING: &str = include_str!("../../data/demo_flexion.csv");

pub fn run(args: DemoArgs) -> anyhow::Result<()> {
    let dir = std::env::temp_dir().join(format!("rt-node-demo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let result = run_in(&dir, args.seconds);
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn run_in(dir: &Path, seconds: f64) -> anyhow::Result<()> {
    let recording = dir.join("demo_flexion.csv");
    std::fs::write(&recording, BUNDLED_RECORDING)
        .with_context(|| format!("{}: cannot write", recording.display()))?;
    let suffix = std::process::id();
    let torque_service = format!("demo{suffix}/elbow/torque");
    let config = dir.join("demo.toml");
    std::fs::write(
        &config,
        format!(
            "[services]\nemg = \"demo{suffix}/emg/raw\"\njoint_state = \"demo{suffix}/elbow/joint_state\"\ntorque = \"{torque_service}\"\n"
        ),
    )
    .with_context(|| format!("{}: cannot write", config.display()))?;

    let (node, _) = create_node("rt-node-demo")?;
    let torque =
        InputSubscriber::<TorqueSample>::create(&node, &torque_service, &ServiceSettings::TORQUE)?;
    shutdown::install()?;
    let exe = std::env::current_exe().context("cannot find this executable")?;
    let log = dir.join("children.log");
    let mut children = Children::new(&log)?;
    children.spawn(Command::new(&exe).arg("run").arg("--config").arg(&config))?;
    std::thread::sleep(Duration::from_millis(200));
    children.spawn(
        Command::new(&exe)
            .args(["replay", "--loop", "--input"])
            .arg(&recording)
            .arg("--config")
            .arg(&config),
    )?;
    println!(
        "demo: rt-node run + rt-node replay --loop demo_flexion.csv + this subscriber on {torque_service}"
    );
    println!("  time | samples/s | valid % | latency p50 us | torque N·m (min..max) | status");

    let start_ns = monotonic_now_ns();
    let end_ns = deadline_ns(start_ns, seconds);
    let mut second = Second::default();
    let mut total = Summary::default();
    let mut next_print_ns = start_ns + 1_000_000_000;
    while !shutdown::requested() && monotonic_now_ns() < end_ns {
        torque.receive_each(|s| {
            let latency_ns = monotonic_now_ns().saturating_sub(s.t_ns);
            second.add(s, latency_ns);
            total.add(s);
        });
        let now = monotonic_now_ns();
        if now >= next_print_ns {
            second.print((now - start_ns) as f64 / 1e9);
            second = Second::default();
            next_print_ns += 1_000_000_000;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    children.stop();
    total.print(seconds);
    if total.count == 0 {
        eprint!("{}", std::fs::read_to_string(&log).unwrap_or_default());
        anyhow::bail!("no torque sample arrived: the node's and the replay's messages are above");
    }
    Ok(())
}

/// What arrived in the current second.
#[derive(Default)]
struct Second {
    latencies_ns: Vec<u64>,
    valid: usize,
    torque_min: f64,
    torque_max: f64,
    last_status: u32,
}

impl Second {
    fn add(&mut self, s: &TorqueSample, latency_ns: u64) {
        if self.latencies_ns.is_empty() {
            self.torque_min = f64::INFINITY;
            self.torque_max = f64::NEG_INFINITY;
        }
        self.latencies_ns.push(latency_ns);
        if s.status & status::VALID != 0 {
            self.valid += 1;
            self.torque_min = self.torque_min.min(s.torque_nm);
            self.torque_max = self.torque_max.max(s.torque_nm);
        }
        self.last_status = s.status;
    }

    fn print(&mut self, t_s: f64) {
        let n = self.latencies_ns.len();
        self.latencies_ns.sort_unstable();
        let p50_us = self
            .latencies_ns
            .get(n / 2)
            .map_or(0.0, |&l| l as f64 / 1e3);
        let range = if self.valid > 0 {
            format!("{:6.2} .. {:6.2}", self.torque_min, self.torque_max)
        } else {
            "     -            ".to_owned()
        };
        println!(
            "{t_s:5.1}s | {n:9} | {:6.1}  | {p50_us:14.1} | {range:21} | {}",
            100.0 * self.valid as f64 / n.max(1) as f64,
            status_names(self.last_status)
        );
    }
}

/// The whole run.
#[derive(Default)]
struct Summary {
    count: u64,
    valid: u64,
    first_seq: Option<u64>,
    last_seq: u64,
    gaps: u64,
}

impl Summary {
    fn add(&mut self, s: &TorqueSample) {
        if self.first_seq.is_some() && s.seq != self.last_seq + 1 {
            self.gaps += 1;
        }
        self.first_seq.get_or_insert(s.seq);
        self.last_seq = s.seq;
        self.count += 1;
        self.valid += u64::from(s.status & status::VALID != 0);
    }

    fn print(&self, seconds: f64) {
        println!(
            "summary: {} samples in {seconds:.1} s ({:.0}/s), {} VALID, {} gaps in seq",
            self.count,
            self.count as f64 / seconds,
            self.valid,
            self.gaps
        );
    }
}

/// The node and the replay, their output in one log file (shown if the demo fails); stopped
/// with SIGTERM (a clean shutdown), last started first, when the demo ends or fails.
struct Children {
    log: std::fs::File,
    running: Vec<OwnedChild>,
}

impl Children {
    fn new(log: &Path) -> anyhow::Result<Self> {
        Ok(Self {
            log: std::fs::File::create(log)
                .with_context(|| format!("{}: cannot create", log.display()))?,
            running: Vec::new(),
        })
    }

    fn spawn(&mut self, command: &mut Command) -> anyhow::Result<()> {
        let child = OwnedChild::spawn(
            command
                .stdout(self.log.try_clone()?)
                .stderr(self.log.try_clone()?),
        )
        .context("cannot start a child rt-node")?;
        self.running.push(child);
        Ok(())
    }

    fn stop(&mut self) {
        for mut child in self.running.drain(..).rev() {
            let _ = child.terminate(TERMINATE_GRACE);
        }
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        self.stop();
    }
}
