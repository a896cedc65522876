//! `rt-node record`: the three services into one native file ([`NativeRecorder`]), until
//! `--seconds` have passed or SIGINT/SIGTERM.

use std::path::PathBuf;
use std::time::Duration;

use crate::cli::RecordArgs;
use crate::config::Config;
use crate::input_file::refuse_overwrite;
use crate::ipc::{create_node, InputSubscriber, ServiceSettings};
use crate::messages::{EmgFrame, JointState, TorqueSample};
use crate::recording::native::NativeRecorder;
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

    let mut file = NativeRecorder::new(&args.output);
    let mut counts = [0u64; 3];
    while !shutdown::requested() && end_ns.is_none_or(|end| monotonic_now_ns() < end) {
        // The first write error of this pass ends the recording (receive callbacks cannot `?`).
        let mut result = Ok(());
        joint.receive_each(|s| keep(&mut result, &mut counts[1], || file.write_joint(s)));
        emg.receive_each(|f| keep(&mut result, &mut counts[0], || file.write_emg(f)));
        torque.receive_each(|t| keep(&mut result, &mut counts[2], || file.write_torque(t)));
        result.map_err(one_line)?;
        std::thread::sleep(POLL);
    }
    let frames = file.finish().map_err(one_line)?;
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

/// The error's own message only: it already names its I/O cause.
fn one_line(err: RecordingError) -> anyhow::Error {
    anyhow::Error::msg(err.to_string())
}
