//! The joint state is an input like the EMG: a non-finite, impossible or too fast angle, or one
//! stamped on another clock than the EMG, must never leave a VALID sample (issue 15 #2, #3,
//! #10). The pipeline is driven as the live node drives it: a clean stream, warmed up, then
//! one kind of bad joint state.

mod support;

use rt_node::config::Config;
use rt_node::messages::{status, JointState, TorqueSample};
use rt_node::pipeline::Pipeline;
use support::live_feed::{default_pipeline as pipeline, step, tick_inputs, T0_NS};

const NS_PER_MS: u64 = 1_000_000;
/// Ticks fed before a test's bad input: past the default 200 ms warm-up.
const WARM: u64 = 400;
/// A plausible elbow angle, rad (57°).
const ANGLE_RAD: f64 = 1.0;

/// The joint state of tick `tick`, stamped at the tick, at `angle_rad`.
fn joint(tick: u64, angle_rad: f64) -> JointState {
    JointState {
        seq: tick,
        t_ns: T0_NS + tick * NS_PER_MS,
        angle_rad,
        velocity_rad_s: 0.0,
    }
}

/// A named way to make a tick's joint state.
type JointCase = (&'static str, fn(u64) -> JointState);

/// Feeds ticks `ticks`, each with the joint state `joint_of` makes (arriving with the tick's
/// frame, at the tick's own time), and returns every sample published.
fn feed(
    p: &mut Pipeline,
    ticks: std::ops::Range<u64>,
    joint_of: impl Fn(u64) -> JointState,
) -> Vec<TorqueSample> {
    ticks
        .map(|tick| step(p, &tick_inputs(tick).0, &joint_of(tick)))
        .collect()
}

/// A warmed-up pipeline whose last sample is VALID.
fn warmed_up() -> Pipeline {
    let mut p = pipeline();
    let last = *feed(&mut p, 0..WARM, |t| joint(t, ANGLE_RAD))
        .last()
        .unwrap();
    assert_ne!(last.status & status::VALID, 0, "{:#x}", last.status);
    p
}

/// Asserts that no sample is VALID, that each carries a torque of 0 and `bit`.
fn assert_all_flagged(samples: &[TorqueSample], bit: u32, what: &str) {
    for (k, s) in samples.iter().enumerate() {
        assert_eq!(
            s.status & status::VALID,
            0,
            "{what}: sample {k} {:#x}",
            s.status
        );
        assert_eq!(s.torque_nm, 0.0, "{what}: sample {k}");
        assert_ne!(s.status & bit, 0, "{what}: sample {k} {:#x}", s.status);
    }
}

/// Issue 15 #2: a NaN or infinite angle or velocity kept VALID (1 001 VALID samples had
/// `angle_rad = NaN`).
#[test]
fn a_non_finite_angle_or_velocity_is_an_angle_fault() {
    let bad: [JointCase; 4] = [
        ("NaN angle", |t| joint(t, f64::NAN)),
        ("+inf angle", |t| joint(t, f64::INFINITY)),
        ("NaN velocity", |t| JointState {
            velocity_rad_s: f64::NAN,
            ..joint(t, ANGLE_RAD)
        }),
        ("-inf velocity", |t| JointState {
            velocity_rad_s: f64::NEG_INFINITY,
            ..joint(t, ANGLE_RAD)
        }),
    ];
    for (what, joint_of) in bad {
        let mut p = warmed_up();
        let samples = feed(&mut p, WARM..WARM + 50, joint_of);
        assert_all_flagged(&samples, status::ANGLE_FAULT, what);
        for s in &samples {
            assert!(
                s.angle_rad.is_finite(),
                "{what}: the model got {}",
                s.angle_rad
            );
        }
    }
}

/// Issue 15 #3: 1000° (or 1e6° in a CSV) gave VALID|CLAMPED at ±60 N·m with 51 880 N triceps
/// forces. Outside the plausible range, or moving faster than the velocity bound, the angle is
/// an ANGLE_FAULT; the model is held inside the range, so its forces stay physiological, and a
/// plausible angle makes the stream VALID again.
#[test]
fn an_impossible_angle_is_an_angle_fault_and_the_model_stays_in_range() {
    let limits = Config::default().limits;
    let beyond = [
        ("1000°", 1000f64.to_radians()),
        ("1e6°", 1e6f64.to_radians()),
        ("below the range", (limits.angle_min_deg - 5.0).to_radians()),
        ("above the range", (limits.angle_max_deg + 5.0).to_radians()),
    ];
    for (what, angle_rad) in beyond {
        let mut p = warmed_up();
        // Jump there slowly enough for the velocity bound: the range alone must catch it.
        let step = (angle_rad - ANGLE_RAD) / 1000.0;
        let ramp = feed(&mut p, WARM..WARM + 1000, |t| {
            joint(t, ANGLE_RAD + step * (t - WARM + 1) as f64)
        });
        assert_all_flagged(&ramp[ramp.len() - 10..], status::ANGLE_FAULT, what);
        // 4000 N: above every Arm26 muscle's maximal isometric force (BIClong has 624 N, the
        // triceps heads 798 N), so a force beyond it means the model ran outside the geometry.
        for s in &ramp {
            assert!(
                s.force_n.iter().all(|f| f.abs() < 4000.0),
                "{what}: forces {:?}",
                s.force_n
            );
        }
        let back = feed(&mut p, WARM + 1000..WARM + 1200, |t| joint(t, ANGLE_RAD));
        let last = back.last().unwrap();
        assert_ne!(last.status & status::VALID, 0, "{what}: {:#x}", last.status);
    }
}

/// Issue 15 #3: a velocity bound. A reported velocity beyond it, or an angle that jumps faster
/// than it between two joint states, is an ANGLE_FAULT.
#[test]
fn an_angle_moving_faster_than_the_bound_is_an_angle_fault() {
    let max_rad_s = Config::default().limits.max_velocity_deg_s.to_radians();
    let mut p = warmed_up();
    let reported = feed(&mut p, WARM..WARM + 10, |t| JointState {
        velocity_rad_s: -2.0 * max_rad_s,
        ..joint(t, ANGLE_RAD)
    });
    assert_all_flagged(&reported, status::ANGLE_FAULT, "reported velocity");

    let mut p = warmed_up();
    // 0.5 rad within 1 ms: 500 rad/s, far beyond any bound a human elbow needs.
    let jump = feed(&mut p, WARM..WARM + 1, |t| joint(t, ANGLE_RAD + 0.5));
    assert_all_flagged(&jump, status::ANGLE_FAULT, "jump");
}

/// Issue 15 #10: joint states stamped on another clock (+1 h, or CLOCK_REALTIME) were used
/// 271 ms old with VALID set. The joint state's stamp must agree with the EMG clock: its delay
/// from stamp to arrival must match the EMG's within the documented bound.
#[test]
fn a_joint_state_on_another_clock_is_a_clock_skew() {
    // CLOCK_REALTIME in 2026 is about 1.8e18 ns; CLOCK_MONOTONIC is seconds to days.
    const REALTIME_NS: u64 = 1_798_000_000_000_000_000;
    let skews: [JointCase; 3] = [
        ("+1 h", |t| JointState {
            t_ns: joint(t, ANGLE_RAD).t_ns + 3_600_000_000_000,
            ..joint(t, ANGLE_RAD)
        }),
        ("-1 s", |t| JointState {
            t_ns: joint(t, ANGLE_RAD).t_ns - 1_000_000_000,
            ..joint(t, ANGLE_RAD)
        }),
        ("CLOCK_REALTIME", |t| JointState {
            t_ns: REALTIME_NS + t * NS_PER_MS,
            ..joint(t, ANGLE_RAD)
        }),
    ];
    for (what, joint_of) in skews {
        let mut p = pipeline();
        let samples = feed(&mut p, 0..WARM + 200, joint_of);
        assert_all_flagged(&samples[WARM as usize..], status::CLOCK_SKEW, what);
    }
}

/// Issue 15 #3 through the command line: `offline` on a CSV whose angle column holds 1e6° for
/// 200 ms publishes no VALID row there, and every such row is ANGLE_FAULT with a torque of 0.
#[test]
fn offline_of_a_csv_with_an_impossible_angle_has_no_valid_row_there() {
    let dir = std::env::temp_dir().join(format!("rt-node-angle-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let clean = dir.join("clean.csv");
    let run = |args: &[&std::ffi::OsStr]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_rt-node"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(&[
        "synth".as_ref(),
        "--output".as_ref(),
        clean.as_os_str(),
        "--seconds".as_ref(),
        "2".as_ref(),
    ]);
    // Rows with 1.0 s ≤ time_s < 1.2 s get the impossible angle.
    let (from_s, to_s) = (1.0, 1.2);
    let text = std::fs::read_to_string(&clean).unwrap();
    let mut lines = text.lines();
    let mut damaged = format!("{}\n", lines.next().unwrap());
    for line in lines {
        let (time, rest) = line.split_once(',').unwrap();
        let (_, emg) = rest.split_once(',').unwrap();
        let t: f64 = time.parse().unwrap();
        let angle = if (from_s..to_s).contains(&t) {
            "1e6".to_owned()
        } else {
            rest.split(',').next().unwrap().to_owned()
        };
        damaged += &format!("{time},{angle},{emg}\n");
    }
    let input = dir.join("damaged.csv");
    let output = dir.join("out.csv");
    std::fs::write(&input, damaged).unwrap();
    run(&[
        "offline".as_ref(),
        "--input".as_ref(),
        input.as_os_str(),
        "--output".as_ref(),
        output.as_os_str(),
    ]);
    let out = std::fs::read_to_string(&output).unwrap();
    let mut in_stretch = 0;
    for line in out.lines().skip(1) {
        let cols: Vec<&str> = line.split(',').collect();
        let (t, torque, bits): (f64, f64, u32) = (
            cols[0].parse().unwrap(),
            cols[2].parse().unwrap(),
            cols[3].parse().unwrap(),
        );
        if (from_s..to_s).contains(&t) {
            in_stretch += 1;
            assert_eq!(bits & status::VALID, 0, "t = {t}: {bits:#x}");
            assert_ne!(bits & status::ANGLE_FAULT, 0, "t = {t}: {bits:#x}");
            assert_eq!(torque, 0.0, "t = {t}");
        }
    }
    assert!(in_stretch >= 199, "{in_stretch} rows in the stretch");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The EMG's own stamps must be on the receiver's clock too: frames stamped an hour after
/// they arrive (another clock) are CLOCK_SKEW, even with joint states on the same wrong clock.
#[test]
fn emg_stamped_in_the_future_is_a_clock_skew() {
    const AHEAD_NS: u64 = 3_600_000_000_000;
    let mut p = pipeline();
    let mut last = TorqueSample::default();
    for tick in 0..WARM {
        let (mut frame, mut joint) = tick_inputs(tick);
        let arrival_ns = frame.t_ns;
        frame.t_ns += AHEAD_NS;
        joint.t_ns += AHEAD_NS;
        p.push_joint_state(&joint, arrival_ns);
        p.push_frame(&frame, arrival_ns, |_| {});
        p.sample_at(p.latest(), arrival_ns, &mut last);
        assert_eq!(
            last.status & status::VALID,
            0,
            "tick {tick}: {:#x}",
            last.status
        );
    }
    assert_ne!(last.status & status::CLOCK_SKEW, 0, "{:#x}", last.status);
}
