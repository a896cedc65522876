//! `elbow-controller`: a complete exoskeleton controller on rt-node's torque, as small as it
//! gets. It depends on `elbow-msgs` alone, which brings iceoryx2 at the node's exact version.
//!
//! It waits for the torque service, subscribes, and sleeps on the same-named event service,
//! which the node notifies after every sample. Per sample it commands the torque only when the
//! sample is VALID and 0 N·m otherwise (the fail-safe), and it watches `seq` for lost samples.
//! A real controller would hand `command_nm` to its motor driver; this one prints it.
//!
//! ```text
//! elbow-controller [SERVICE] [--samples N] [--seconds T]
//! ```
//!
//! stdout: a header, then one tab-separated line per sample: `seq`, `t_ns`, `emg_t_ns`,
//! `status` (the bits as an integer), `flags` (their names) and `command_nm` (printed with `{}`,
//! which round-trips). stderr: one closing line with the counts. It ends after N samples,
//! after T seconds, or on SIGINT/SIGTERM; if the service has not appeared by then, or on any
//! error, it prints one line on stderr and exits with 1 (2 for a bad command line).

mod options;
mod summary;

use std::io::{BufWriter, Write};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use elbow_msgs::iceoryx2::port::listener::ListenerWaitError;
use elbow_msgs::iceoryx2::prelude::*;
use elbow_msgs::iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError;
use elbow_msgs::iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use elbow_msgs::{status_names, TorqueSample};

use options::{Options, USAGE};
use summary::Summary;

/// Longest sleep on the event service before the controller looks at the clock and for a
/// termination request again, so that a node which stops publishing cannot hold it up.
const WAKE_UP_TIMEOUT: Duration = Duration::from_millis(10);

/// How often the controller looks for the service while the node is not up yet.
const SERVICE_POLL: Duration = Duration::from_millis(10);

fn main() -> ExitCode {
    let options = match Options::parse(std::env::args().skip(1)) {
        Ok(Some(options)) => options,
        Ok(None) => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Err(why) => {
            eprintln!("elbow-controller: {why} ({USAGE})");
            return ExitCode::from(2);
        }
    };
    match control(&options) {
        Ok(summary) => {
            eprintln!("elbow-controller: {} on {}", summary, options.service);
            ExitCode::SUCCESS
        }
        Err(why) => {
            eprintln!("elbow-controller: {why}");
            ExitCode::FAILURE
        }
    }
}

/// The fail-safe: a sample that is not VALID commands nothing, whatever it carries.
fn command_nm(sample: &TorqueSample) -> f64 {
    if sample.is_valid() {
        sample.torque_nm
    } else {
        0.0
    }
}

/// Subscribes to the service and commands every sample until a limit or a termination request.
fn control(options: &Options) -> Result<Summary, String> {
    let deadline = options.seconds.map(|limit| Instant::now() + limit);
    let time_is_up = || deadline.is_some_and(|d| Instant::now() >= d);
    let service = &options.service;
    // iceoryx2 logs warnings (no config file found) that would only be noise on a terminal.
    set_log_level_from_env_or(LogLevel::Error);
    let node = NodeBuilder::new()
        .create::<ipc::Service>()
        .map_err(|e| format!("cannot create an iceoryx2 node ({e})"))?;
    let name: ServiceName = service
        .as_str()
        .try_into()
        .map_err(|_| format!("{service}: not a valid iceoryx2 service name"))?;
    let mut summary = Summary::default();
    let Some(torque) = open_when_published(&node, &name, service, time_is_up)? else {
        return Ok(summary);
    };
    let subscriber = torque
        .subscriber_builder()
        .create()
        .map_err(|e| format!("{service}: cannot subscribe ({e})"))?;
    let wake_up = node
        .service_builder(&name)
        .event()
        .open_or_create()
        .map_err(|e| format!("{service}: cannot open its event service ({e})"))?
        .listener_builder()
        .create()
        .map_err(|e| format!("{service}: cannot listen to its event service ({e})"))?;

    let mut out = BufWriter::new(std::io::stdout().lock());
    let write_failed = |e: std::io::Error| format!("cannot write to stdout ({e})");
    writeln!(out, "seq\tt_ns\temg_t_ns\tstatus\tflags\tcommand_nm").map_err(write_failed)?;
    'control: while node.wait(Duration::ZERO).is_ok() && !time_is_up() {
        match wake_up.timed_wait(|_| {}, WAKE_UP_TIMEOUT) {
            // A signal cut the sleep short; `node.wait` sees whether it asks to terminate.
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
            Err(e) => return Err(format!("{service}: cannot wait for samples ({e})")),
        }
        while let Some(sample) = subscriber
            .receive()
            .map_err(|e| format!("{service}: cannot receive ({e})"))?
        {
            summary.record(&sample);
            writeln!(
                out,
                "{}\t{}\t{}\t{}\t{}\t{}",
                sample.seq,
                sample.t_ns,
                sample.emg_t_ns,
                sample.status,
                status_names(sample.status),
                command_nm(&sample)
            )
            .map_err(write_failed)?;
            if options.samples.is_some_and(|n| summary.received >= n) {
                break 'control;
            }
        }
    }
    out.flush().map_err(write_failed)?;
    Ok(summary)
}

/// Opens the torque service once the node has created it; `None` if termination was requested
/// first. Fails if `time_is_up()` before the service appears, or on any other refusal (a
/// payload that is not a `TorqueSample`, for one).
fn open_when_published(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    service: &str,
    time_is_up: impl Fn() -> bool,
) -> Result<Option<PortFactory<ipc::Service, TorqueSample, ()>>, String> {
    loop {
        match node
            .service_builder(name)
            .publish_subscribe::<TorqueSample>()
            .open()
        {
            Ok(factory) => return Ok(Some(factory)),
            Err(
                PublishSubscribeOpenError::DoesNotExist
                | PublishSubscribeOpenError::HangsInCreation,
            ) if !time_is_up() => {}
            Err(PublishSubscribeOpenError::DoesNotExist) => {
                return Err(format!(
                    "{service}: no such service within the time limit; is `rt-node run` running?"
                ))
            }
            Err(e) => return Err(format!("{service}: cannot open it ({e})")),
        }
        if node.wait(SERVICE_POLL).is_err() {
            return Ok(None);
        }
    }
}
