//! The pipeline as the live node drives it, fed frame by frame: a clean stream turns VALID after
//! its warm-up, and a frame past the contract ends the stream as a fault (issue 15 #9). The
//! pipeline is built from the default configuration through `config::design`, as `run` builds it.

use rt_node::config::{design, Config};
use rt_node::messages::{status, EmgFrame, JointState, TorqueSample, MAX_CHANNELS};
use rt_node::pipeline::Pipeline;

const RATE_HZ: f32 = 2000.0;
const T0_NS: u64 = 1_000_000_000;

/// One tick's frame (two samples at 2 kHz) of a 100 Hz sine on every channel, and the joint
/// state of the same tick.
fn tick_inputs(tick: u64) -> (EmgFrame, JointState) {
    let mut frame = EmgFrame {
        seq: tick,
        t_ns: T0_NS + tick * 1_000_000,
        sample_rate_hz: RATE_HZ,
        n_channels: 6,
        n_samples: 2,
        ..EmgFrame::default()
    };
    for s in 0..2 {
        let t = (tick * 2 + s) as f64 / f64::from(RATE_HZ);
        for c in 0..6 {
            frame.samples[s as usize * MAX_CHANNELS + c] =
                (5e-4 * (2.0 * std::f64::consts::PI * 100.0 * t).sin()) as f32;
        }
    }
    let joint = JointState {
        seq: tick,
        t_ns: frame.t_ns,
        angle_rad: 1.0,
        velocity_rad_s: 0.0,
    };
    (frame, joint)
}

/// Feeds ticks `ticks` as the live node would (arrival = the tick's own time) and returns
/// the sample published at the last one.
fn run(pipeline: &mut Pipeline, ticks: std::ops::Range<u64>) -> TorqueSample {
    let mut out = TorqueSample::default();
    for tick in ticks {
        let (frame, joint) = tick_inputs(tick);
        pipeline.push_joint_state(&joint, frame.t_ns);
        pipeline.push_frame(&frame, frame.t_ns, |_| {});
        out = TorqueSample::default();
        pipeline.sample_at(pipeline.latest(), frame.t_ns, &mut out);
    }
    out
}

fn pipeline() -> Pipeline {
    let settings = design::pipeline_settings(&Config::default()).unwrap();
    Pipeline::new(&settings, f64::from(RATE_HZ)).unwrap()
}

#[test]
fn a_clean_stream_is_valid_after_its_warm_up() {
    let out = run(&mut pipeline(), 0..400);
    assert_eq!(
        out.status & status::VALID,
        status::VALID,
        "{:#x}",
        out.status
    );
}

/// Issue 15 #9: `n_samples` above 32 was clamped to 32 and the stream went on VALID, its time
/// running at the wrong speed. A frame that breaks the contract is a fault: the stream stops
/// (EMG_STALE, CHANNEL_FAULT) and a clean frame after it starts a new one, with WARMUP.
#[test]
fn a_frame_past_the_contract_ends_the_stream_as_a_fault() {
    for (n_samples, n_channels) in [(40, 6), (u32::MAX, 6), (2, 17)] {
        let mut p = pipeline();
        run(&mut p, 0..400);
        let (mut bad, _) = tick_inputs(400);
        bad.n_samples = n_samples;
        bad.n_channels = n_channels;
        p.push_frame(&bad, bad.t_ns, |_| {});
        let mut out = TorqueSample::default();
        p.sample_at(p.latest(), bad.t_ns, &mut out);
        assert_eq!(out.status & status::VALID, 0, "{n_samples}×{n_channels}");
        assert_ne!(out.status & status::CHANNEL_FAULT, 0, "{:#x}", out.status);
        assert_eq!(out.torque_nm, 0.0);
        let after = run(&mut p, 401..402);
        assert_ne!(after.status & status::WARMUP, 0, "{:#x}", after.status);
        assert_eq!(
            after.status & status::CHANNEL_FAULT,
            0,
            "{:#x}",
            after.status
        );
    }
}
