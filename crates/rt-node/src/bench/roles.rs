//! The processes the harness starts, as hidden subcommands of the same binary
//! (`rt-node bench-role <role> ...`). Each runs until SIGTERM, then prints one
//! [`ProcessReport`] line on stdout.

use std::f64::consts::PI;

use hdrhistogram::Histogram;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::report::{nanos_histogram, ProcessReport};
use crate::cli::bench_roles::{
    BenchRole, BenchRoleArgs, BenchStream, EmgSourceArgs, PingerArgs, SubscriberArgs, Wake,
};
use crate::ipc::{
    create_node, open_or_create_event, InputSubscriber, NotifyingPublisher, PublisherRole,
    ServiceSettings, SourcePublishers,
};
use crate::messages::{EmgFrame, JointState, TorqueSample, MAX_CHANNELS};
use crate::rt::clock::{monotonic_now_ns, sleep_until_ns};
use crate::rt::{RtSetup, TickSchedule};
use crate::shutdown;

/// Runs one role until SIGTERM and prints its report.
pub fn run(args: BenchRoleArgs) -> anyhow::Result<()> {
    shutdown::install()?;
    let report = match args.role {
        BenchRole::EmgSource(a) => emg_source(&a)?,
        BenchRole::Subscriber(a) => subscriber(&a)?,
        BenchRole::Pinger(a) => pinger(&a)?,
        BenchRole::Baseline(a) => baseline(a.cpu),
        BenchRole::Hog(a) => hog(a.cpu),
        BenchRole::Node(a) => super::instrumented_node::run(&a)?,
    };
    report.print();
    Ok(())
}

const PERIOD_NS: u64 = 1_000_000;
/// Subscribers that receive nothing for this long look at the stop flag again.
const EVENT_TIMEOUT: std::time::Duration = std::time::Duration::from_millis(10);

fn pin(cpu: i32) {
    RtSetup {
        cpu: usize::try_from(cpu).ok(),
        ..RtSetup::default()
    }
    .apply_to_current_thread();
}

fn record(histogram: &mut Histogram<u64>, value_ns: u64) {
    histogram.saturating_record(value_ns.max(1));
}

/// Gaussian noise (1 mV standard deviation) modulated at 0.5 Hz between 20 % and 100 %, per
/// channel with its own phase: enough like sEMG for the filters' cost, which does not depend
/// on the values.
fn emg_source(args: &EmgSourceArgs) -> anyhow::Result<ProcessReport> {
    anyhow::ensure!(
        (1..=MAX_CHANNELS).contains(&args.channels),
        "--channels {}: must be 1..={MAX_CHANNELS}",
        args.channels
    );
    anyhow::ensure!(
        args.rate_hz.is_multiple_of(1000) && (1000..=32_000).contains(&args.rate_hz),
        "--rate-hz {}: must be a multiple of 1000 from 1000 to 32000",
        args.rate_hz
    );
    pin(args.cpu);
    let samples_per_frame = (args.rate_hz / 1000) as usize;
    let sample_period_ns = 1_000_000_000 / u64::from(args.rate_hz);
    let (node, _) = create_node("rt-node-bench-emg")?;
    let SourcePublishers {
        emg,
        joint_state: joint,
    } = SourcePublishers::create(
        &node,
        &args.emg_service,
        &args.joint_service,
        PublisherRole::Shared,
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let noise = Normal::new(0.0, 1e-3).expect("a positive standard deviation");
    let mut frame = EmgFrame {
        sample_rate_hz: args.rate_hz as f32,
        n_channels: args.channels as u32,
        n_samples: samples_per_frame as u32,
        ..EmgFrame::zeroed()
    };
    let start_ns = monotonic_now_ns() + PERIOD_NS;
    let mut publish_errors = 0u64;
    let mut seq = 0u64;
    while !shutdown::requested() {
        let first_ns = start_ns + seq * PERIOD_NS;
        // A frame leaves the amplifier once its last sample exists.
        let last_ns = first_ns + (samples_per_frame as u64 - 1) * sample_period_ns;
        sleep_until_ns(last_ns);
        for s in 0..samples_per_frame {
            let t_s = (first_ns + s as u64 * sample_period_ns - start_ns) as f64 * 1e-9;
            for c in 0..args.channels {
                let phase = c as f64 * PI / 3.0;
                let gain = 0.6 + 0.4 * (PI * t_s + phase).sin();
                frame.set_sample(s, c, (gain * noise.sample(&mut rng)) as f32);
            }
        }
        frame.seq = seq;
        frame.t_ns = first_ns;
        publish_errors += u64::from(emg.publish(&frame).is_err());
        let t_s = (first_ns - start_ns) as f64 * 1e-9;
        let state = JointState {
            seq,
            t_ns: first_ns,
            angle_rad: (45.0 + 45.0 * (PI * t_s - PI / 2.0).sin()).to_radians(),
            velocity_rad_s: (45.0 * PI * (PI * t_s - PI / 2.0).cos()).to_radians(),
        };
        publish_errors += u64::from(joint.publish(&state).is_err());
        seq += 1;
    }
    let mut report = ProcessReport::new("emg-source");
    report.add_counter("frames", seq);
    report.add_counter("publish_errors", publish_errors);
    Ok(report)
}

/// Records, per received sample, `receive - t_ns` (`latency_ns`) and for the node stream the
/// age of the newest EMG sample at reception (`emg_age_ns`), plus lost samples (gaps in `seq`).
fn subscriber(args: &SubscriberArgs) -> anyhow::Result<ProcessReport> {
    pin(args.cpu);
    let (node, _) = create_node("rt-node-bench-subscriber")?;
    let input =
        InputSubscriber::<TorqueSample>::create(&node, &args.service, &ServiceSettings::TORQUE)?;
    let listener = match args.wake {
        Wake::Event => Some(
            open_or_create_event(&node, &args.service)?
                .listener_builder()
                .create()
                .map_err(|e| anyhow::anyhow!("listener on {}: {e:?}", args.service))?,
        ),
        Wake::Busy => None,
    };
    let mut latency = nanos_histogram();
    let mut emg_age = nanos_histogram();
    let mut received = 0u64;
    let mut lost = 0u64;
    let mut emg_in_future = 0u64;
    let mut next_seq: Option<u64> = None;
    while !shutdown::requested() {
        if let Some(listener) = &listener {
            // Errors here only mean "woken without a notification"; receiving decides.
            let _ = listener.timed_wait(|_| {}, EVENT_TIMEOUT);
        }
        input.receive_each(|sample| {
            let now_ns = monotonic_now_ns();
            record(&mut latency, now_ns.saturating_sub(sample.t_ns));
            if args.stream == BenchStream::Node && sample.emg_t_ns != 0 {
                match now_ns.checked_sub(sample.emg_t_ns) {
                    Some(age) => record(&mut emg_age, age),
                    None => emg_in_future += 1,
                }
            }
            if let Some(expected) = next_seq {
                lost += sample.seq.saturating_sub(expected);
            }
            next_seq = Some(sample.seq + 1);
            received += 1;
        });
    }
    let mut report = ProcessReport::new("subscriber");
    report.add_histogram("latency_ns", &latency);
    if args.stream == BenchStream::Node {
        report.add_histogram("emg_age_ns", &emg_age);
        report.add_counter("emg_in_future", emg_in_future);
    }
    report.add_counter("received", received);
    report.add_counter("lost", lost);
    Ok(report)
}

fn pinger(args: &PingerArgs) -> anyhow::Result<ProcessReport> {
    pin(args.cpu);
    let (node, _) = create_node("rt-node-bench-pinger")?;
    let publisher = NotifyingPublisher::<TorqueSample>::create(
        &node,
        &args.service,
        &ServiceSettings::TORQUE,
        PublisherRole::Exclusive,
    )?;
    let start_ns = monotonic_now_ns() + PERIOD_NS;
    let mut seq = 0u64;
    let mut publish_errors = 0u64;
    while !shutdown::requested() {
        sleep_until_ns(start_ns + seq * PERIOD_NS);
        let sample = TorqueSample {
            seq,
            t_ns: monotonic_now_ns(),
            ..TorqueSample::default()
        };
        publish_errors += u64::from(publisher.publish(&sample).is_err());
        seq += 1;
    }
    let mut report = ProcessReport::new("pinger");
    report.add_counter("sent", seq);
    report.add_counter("publish_errors", publish_errors);
    Ok(report)
}

/// What the machine gives a thread that does nothing: `lateness_ns` = wake-up minus the
/// scheduled time, on the node's own grid policy ([`TickSchedule`]: after a stall the overdue
/// ticks run back to back, up to `MAX_CATCH_UP_TICKS`; beyond that they are skipped and counted
/// as `missed_ticks`), so that its lateness compares like with like with the node's.
fn baseline(cpu: i32) -> ProcessReport {
    pin(cpu);
    let mut lateness = nanos_histogram();
    let mut missed_ticks = 0u64;
    let mut schedule = TickSchedule::new(monotonic_now_ns() + PERIOD_NS, PERIOD_NS);
    let mut ticks = 0u64;
    let mut catch_up_ticks = 0u64;
    while !shutdown::requested() {
        let scheduled_ns = schedule.scheduled_ns();
        // The node's rule (rt::tick_loop): an overdue tick has no wake-up to measure.
        let catching_up = schedule.is_catch_up(monotonic_now_ns());
        sleep_until_ns(scheduled_ns);
        let woke_ns = monotonic_now_ns();
        if catching_up {
            catch_up_ticks += 1;
        } else {
            record(&mut lateness, woke_ns.saturating_sub(scheduled_ns));
        }
        ticks += 1;
        missed_ticks += schedule.advance(monotonic_now_ns());
    }
    let mut report = ProcessReport::new("baseline");
    report.add_histogram("lateness_ns", &lateness);
    report.add_counter("ticks", ticks);
    report.add_counter("missed_ticks", missed_ticks);
    report.add_counter("catch_up_ticks", catch_up_ticks);
    report
}

fn hog(cpu: i32) -> ProcessReport {
    pin(cpu);
    let mut spins = 0u64;
    while !shutdown::requested() {
        spins = std::hint::black_box(spins.wrapping_add(1));
    }
    let mut report = ProcessReport::new("hog");
    report.add_counter("spins", spins);
    report
}
