//! `rt-node record`: the three services into one native file ([`NativeRecorder`]), until
//! `--seconds` have passed or SIGINT/SIGTERM, or a message the file could not hold readably.
//! The output is created first, so a bad `--output` fails before any service is opened.

use std::path::PathBuf;
use std::time::Duration;

use crate::cli::RecordArgs;
use crate::config::Config;
use crate::input_file::refuse_overwrite;
use crate::ipc::{create_node, InputSubscriber, ServiceSettings};
use crate::messages::{EmgFrame, JointState, TorqueSample};
use crate::recording::native::{NativeRecorder, MAX_PENDING_RECORDS};
use crate::recording::RecordingError;
use crate::rt::clock::{deadline_ns, monotonic_now_ns};
use crate::shutdown;

/// How often the subscribers are drained; far inside every queue's depth at 1 kHz.
const POLL: Duration = Duration::from_micros(500);

pub fn run(args: RecordArgs) -> anyhow::Result<()> {
    refuse_overwrite(
        &args.output,
        args.config.config.iter().map(PathBuf::as_path),
    )?;
    let config = Config::load(&args.config.config)?;
    let mut file = NativeRecorder::create(&args.output)?;
    let (node, _) = create_node("rt-node-record")?;
    let emg =
        InputSubscriber::<EmgFrame>::create(&node, &config.services.emg, &ServiceSettings::EMG)?;
    let joint = InputSubscriber::<JointState>::create(
        &node,
        &config.services.joint_state,
        &ServiceSettings::JOINT_STATE,
    )?;
    let torque = InputSubscriber::<TorqueSample>::create(
        &node,
        &config.services.torque,
        &ServiceSettings::TORQUE,
    )?;
    shutdown::install()?;
    let end_ns = args.seconds.map(|s| deadline_ns(monotonic_now_ns(), s));

    let mut counts = [0u64; 3];
    loop {
        // Read before draining: what was queued when the stop came is still recorded.
        let last_pass =
            shutdown::requested() || end_ns.is_some_and(|end| monotonic_now_ns() >= end);
        // The first write error of this pass ends the recording (receive callbacks cannot `?`).
        let mut result = Ok(());
        joint.receive_each(|s| keep(&mut result, &mut counts[1], || file.write_joint(s)));
        emg.receive_each(|f| keep(&mut result, &mut counts[0], || file.write_emg(f)));
        torque.receive_each(|t| keep(&mut result, &mut counts[2], || file.write_torque(t)));
        if let Err(err) = result {
            return Err(stopped(file, err));
        }
        if last_pass {
            break;
        }
        std::thread::sleep(POLL);
    }
    let dropped = file.dropped_before_emg();
    let frames = file.finish()?;
    if dropped > 0 {
        eprintln!(
            "warning: {}: {dropped} joint states and torque samples from before the first EMG frame were dropped (the last {MAX_PENDING_RECORDS} are kept)",
            args.output.display()
        );
    }
    println!(
        "recorded {}: {} EMG frames, {} joint states, {} torque samples ({frames} frames)",
        args.output.display(),
        counts[0],
        counts[1],
        counts[2]
    );
    Ok(())
}

/// Counts one message and writes it, unless a write of this pass has failed already.
fn keep(
    result: &mut Result<(), RecordingError>,
    count: &mut u64,
    write: impl FnOnce() -> Result<(), RecordingError>,
) {
    *count += 1;
    if result.is_ok() {
        *result = write();
    }
}

/// `err`, which ended the recording, and what the file holds after closing it.
fn stopped(file: NativeRecorder, err: RecordingError) -> anyhow::Error {
    let kept = match file.finish() {
        Ok(frames) => format!("the file holds the {frames} frames before it"),
        Err(RecordingError::NoEmgRecorded { .. }) => {
            "no file is left: no EMG frame came before it".to_owned()
        }
        Err(closing) => format!("closing the file failed too: {closing}"),
    };
    anyhow::Error::msg(format!("{err}; {kept}"))
}
