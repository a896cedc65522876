//! The pipeline fed as the live node feeds it, for the `pipeline_*` tests: one frame per tick,
//! arriving at the tick's own time, with the joint state of the same tick.

use rt_node::config::{design, Config};
use rt_node::messages::{EmgFrame, JointState, TorqueSample, MAX_CHANNELS};
use rt_node::pipeline::Pipeline;

pub const RATE_HZ: f32 = 2000.0;
/// Stream time of tick 0.
pub const T0_NS: u64 = 1_000_000_000;

/// One tick's frame (two samples at 2 kHz) of a 100 Hz sine on six channels, and the joint
/// state of the same tick at 1 rad.
pub fn tick_inputs(tick: u64) -> (EmgFrame, JointState) {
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

/// Feeds one tick's inputs (arrival = the tick's own time) and returns the sample published.
pub fn step(pipeline: &mut Pipeline, frame: &EmgFrame, joint: &JointState) -> TorqueSample {
    pipeline.push_joint_state(joint, frame.t_ns);
    pipeline.push_frame(frame, frame.t_ns, |_| {});
    let mut out = TorqueSample::default();
    pipeline.sample_at(pipeline.latest(), frame.t_ns, &mut out);
    out
}

/// The pipeline of the default configuration, built as `run` builds it.
pub fn default_pipeline() -> Pipeline {
    let settings = design::pipeline_settings(&Config::default()).unwrap();
    Pipeline::new(&settings, f64::from(RATE_HZ)).unwrap()
}
