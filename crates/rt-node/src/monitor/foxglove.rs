//! The Foxglove WebSocket server (the `foxglove` crate), which Foxglove, Lichtblick and
//! PlotJuggler's Foxglove plugin open at `ws://127.0.0.1:8765`. Four JSON channels, each with
//! a JSON schema so that every field can be plotted by name: `/torque` (every sample, the UDP
//! stream's object), `/activations` and `/status` (every sample), `/envelopes` (100 Hz).

use std::net::SocketAddr;
use std::sync::Arc;

use anyhow::Context as _;
use foxglove::{
    ChannelBuilder, Context, RawChannel, Schema, WebSocketServer, WebSocketServerHandle,
};
use nms_core::Muscle;
use serde_json::json;

use super::sample_json::SampleJson;
use crate::messages::{status_names, TorqueSample};

/// The server and its channels, on a context of its own (not the process-wide default).
pub struct FoxgloveChannels {
    // The server and the channels hold the context weakly: it lives as long as this does.
    _context: Arc<Context>,
    server: WebSocketServerHandle,
    torque: Arc<RawChannel>,
    activations: Arc<RawChannel>,
    status: Arc<RawChannel>,
    envelopes: Arc<RawChannel>,
    buffer: Vec<u8>,
}

impl FoxgloveChannels {
    /// Starts the server on `address` in `runtime`.
    pub fn start(runtime: &tokio::runtime::Runtime, address: SocketAddr) -> anyhow::Result<Self> {
        let context = Context::new();
        let number = json!({"type": "number"});
        let activation_fields: serde_json::Map<String, serde_json::Value> = Muscle::ALL
            .iter()
            .map(|m| (m.name().to_owned(), number.clone()))
            .collect();
        let torque_schema = json!({"type": "object", "properties": {
            "seq": {"type": "integer"}, "t_s": number, "net_torque_nm": number,
            "flexor_nm": number, "extensor_nm": number, "angle_deg": number,
            "status": {"type": "integer"},
            "activations": {"type": "object", "properties": activation_fields.clone()},
        }});
        let activations_schema = json!({"type": "object", "properties": activation_fields});
        let status_schema = json!({"type": "object", "properties": {
            "seq": {"type": "integer"}, "status": {"type": "integer"},
            "valid": {"type": "boolean"}, "names": {"type": "string"},
        }});
        let envelopes_schema = json!({"type": "object", "properties": {
            "seq": {"type": "integer"},
            "envelope_v": {"type": "array", "items": number},
        }});
        let channel = |topic: &str, name: &str, schema: serde_json::Value| {
            ChannelBuilder::new(topic)
                .context(&context)
                .message_encoding("json")
                .schema(Schema::new(
                    name,
                    "jsonschema",
                    schema.to_string().into_bytes(),
                ))
                .build_raw()
                .with_context(|| format!("foxglove channel {topic}"))
        };
        let torque = channel("/torque", "rt_node.TorqueSample", torque_schema)?;
        let activations = channel("/activations", "rt_node.Activations", activations_schema)?;
        let status = channel("/status", "rt_node.Status", status_schema)?;
        let envelopes = channel("/envelopes", "rt_node.Envelopes", envelopes_schema)?;
        let server = runtime
            .block_on(
                WebSocketServer::new()
                    .name("rt-node monitor")
                    .context(&context)
                    .bind(address.ip().to_string(), address.port())
                    .start(),
            )
            .with_context(|| format!("--foxglove {address}: cannot listen"))?;
        Ok(Self {
            _context: context,
            server,
            torque,
            activations,
            status,
            envelopes,
            buffer: Vec::with_capacity(512),
        })
    }

    /// The port the server listens on (the one asked for, or the one port 0 was given).
    pub fn port(&self) -> u16 {
        self.server.port()
    }

    /// Logs one sample on `/torque`, `/activations` and `/status` (each only while a client
    /// subscribes to it).
    pub fn torque(&mut self, sample: &TorqueSample) {
        let json = SampleJson::of(sample);
        if self.torque.has_sinks() {
            json.write_into(&mut self.buffer);
            self.torque.log(&self.buffer);
        }
        if self.activations.has_sinks() {
            self.buffer.clear();
            let _ = serde_json::to_writer(&mut self.buffer, &json.activations);
            self.activations.log(&self.buffer);
        }
        if self.status.has_sinks() {
            let status = json!({"seq": sample.seq, "status": sample.status,
                "valid": sample.is_valid(), "names": status_names(sample.status)});
            self.status.log(status.to_string().as_bytes());
        }
    }

    /// Logs the channels' envelopes, volts, as of sample `seq`.
    pub fn envelopes(&mut self, seq: u64, envelope_v: &[f64]) {
        if self.envelopes.has_sinks() {
            let message = json!({"seq": seq, "envelope_v": envelope_v});
            self.envelopes.log(message.to_string().as_bytes());
        }
    }
}
