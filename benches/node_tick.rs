//! Cost of one node tick without the IPC: what the real-time thread computes per 1 ms, i.e.
//! `LiveNode`'s three callbacks for one joint state and one 2 kHz EmgFrame of 6 channels
//! (2 samples each), with the default configuration (arm26, compliant tendon). This is the
//! "compute per tick" of issue 5 (target ≤ 2 µs); `rt-node bench-latency` measures the same
//! callbacks inside the running loop, where the machine's noise adds to it.
//!
//! Two rows: `hot`, ticks back to back (caches and branch predictors warm), and
//! `after_sleep`, each tick timed after a 0.9 ms sleep as in the real loop, where the core may
//! have run something else or idled meanwhile; the gap between them is what the real loop
//! pays for waking up.
//!
//! Run: `cargo bench --bench node_tick`.

use std::time::{Duration, Instant};

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rt_node::config::design;
use rt_node::config::Config;
use rt_node::messages::{status, EmgFrame, JointState, TorqueSample};
use rt_node::pipeline::live::LiveNode;
use rt_node::rt::{TickHandler, TickInfo};

const RATE_HZ: u32 = 2000;
const CHANNELS: usize = 6;
const SAMPLES_PER_TICK: usize = RATE_HZ as usize / 1000;
const NS_PER_MS: u64 = 1_000_000;

/// Feeds tick after tick of one continuous stream: stamps and `seq` advance, so the pipeline
/// never restarts its stream, as in service.
struct Feeder {
    frame: EmgFrame,
    tick: u64,
}

impl Feeder {
    fn new() -> Self {
        let mut frame = EmgFrame::zeroed();
        frame.sample_rate_hz = RATE_HZ as f32;
        frame.n_channels = CHANNELS as u32;
        frame.n_samples = SAMPLES_PER_TICK as u32;
        Self { frame, tick: 0 }
    }

    fn step(&mut self, node: &mut LiveNode, out: &mut TorqueSample) {
        let k = self.tick;
        let t_ns = k * NS_PER_MS;
        // Deterministic pseudo-noise of a few hundred µV, modulated slowly, per channel.
        for s in 0..SAMPLES_PER_TICK {
            for c in 0..CHANNELS {
                let n = (k as usize * SAMPLES_PER_TICK + s) * CHANNELS + c;
                let carrier = ((n as f32) * 0.618_034).fract() - 0.5;
                let envelope = 1.0 + 0.8 * ((k as f32) * 0.003 + c as f32).sin();
                self.frame.set_sample(s, c, 1e-3 * envelope * carrier);
            }
        }
        self.frame.seq = k;
        self.frame.t_ns = t_ns;
        let angle_rad = (45.0 + 45.0 * ((k as f64) * 0.002).sin()).to_radians();
        node.on_joint_state(&JointState {
            seq: k,
            t_ns,
            angle_rad,
            velocity_rad_s: 0.0,
        });
        node.on_emg_frame(&self.frame);
        let info = TickInfo {
            seq: k,
            scheduled_ns: t_ns,
            woke_ns: t_ns,
            emg_frames: 1,
            joint_states: 1,
            missed_before: 0,
            emg_over_budget: false,
        };
        *out = TorqueSample {
            seq: k,
            t_ns,
            ..TorqueSample::default()
        };
        node.on_tick(&info, None, out);
        self.tick += 1;
    }
}

/// A node past its warm-up, so the timed ticks are the ones a controller uses.
fn warm_node() -> (LiveNode, Feeder) {
    let config = Config::default();
    let settings = design::pipeline_settings(&config).expect("default config");
    let mut node = LiveNode::new(&settings).expect("default config");
    let mut feeder = Feeder::new();
    let mut out = TorqueSample::default();
    for _ in 0..500 {
        feeder.step(&mut node, &mut out);
    }
    assert_eq!(
        out.status & status::VALID,
        status::VALID,
        "the timed ticks must be VALID ones, status {:#x}",
        out.status
    );
    (node, feeder)
}

fn bench_node_tick(c: &mut Criterion) {
    let (mut node, mut feeder) = warm_node();
    let mut out = TorqueSample::default();
    c.bench_function("node_tick/hot", |b| {
        b.iter(|| {
            feeder.step(&mut node, &mut out);
            black_box(out.torque_nm)
        })
    });
    c.bench_function("node_tick/after_sleep", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                std::thread::sleep(Duration::from_micros(900));
                let start = Instant::now();
                feeder.step(&mut node, &mut out);
                total += start.elapsed();
            }
            black_box(out.torque_nm);
            total
        })
    });
}

criterion_group!(benches, bench_node_tick);
criterion_main!(benches);
