//! The native container itself: its constants, the header and record types, and the bytes that
//! frame them (preamble, frame head, CRC-32), shared by the reader and the writer.

use serde::{Deserialize, Serialize};

use crate::messages::{EmgFrame, JointState, TorqueSample, MAX_CHANNELS, MSG_VERSION};

/// First bytes of every native file.
pub const MAGIC: &[u8; 8] = b"EMGELBOW";
/// Version of this container layout.
pub const FORMAT_VERSION: u16 = 1;
/// No frame is longer: an EMG block of 32 × 16 samples takes about 2 KiB.
pub const MAX_FRAME_BYTES: u32 = 64 * 1024;
/// Highest EMG rate a header may state; anything above is a damaged header.
pub(super) const MAX_SAMPLE_RATE_HZ: f64 = 1.0e6;
/// File name extension the project uses for the native format.
pub const EXTENSION: &str = "emgrec";

/// Magic, format version, header length, header CRC.
pub(super) const PREAMBLE_BYTES: usize = 8 + 2 + 4 + 4;
/// Payload length, its CRC, payload CRC.
pub(super) const FRAME_HEAD_BYTES: usize = 12;

/// What the file holds, stated once before the frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NativeHeader {
    /// [`MSG_VERSION`] when written; a reader takes any version with the same layouts.
    pub msg_version: u32,
    /// Rate of the EMG blocks.
    pub sample_rate_hz: f64,
    pub channel_labels: Vec<String>,
    pub units: Vec<String>,
    /// Order of the `activation` and `force_n` entries of a torque record (`TorqueSample`): TRIlong..BRA.
    pub muscle_order: Vec<String>,
}

impl NativeHeader {
    /// A header for this build: current `MSG_VERSION` and the interface's muscle order.
    pub fn new(sample_rate_hz: f64, channel_labels: Vec<String>, units: Vec<String>) -> Self {
        Self {
            msg_version: MSG_VERSION,
            sample_rate_hz,
            channel_labels,
            units,
            muscle_order: interface_muscle_order(),
        }
    }
}

/// The muscle order of this build's torque records.
pub(super) fn interface_muscle_order() -> Vec<String> {
    nms_core::Muscle::ALL
        .iter()
        .map(|m| m.name().to_string())
        .collect()
}

/// A block of EMG samples as an `EmgFrame` carries it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmgBlock {
    /// CLOCK_MONOTONIC time of the first sample.
    pub t_ns: u64,
    pub sample_rate_hz: f32,
    pub n_channels: u32,
    /// Sample-major, volts: `samples[s * n_channels + c]`.
    pub samples: Vec<f32>,
}

impl From<&EmgFrame> for EmgBlock {
    /// The channels and samples in use, without the frame's padding to [`MAX_CHANNELS`].
    fn from(frame: &EmgFrame) -> Self {
        let n_channels = frame.channels_in_use();
        let samples = (0..frame.samples_in_use())
            .flat_map(|s| {
                frame.samples[s * MAX_CHANNELS..s * MAX_CHANNELS + n_channels]
                    .iter()
                    .copied()
            })
            .collect();
        Self {
            t_ns: frame.t_ns,
            sample_rate_hz: frame.sample_rate_hz,
            n_channels: n_channels as u32,
            samples,
        }
    }
}

/// A `JointState` without its sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointRecord {
    pub t_ns: u64,
    /// Elbow flexion, 0 = full extension.
    pub angle_rad: f64,
    pub velocity_rad_s: f64,
}

impl From<&JointState> for JointRecord {
    fn from(s: &JointState) -> Self {
        Self {
            t_ns: s.t_ns,
            angle_rad: s.angle_rad,
            velocity_rad_s: s.velocity_rad_s,
        }
    }
}

/// One frame of a native file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum NativeRecord {
    Emg(EmgBlock),
    Joint(JointRecord),
    /// As `rt-node run` publishes it.
    Torque(TorqueSample),
}

/// The bytes before the header: magic, format version, the header's length and its CRC-32.
pub(super) fn preamble(header_bytes: &[u8]) -> [u8; PREAMBLE_BYTES] {
    let header_len = u32::try_from(header_bytes.len()).expect("header under 4 GiB");
    let mut out = [0; PREAMBLE_BYTES];
    out[..8].copy_from_slice(MAGIC);
    out[8..10].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
    out[10..14].copy_from_slice(&header_len.to_le_bytes());
    out[14..].copy_from_slice(&crc32fast::hash(header_bytes).to_le_bytes());
    out
}

/// The bytes before a frame's payload of `len` bytes: the length, the CRC-32 of those four
/// bytes, and the CRC-32 of the payload.
pub(super) fn frame_head(len: u32, payload: &[u8]) -> [u8; FRAME_HEAD_BYTES] {
    let len_bytes = len.to_le_bytes();
    let mut out = [0; FRAME_HEAD_BYTES];
    out[..4].copy_from_slice(&len_bytes);
    out[4..8].copy_from_slice(&crc32fast::hash(&len_bytes).to_le_bytes());
    out[8..].copy_from_slice(&crc32fast::hash(payload).to_le_bytes());
    out
}
