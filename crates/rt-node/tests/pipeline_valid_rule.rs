//! Issue 15, acceptance 1: a property test of the one VALID rule (`pipeline::fail_safe`).
//!
//! Arbitrary sequences of EMG frames (clean, NaN/Inf or at the rail on a mapped channel, past
//! the contract, a foreign rate, empty, too few channels, a lost frame before, a stamp jump),
//! joint states (non-finite, out of range, too fast, on another clock) and idle spells drive the
//! pipeline as the live node drives it. After every event a sample is published, and the test
//! checks it against the rule, stated again here from the inputs the test made:
//! - a sample is produced, its torques finite; VALID clear ⇒ the torques are 0;
//! - VALID ⇒ EMG and joint state arrived within their timeouts; the last `W` frames (one
//!   warm-up's worth) were all clean and continuous: within the contract, every mapped sample
//!   finite and below the rail, the stream's rate, no `seq` gap, no stamp jump; the joint state
//!   the tick used was finite, in range, slower than the bound and on the EMG's clock; the
//!   torque is within the limit.
//!
//! The oracle is weaker than the pipeline (it need not predict every invalid sample), so VALID
//! ⇒ oracle is what can fail. The test also counts the VALID samples, so it is not vacuous.

use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, TestRunner};

use rt_node::config::design;
use rt_node::config::Config;
use rt_node::messages::{status, EmgFrame, JointState, TorqueSample, MAX_CHANNELS};
use rt_node::pipeline::Pipeline;

const RATE_HZ: f32 = 2000.0;
const NS_PER_MS: u64 = 1_000_000;
const T0_NS: u64 = 10_000 * NS_PER_MS;
/// `[limits] warmup_ms` of this test: short, so that arbitrary sequences often reach VALID.
const WARMUP_MS: u64 = 20;
/// Frames of one warm-up: each clean frame is 1 ms (two samples at 2 kHz).
const W: usize = WARMUP_MS as usize;
/// The six channels the default configuration maps.
const MAPPED: usize = 6;
/// The joint states the pipeline keeps (its `JOINT_HISTORY`).
const KEPT: usize = rt_node::pipeline::JOINT_HISTORY;

#[derive(Debug, Clone, Copy)]
enum FrameKind {
    Clean,
    /// `sample` 0 is the last of the tick this frame completes; 1 is the first of the next.
    NonFinite {
        channel: usize,
        sample: usize,
        value: f32,
    },
    AtRail {
        channel: usize,
        sample: usize,
        value: f32,
    },
    PastContract {
        n_samples: u32,
        n_channels: u32,
    },
    Rate(f32),
    Empty,
    FewChannels(u32),
    LostBefore(u64),
    /// The stamps jump to this far from the receiver's clock, ns.
    StampJump(i64),
}

#[derive(Debug, Clone, Copy)]
enum JointKind {
    Plausible(f64),
    Angle(f64),
    Velocity(f64),
    Stamp(i64),
}

#[derive(Debug, Clone, Copy)]
enum Event {
    /// One frame, 1 ms after the previous event, with or without a joint state just before.
    Frame(FrameKind, Option<JointKind>),
    /// Time passes without input.
    Idle(u64),
}

fn frame_kind() -> impl Strategy<Value = FrameKind> {
    prop_oneof![
        // Rare faults: each holds the stream off VALID for up to 0.2 s (the fault hold).
        800 => Just(FrameKind::Clean),
        1 => (0..MAPPED, 0..2usize, prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)])
            .prop_map(|(channel, sample, value)| FrameKind::NonFinite { channel, sample, value }),
        1 => (0..MAPPED, 0..2usize, prop_oneof![Just(1.0f32), Just(-1e30f32), Just(0.02f32)])
            .prop_map(|(channel, sample, value)| FrameKind::AtRail { channel, sample, value }),
        1 => prop_oneof![(33u32..=u32::MAX, Just(6u32)), (Just(2u32), 17u32..=u32::MAX)]
            .prop_map(|(n_samples, n_channels)| FrameKind::PastContract { n_samples, n_channels }),
        1 => prop_oneof![Just(4000.0f32), Just(0.0), Just(f32::NAN), Just(-2000.0), Just(1e9)]
            .prop_map(FrameKind::Rate),
        1 => Just(FrameKind::Empty),
        1 => (0u32..MAPPED as u32).prop_map(FrameKind::FewChannels),
        1 => (1u64..1000).prop_map(FrameKind::LostBefore),
        1 => (-45i64..=45).prop_map(|ms| FrameKind::StampJump(ms * NS_PER_MS as i64)),
    ]
}

fn joint_kind() -> impl Strategy<Value = JointKind> {
    prop_oneof![
        200 => (0.2f64..2.0).prop_map(JointKind::Plausible),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(17.45), Just(-1.0), Just(1e6)]
            .prop_map(JointKind::Angle),
        1 => prop_oneof![Just(f64::NAN), Just(1e3), Just(-40.0)].prop_map(JointKind::Velocity),
        1 => prop_oneof![
            Just(3_600_000_000_000i64),
            Just(-1_000_000_000),
            Just(200 * NS_PER_MS as i64),
            (-3i64..=3).prop_map(|ms| ms * NS_PER_MS as i64)
        ]
        .prop_map(JointKind::Stamp),
    ]
}

fn event() -> impl Strategy<Value = Event> {
    prop_oneof![
        300 => (frame_kind(), proptest::option::weighted(0.9, joint_kind()))
            .prop_map(|(f, j)| Event::Frame(f, j)),
        1 => (1u64..60).prop_map(Event::Idle),
    ]
}

/// A frame the test made, with what the oracle needs to know of it.
struct Pushed {
    arrival_ns: u64,
    clean: bool,
}

/// A joint state the test made, with its arrival.
#[derive(Clone, Copy)]
struct PushedJoint {
    state: JointState,
    arrival_ns: u64,
}

struct Limits {
    emg_timeout_ns: u64,
    angle_timeout_ns: u64,
    torque_limit_nm: f64,
    min_angle_rad: f64,
    max_angle_rad: f64,
    max_velocity_rad_s: f64,
    max_skew_ns: u64,
    rail_v: f32,
}

/// Drives one sequence; returns how many VALID samples it published, or the first breach.
fn run_sequence(config: &Config, limits: &Limits, events: &[Event]) -> Result<usize, String> {
    let mut pipeline = Pipeline::new(
        &design::pipeline_settings(config).unwrap(),
        f64::from(RATE_HZ),
    )
    .map_err(|e| e.to_string())?;
    let mut now = T0_NS;
    let mut seq = 0u64;
    let mut frames: Vec<Pushed> = Vec::new();
    let mut joints: Vec<PushedJoint> = Vec::new();
    // How many joint states had been pushed when the newest tick was computed: the tick knew
    // those (the last `KEPT` of them), not the ones pushed after it.
    let mut joints_known_at_tick = 0;
    // The stamp of the newest tick's newest EMG sample: the frame's first sample completes it.
    let mut tick_stamp_ns = 0;
    // The stamp of the last sample of the newest frame with samples.
    let mut last_sample_stamp_ns: Option<u64> = None;
    // The stream's stamps advance 1 ms per frame; a jump moves them on.
    let mut stamp = T0_NS;
    let mut valid = 0;
    // A bad sample in a frame's second half belongs to the tick the next frame completes.
    let mut bad_for_next_tick = false;
    // An empty frame carries no samples (it is no input of any tick) but takes a `seq`, so the
    // frame after it follows a gap.
    let mut gap_before_next = false;
    for (k, event) in events.iter().enumerate() {
        match *event {
            Event::Idle(ms) => {
                now += ms * NS_PER_MS;
                stamp += ms * NS_PER_MS;
            }
            Event::Frame(kind, joint) => {
                now += NS_PER_MS;
                stamp += NS_PER_MS;
                if let Some(joint) = joint {
                    let mut state = JointState {
                        seq: k as u64,
                        t_ns: stamp,
                        angle_rad: 1.0,
                        velocity_rad_s: 0.0,
                    };
                    match joint {
                        JointKind::Plausible(a) => state.angle_rad = a,
                        JointKind::Angle(a) => state.angle_rad = a,
                        JointKind::Velocity(v) => state.velocity_rad_s = v,
                        JointKind::Stamp(offset) => {
                            state.t_ns = stamp.saturating_add_signed(offset)
                        }
                    }
                    pipeline.push_joint_state(&state, now);
                    joints.push(PushedJoint {
                        state,
                        arrival_ns: now,
                    });
                }
                // A stamp within the EMG timeout of the previous frame's last sample continues
                // the stream (jitter in the stamps changes nothing); a larger jump is a break.
                let mut continuous = true;
                if let FrameKind::StampJump(ns) = kind {
                    let jumped = now.saturating_add_signed(ns);
                    continuous = last_sample_stamp_ns
                        .is_none_or(|last: u64| jumped.abs_diff(last) <= limits.emg_timeout_ns);
                    stamp = jumped;
                }
                if let FrameKind::LostBefore(n) = kind {
                    seq += n;
                }
                let mut frame = EmgFrame {
                    seq,
                    t_ns: stamp,
                    sample_rate_hz: RATE_HZ,
                    n_channels: MAPPED as u32,
                    n_samples: 2,
                    ..EmgFrame::zeroed()
                };
                seq += 1;
                for s in 0..2 {
                    for c in 0..MAPPED {
                        let phase = (2 * k + s) as f32 * 0.31 + c as f32;
                        frame.samples[s * MAX_CHANNELS + c] = 4e-4 * phase.sin();
                    }
                }
                match kind {
                    FrameKind::NonFinite {
                        channel,
                        sample,
                        value,
                    }
                    | FrameKind::AtRail {
                        channel,
                        sample,
                        value,
                    } => {
                        frame.samples[sample * MAX_CHANNELS + channel] = value;
                    }
                    FrameKind::PastContract {
                        n_samples,
                        n_channels,
                    } => {
                        frame.n_samples = n_samples;
                        frame.n_channels = n_channels;
                    }
                    FrameKind::Rate(rate) => frame.sample_rate_hz = rate,
                    FrameKind::Empty => frame.n_samples = 0,
                    FrameKind::FewChannels(n) => frame.n_channels = n,
                    _ => {}
                }
                let sane = |row: &[f32]| {
                    row[..MAPPED]
                        .iter()
                        .all(|x| x.is_finite() && x.abs() < limits.rail_v)
                };
                // The frame continues the stream and is within the contract; its samples are
                // judged one by one below.
                let continues = match kind {
                    FrameKind::Clean | FrameKind::NonFinite { .. } | FrameKind::AtRail { .. } => {
                        true
                    }
                    FrameKind::StampJump(_) => continuous,
                    _ => false,
                };
                pipeline.push_frame(&frame, now, |_| {
                    joints_known_at_tick = joints.len();
                    tick_stamp_ns = frame.t_ns;
                });
                if matches!(kind, FrameKind::Empty) {
                    gap_before_next = true;
                } else {
                    last_sample_stamp_ns = Some(frame.t_ns + NS_PER_MS / 2);
                    let follows_gap = std::mem::replace(&mut gap_before_next, false);
                    let clean = continues
                        && !follows_gap
                        && !bad_for_next_tick
                        && sane(&frame.samples[..MAX_CHANNELS]);
                    bad_for_next_tick = !sane(&frame.samples[MAX_CHANNELS..2 * MAX_CHANNELS]);
                    frames.push(Pushed {
                        arrival_ns: now,
                        clean,
                    });
                }
            }
        }
        let mut out = TorqueSample::default();
        pipeline.sample_at(pipeline.latest(), now, &mut out);
        let breach = |what: &str| {
            Err(format!(
                "event {k} ({event:?}): VALID but {what}; status {:#x}",
                out.status
            ))
        };

        let torques = [out.torque_nm, out.flexor_nm, out.extensor_nm];
        if !torques.iter().all(|t| t.is_finite()) {
            return Err(format!("event {k}: torques {torques:?}"));
        }
        if out.status & status::VALID == 0 {
            if torques != [0.0; 3] {
                return Err(format!("event {k}: VALID clear with torques {torques:?}"));
            }
            continue;
        }
        valid += 1;
        if out.torque_nm.abs() > limits.torque_limit_nm {
            return breach("the torque is beyond the limit");
        }
        let Some(last) = frames.last() else {
            return breach("no frame was ever pushed");
        };
        if now - last.arrival_ns > limits.emg_timeout_ns {
            return breach("the EMG is stale");
        }
        if frames.len() < W || !frames[frames.len() - W..].iter().all(|f| f.clean) {
            return breach("a frame of the last warm-up was not clean or not continuous");
        }
        let Some(newest_joint) = joints.last() else {
            return breach("no joint state was ever pushed");
        };
        if now - newest_joint.arrival_ns > limits.angle_timeout_ns {
            return breach("the joint state is stale");
        }
        // The joint state the tick used: the newest stamped at or before its newest EMG sample,
        // else the oldest.
        let known = &joints[joints_known_at_tick.saturating_sub(KEPT)..joints_known_at_tick];
        let Some(used) = known
            .iter()
            .rev()
            .find(|j| j.state.t_ns <= tick_stamp_ns)
            .or(known.first())
        else {
            return breach("its tick knew no joint state");
        };
        let j = used.state;
        if !(limits.min_angle_rad..=limits.max_angle_rad).contains(&j.angle_rad) {
            return breach("the angle used is out of range or not finite");
        }
        if !(0.0..=limits.max_velocity_rad_s).contains(&j.velocity_rad_s.abs()) {
            return breach("the velocity used is beyond the bound or not finite");
        }
        // The EMG's delay: the tick's newest sample (the frame's first: it completes the tick
        // at the frame's stamp) to its arrival.
        let emg_delay = i128::from(last.arrival_ns) - i128::from(tick_stamp_ns);
        let joint_delay = i128::from(used.arrival_ns) - i128::from(j.t_ns);
        if (emg_delay - joint_delay).unsigned_abs() > u128::from(limits.max_skew_ns) {
            return breach("the joint state used is on another clock");
        }
    }
    Ok(valid)
}

#[test]
fn valid_implies_the_rule_for_arbitrary_inputs() {
    let layer = format!("[limits]\nwarmup_ms = {WARMUP_MS}.0\n");
    let config = Config::from_layers(&[(std::path::Path::new("warmup.toml"), &layer)]).unwrap();
    let l = &config.limits;
    let limits = Limits {
        emg_timeout_ns: (l.emg_timeout_ms * 1e6) as u64,
        angle_timeout_ns: (l.angle_timeout_ms * 1e6) as u64,
        torque_limit_nm: l.torque_limit_nm,
        min_angle_rad: l.angle_min_deg.to_radians(),
        max_angle_rad: l.angle_max_deg.to_radians(),
        max_velocity_rad_s: l.max_velocity_deg_s.to_radians(),
        max_skew_ns: (l.max_clock_skew_ms * 1e6) as u64,
        rail_v: config.faults.rail_v as f32,
    };
    // 256 sequences of up to 1500 events; PROPTEST_CASES raises it for a longer run.
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(256);
    let mut runner = TestRunner::new(ProptestConfig {
        cases,
        ..ProptestConfig::default()
    });
    let valid_total = std::cell::Cell::new(0usize);
    let result = runner.run(&proptest::collection::vec(event(), 50..1500), |events| {
        let valid = run_sequence(&config, &limits, &events).map_err(TestCaseError::fail)?;
        valid_total.set(valid_total.get() + valid);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    eprintln!(
        "{cases} sequences, {} VALID samples checked",
        valid_total.get()
    );
    // Not vacuous: clean runs of more than a warm-up are common in these sequences.
    assert!(
        valid_total.get() > 1000,
        "only {} VALID samples",
        valid_total.get()
    );
}
