//! The PlotJuggler stream: one UDP datagram per [`TorqueSample`], every sample, each a JSON
//! object ([`SampleJson`]), sent from the monitor's subscription thread.

use std::net::{SocketAddr, UdpSocket};

use anyhow::Context;

use super::sample_json::SampleJson;
use crate::messages::TorqueSample;

/// A socket aimed at the listener, and the buffer each datagram is written into.
pub struct UdpStream {
    socket: UdpSocket,
    target: SocketAddr,
    buffer: Vec<u8>,
    /// Datagrams the kernel refused (no listener yet: ICMP port unreachable, a full buffer).
    pub refused: u64,
}

impl UdpStream {
    /// Binds an ephemeral port on the target's side of the machine (loopback for a loopback
    /// target) and sends from it.
    pub fn open(target: SocketAddr) -> anyhow::Result<Self> {
        let local: SocketAddr = if target.is_ipv4() {
            ([0, 0, 0, 0], 0).into()
        } else {
            (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
        };
        let socket =
            UdpSocket::bind(local).with_context(|| format!("--udp {target}: cannot bind"))?;
        // Never wait on the network from the subscription thread.
        socket
            .set_nonblocking(true)
            .with_context(|| format!("--udp {target}: cannot make non-blocking"))?;
        Ok(Self {
            socket,
            target,
            buffer: Vec::with_capacity(512),
            refused: 0,
        })
    }

    /// Sends `sample` as one datagram; a refused datagram is counted, not retried.
    pub fn send(&mut self, sample: &TorqueSample) {
        SampleJson::of(sample).write_into(&mut self.buffer);
        if self.socket.send_to(&self.buffer, self.target).is_err() {
            self.refused += 1;
        }
    }
}
