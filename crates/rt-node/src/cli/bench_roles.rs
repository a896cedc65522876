//! The hidden `bench-role` subcommand's arguments and the harness's node choice: the
//! processes `bench-latency` starts. They live with the rest of the command line, so that `cli`
//! depends on nothing of `bench` and `bench` reads its arguments from here.

use clap::{Args, Subcommand, ValueEnum};
use serde::{Deserialize, Serialize};

/// Which node the harness benchmarks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum NodeKind {
    /// `rt-node run --config <generated>` itself; needs `run` to print the report line
    /// (`NodeReporter`), which it does not yet.
    Run,
    /// The same pipeline and loop as `run`, in `bench-role node`, which prints the report and
    /// also times the pipeline alone (see `instrumented_node`).
    Instrumented,
}

/// One benchmark process.
#[derive(Debug, Args)]
pub struct BenchRoleArgs {
    #[command(subcommand)]
    pub role: BenchRole,
}

#[derive(Debug, Subcommand)]
pub enum BenchRole {
    /// Synthetic amplifier: one EmgFrame per millisecond (rate/1000 samples) and one JointState.
    EmgSource(EmgSourceArgs),
    /// A controller: receives TorqueSamples and records their latency.
    Subscriber(SubscriberArgs),
    /// Publishes TorqueSamples stamped with their send time, 1 kHz, to measure IPC alone.
    Pinger(PingerArgs),
    /// The bare loop: sleeps to absolute 1 ms deadlines and records its wake-up lateness.
    Baseline(CpuArg),
    /// Spins on one core (the `--load` hog).
    Hog(CpuArg),
    /// The node as `run` builds it, with the bench report (see `instrumented_node`).
    Node(super::ConfigArgs),
}

#[derive(Debug, Args)]
pub struct EmgSourceArgs {
    #[arg(long)]
    pub emg_service: String,
    #[arg(long)]
    pub joint_service: String,
    #[arg(long, default_value_t = 6)]
    pub channels: usize,
    /// EMG sample rate; a multiple of 1000 Hz up to 32 kHz (one frame per millisecond).
    #[arg(long, default_value_t = 2000)]
    pub rate_hz: u32,
    /// Core to pin to; -1 = none.
    #[arg(long, default_value_t = -1, allow_hyphen_values = true)]
    pub cpu: i32,
}

/// How the subscriber learns that a sample is there.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Wake {
    /// Spins on `receive` (one core at 100 %).
    Busy,
    /// Sleeps on the service's event until the publisher notifies.
    Event,
}

/// Which stream the subscriber reads, i.e. what `t_ns` means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchStream {
    /// The node's torque: `t_ns` is the tick's scheduled time, `emg_t_ns` the newest EMG sample.
    Node,
    /// The pinger's: `t_ns` is the moment right before the send.
    Ping,
}

#[derive(Debug, Args)]
pub struct SubscriberArgs {
    #[arg(long)]
    pub service: String,
    #[arg(long, value_enum)]
    pub wake: Wake,
    #[arg(long, value_enum)]
    pub stream: BenchStream,
    /// Core to pin to; -1 = none.
    #[arg(long, default_value_t = -1, allow_hyphen_values = true)]
    pub cpu: i32,
}

#[derive(Debug, Args)]
pub struct PingerArgs {
    #[arg(long)]
    pub service: String,
    /// Core to pin to; -1 = none.
    #[arg(long, default_value_t = -1, allow_hyphen_values = true)]
    pub cpu: i32,
}

#[derive(Debug, Args)]
pub struct CpuArg {
    /// Core to pin to; -1 = none.
    #[arg(long, default_value_t = -1, allow_hyphen_values = true)]
    pub cpu: i32,
}
