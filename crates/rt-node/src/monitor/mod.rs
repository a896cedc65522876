//! `rt-node monitor`, the live view: a process of its own that subscribes to the node's torque
//! and to the raw EMG and shows them (a web page, a Foxglove server, a PlotJuggler UDP stream)
//! without touching the node's 1 kHz thread. It binds to loopback unless told otherwise.
//!
//! Inside: the sources ([`subscription`]), the fan-out to the outputs ([`outputs`]), and one
//! module per output.

mod outputs;
mod sample_json;
mod subscription;
mod udp;

use std::net::SocketAddr;

use crate::config::Config;
use crate::shutdown;

/// What to show and where.
#[derive(Debug, Clone)]
pub struct MonitorOptions {
    /// Where to send the UDP/JSON stream, if at all.
    pub udp: Option<SocketAddr>,
    /// Service names (and, for a file, the pipeline).
    pub config: Config,
}

/// Runs the monitor until SIGINT/SIGTERM.
pub fn run(options: &MonitorOptions) -> anyhow::Result<()> {
    let mut outputs = outputs::Outputs::default();
    if let Some(target) = options.udp {
        warn_unless_loopback("--udp", target);
        outputs.udp = Some(udp::UdpStream::open(target)?);
        println!("monitor: UDP/JSON samples to {target}");
    }
    let source = subscription::LiveSubscription::open(&options.config.services)?;
    shutdown::install()?;
    println!(
        "monitor: subscribed to {} and {}",
        options.config.services.torque, options.config.services.emg
    );
    source.run(&mut outputs);
    Ok(())
}

/// Says on stderr that an address off this machine's loopback exposes the data (the page and
/// the Foxglove server have no authentication).
fn warn_unless_loopback(flag: &str, address: SocketAddr) {
    if !address.ip().is_loopback() {
        eprintln!(
            "warning: {flag} {address} is not a loopback address: other machines on that network can reach it, without authentication"
        );
    }
}
