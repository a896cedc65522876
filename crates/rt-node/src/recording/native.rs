//! The project's own recording format, written by `rt-node record` and read by `replay`.
//!
//! Layout (all integers little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `EMGELBOW` |
//! | 2 | format version ([`FORMAT_VERSION`]) |
//! | 4 | header length H |
//! | 4 | CRC-32 of the H header bytes |
//! | H | [`NativeHeader`], postcard: `MSG_VERSION`, sample rate, channel labels and units, muscle order |
//! | … | frames: length L (4 bytes), CRC-32 of those 4 length bytes (4), CRC-32 of the payload (4), L payload bytes: one [`NativeRecord`], postcard |
//!
//! The header carries the message-layout version and the muscle order, so a reader can refuse a
//! file whose records it would misread (the iceoryx2 record-and-replay header does the same).
//!
//! Reading: a file that ends inside a frame (the recorder was killed) reads up to the last whole
//! frame and says so in [`NativeFile::truncation`] and in [`LoadWarning::Truncated`]; a frame
//! whose length or payload fails its CRC, whose length exceeds [`MAX_FRAME_BYTES`] or whose
//! payload does not decode is an error naming the frame index and byte offset. The length has a
//! CRC of its own so that a damaged length pointing past the end of the file is not mistaken for
//! a cut file.
//!
//! Compatibility: a file is read only by a build with the same [`FORMAT_VERSION`] and
//! [`MSG_VERSION`]; there is no promise across versions.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{AngleTrack, EmgData, LoadWarning, Recording, RecordingError};
use crate::messages::TorqueSample;

/// First bytes of every native file.
pub const MAGIC: &[u8; 8] = b"EMGELBOW";
/// Version of this container layout.
pub const FORMAT_VERSION: u16 = 1;
/// The message layouts' version (interfaces.md), which the records mirror.
pub use crate::messages::MSG_VERSION;
/// No frame is longer: an EMG block of 32 × 16 samples takes about 2 KiB.
pub const MAX_FRAME_BYTES: u32 = 64 * 1024;
/// File name extension the project uses for the native format.
pub const EXTENSION: &str = "emgrec";
/// Highest EMG rate a header may state; anything above is a damaged header.
const MAX_SAMPLE_RATE_HZ: f64 = 1.0e6;
/// A gap between EMG blocks longer than this many samples is an error rather than NaN filling.
const MAX_GAP_SAMPLES: u64 = 10_000_000;

const PREAMBLE_BYTES: usize = 8 + 2 + 4 + 4;
const FRAME_HEAD_BYTES: usize = 12;

/// What the file holds, stated once before the frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NativeHeader {
    /// Must equal [`MSG_VERSION`].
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

fn interface_muscle_order() -> Vec<String> {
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

/// A `JointState` without its sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointRecord {
    pub t_ns: u64,
    /// Elbow flexion, 0 = full extension.
    pub angle_rad: f64,
    pub velocity_rad_s: f64,
}

impl From<&crate::messages::JointState> for JointRecord {
    fn from(s: &crate::messages::JointState) -> Self {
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

/// Where a cut file stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Truncation {
    /// Whole frames read.
    pub frames_read: u64,
    /// Offset of the incomplete frame.
    pub byte_offset: u64,
    /// Bytes from there to the end of the file.
    pub bytes_ignored: u64,
}

/// A native file read into memory.
#[derive(Debug, Clone, PartialEq)]
pub struct NativeFile {
    pub header: NativeHeader,
    pub records: Vec<NativeRecord>,
    /// `Some` if the file ends inside a frame.
    pub truncation: Option<Truncation>,
}

impl NativeFile {
    /// Reads a native file from disk.
    pub fn read(path: impl AsRef<Path>) -> Result<NativeFile, RecordingError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| RecordingError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&bytes, path)
    }

    /// Decodes a native file held in memory; `path` names it in messages.
    pub fn parse(data: &[u8], path: &Path) -> Result<NativeFile, RecordingError> {
        let header_error = |byte_offset: usize, field: &'static str, problem: String| {
            RecordingError::NativeHeader {
                path: path.to_path_buf(),
                byte_offset: byte_offset as u64,
                field,
                problem,
            }
        };
        if data.len() < PREAMBLE_BYTES {
            return Err(header_error(
                data.len(),
                "preamble",
                format!(
                    "file is {} bytes, shorter than the {PREAMBLE_BYTES}-byte preamble",
                    data.len()
                ),
            ));
        }
        if &data[..8] != MAGIC {
            return Err(header_error(
                0,
                "magic",
                "not a native recording (no `EMGELBOW`)".into(),
            ));
        }
        let version = u16::from_le_bytes([data[8], data[9]]);
        if version != FORMAT_VERSION {
            return Err(header_error(
                8,
                "format version",
                format!("{version}, this build reads {FORMAT_VERSION}"),
            ));
        }
        let header_len = u32_at(data, 10) as usize;
        let header_crc = u32_at(data, 14);
        let header_end = PREAMBLE_BYTES
            .checked_add(header_len)
            .filter(|&e| e <= data.len())
            .ok_or_else(|| {
                header_error(
                    10,
                    "header length",
                    format!(
                        "{header_len} bytes, but the file ends at byte {}",
                        data.len()
                    ),
                )
            })?;
        let header_bytes = &data[PREAMBLE_BYTES..header_end];
        if crc32fast::hash(header_bytes) != header_crc {
            return Err(header_error(
                PREAMBLE_BYTES,
                "header",
                "CRC-32 mismatch".into(),
            ));
        }
        let header: NativeHeader = postcard::from_bytes(header_bytes)
            .map_err(|e| header_error(PREAMBLE_BYTES, "header", format!("does not decode: {e}")))?;
        if header.msg_version != MSG_VERSION {
            return Err(header_error(
                PREAMBLE_BYTES,
                "msg_version",
                format!("{}, this build reads {MSG_VERSION}", header.msg_version),
            ));
        }
        if header.muscle_order != interface_muscle_order() {
            return Err(header_error(
                PREAMBLE_BYTES,
                "muscle_order",
                format!(
                    "{:?}, expected {:?}",
                    header.muscle_order,
                    interface_muscle_order()
                ),
            ));
        }
        if !(header.sample_rate_hz > 0.0 && header.sample_rate_hz <= MAX_SAMPLE_RATE_HZ) {
            return Err(header_error(
                PREAMBLE_BYTES,
                "sample_rate_hz",
                format!(
                    "{} Hz is not in (0, {MAX_SAMPLE_RATE_HZ}]",
                    header.sample_rate_hz
                ),
            ));
        }
        if header.units.len() != header.channel_labels.len() {
            return Err(header_error(
                PREAMBLE_BYTES,
                "units",
                format!(
                    "{} units for {} channels",
                    header.units.len(),
                    header.channel_labels.len()
                ),
            ));
        }

        let mut records = Vec::new();
        let mut offset = header_end;
        let mut truncation = None;
        while offset < data.len() {
            let frame_error = |problem: String| RecordingError::NativeFrame {
                path: path.to_path_buf(),
                frame_index: records.len() as u64,
                byte_offset: offset as u64,
                problem,
            };
            let remaining = data.len() - offset;
            let cut = |records: &Vec<NativeRecord>| Truncation {
                frames_read: records.len() as u64,
                byte_offset: offset as u64,
                bytes_ignored: remaining as u64,
            };
            if remaining < 8 {
                truncation = Some(cut(&records));
                break;
            }
            let len = u32_at(data, offset);
            if crc32fast::hash(&data[offset..offset + 4]) != u32_at(data, offset + 4) {
                return Err(frame_error("length fails its CRC-32".into()));
            }
            if len > MAX_FRAME_BYTES {
                return Err(frame_error(format!(
                    "length {len} exceeds the maximum {MAX_FRAME_BYTES}"
                )));
            }
            let frame_end = offset + FRAME_HEAD_BYTES + len as usize;
            if frame_end > data.len() {
                truncation = Some(cut(&records));
                break;
            }
            if crc32fast::hash(&data[offset + FRAME_HEAD_BYTES..frame_end])
                != u32_at(data, offset + 8)
            {
                return Err(frame_error("payload fails its CRC-32".into()));
            }
            let payload = &data[offset + FRAME_HEAD_BYTES..frame_end];
            let (record, rest): (NativeRecord, _) = postcard::take_from_bytes(payload)
                .map_err(|e| frame_error(format!("does not decode: {e}")))?;
            if !rest.is_empty() {
                return Err(frame_error(format!(
                    "{} bytes after the record",
                    rest.len()
                )));
            }
            records.push(record);
            offset = frame_end;
        }
        Ok(NativeFile {
            header,
            records,
            truncation,
        })
    }

    /// The EMG blocks as one uniform stream (NaN across a gap between blocks, with a warning),
    /// the joint states as the angle track; torque records are not part of a [`Recording`].
    pub fn into_recording(self, path: &Path) -> Result<Recording, RecordingError> {
        let n_channels = self.header.channel_labels.len();
        let rate = self.header.sample_rate_hz;
        let mut samples: Vec<f64> = Vec::new();
        let mut t0_ns: Option<u64> = None;
        let mut angle = AngleTrack {
            source_label: "joint states".into(),
            times_s: Vec::new(),
            elbow_angle_deg: Vec::new(),
        };
        let mut warnings = Vec::new();
        for (index, record) in self.records.iter().enumerate() {
            let frame_error = |problem: String| RecordingError::NativeFrame {
                path: path.to_path_buf(),
                frame_index: index as u64,
                byte_offset: 0,
                problem,
            };
            match record {
                NativeRecord::Emg(block) => {
                    if block.n_channels as usize != n_channels
                        || block.samples.len() % n_channels.max(1) != 0
                    {
                        return Err(frame_error(format!(
                            "EMG block of {} channels and {} values; the header has {n_channels} channels",
                            block.n_channels,
                            block.samples.len()
                        )));
                    }
                    let rate_error = (block.sample_rate_hz as f64 - rate).abs() / rate;
                    // f32 against the header's f64: 1e-6 is ten f32 roundings.
                    let rate_matches = rate_error <= 1e-6; // false for NaN
                    if !rate_matches {
                        return Err(frame_error(format!(
                            "EMG block at {} Hz; the header says {rate} Hz",
                            block.sample_rate_hz
                        )));
                    }
                    let t0 = *t0_ns.get_or_insert(block.t_ns);
                    let have = (samples.len() / n_channels.max(1)) as f64;
                    let position = (block.t_ns as f64 - t0 as f64) * 1e-9 * rate;
                    let gap = (position - have).round();
                    if gap < 0.0 {
                        return Err(frame_error(format!(
                            "EMG block at {} ns overlaps the previous one",
                            block.t_ns
                        )));
                    }
                    if gap > 0.0 {
                        if gap > MAX_GAP_SAMPLES as f64 {
                            return Err(frame_error(format!(
                                "gap of {gap} samples before this EMG block"
                            )));
                        }
                        warnings.push(LoadWarning::EmgGap {
                            frame_index: index as u64,
                            missing_samples: gap as u64,
                        });
                        samples.resize(samples.len() + gap as usize * n_channels, f64::NAN);
                    }
                    samples.extend(block.samples.iter().map(|&v| v as f64));
                }
                NativeRecord::Joint(joint) => {
                    let t_s = joint.t_ns as f64 * 1e-9;
                    if angle.times_s.last().is_some_and(|&last| t_s <= last) {
                        return Err(frame_error(format!(
                            "joint state at {} ns does not advance",
                            joint.t_ns
                        )));
                    }
                    angle.times_s.push(t_s);
                    angle.elbow_angle_deg.push(joint.angle_rad.to_degrees());
                }
                NativeRecord::Torque(_) => {}
            }
        }
        if let Some(t) = self.truncation {
            warnings.push(LoadWarning::Truncated {
                frames_read: t.frames_read,
                byte_offset: t.byte_offset,
                bytes_ignored: t.bytes_ignored,
            });
        }
        Ok(Recording {
            source: path.to_path_buf(),
            emg: EmgData {
                sample_rate_hz: rate,
                labels: self.header.channel_labels,
                units: self.header.units,
                t0_s: t0_ns.unwrap_or(0) as f64 * 1e-9,
                samples,
            },
            angle: Some(angle).filter(|a| !a.times_s.is_empty()),
            warnings,
        })
    }
}

fn u32_at(data: &[u8], offset: usize) -> u32 {
    u32::from_le_bytes(data[offset..offset + 4].try_into().expect("4 bytes"))
}

/// Writes a native file frame by frame. Not for the 1 kHz thread: it allocates and blocks.
pub struct NativeWriter {
    path: PathBuf,
    out: BufWriter<File>,
    payload: Vec<u8>,
    frames: u64,
}

impl NativeWriter {
    /// Creates (or truncates) `path` and writes the preamble and header.
    pub fn create(
        path: impl AsRef<Path>,
        header: &NativeHeader,
    ) -> Result<NativeWriter, RecordingError> {
        let path = path.as_ref().to_path_buf();
        let write_error = |source| RecordingError::Write {
            path: path.clone(),
            source,
        };
        let file = File::create(&path).map_err(write_error)?;
        let mut out = BufWriter::new(file);
        let header_bytes = postcard::to_stdvec(header).expect("a header always serializes");
        let header_len = u32::try_from(header_bytes.len()).expect("header under 4 GiB");
        out.write_all(MAGIC)
            .and_then(|_| out.write_all(&FORMAT_VERSION.to_le_bytes()))
            .and_then(|_| out.write_all(&header_len.to_le_bytes()))
            .and_then(|_| out.write_all(&crc32fast::hash(&header_bytes).to_le_bytes()))
            .and_then(|_| out.write_all(&header_bytes))
            .map_err(write_error)?;
        Ok(NativeWriter {
            path,
            out,
            payload: Vec::with_capacity(4096),
            frames: 0,
        })
    }

    /// Appends one frame. An EMG block whose values do not fill whole samples, or a record over
    /// [`MAX_FRAME_BYTES`], is refused (`InvalidInput`) and nothing is written.
    pub fn write_frame(&mut self, record: &NativeRecord) -> Result<(), RecordingError> {
        let invalid = |message: String| RecordingError::Write {
            path: self.path.clone(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, message),
        };
        if let NativeRecord::Emg(block) = record {
            if block.n_channels == 0 || block.samples.len() % block.n_channels as usize != 0 {
                return Err(invalid(format!(
                    "frame {}: {} values do not fill samples of {} channels",
                    self.frames,
                    block.samples.len(),
                    block.n_channels
                )));
            }
        }
        self.payload.clear();
        let payload = postcard::to_extend(record, std::mem::take(&mut self.payload))
            .expect("records always serialize");
        let len = u32::try_from(payload.len())
            .ok()
            .filter(|&l| l <= MAX_FRAME_BYTES)
            .ok_or_else(|| {
                invalid(format!(
                    "frame {}: {} bytes exceed the maximum {MAX_FRAME_BYTES}",
                    self.frames,
                    payload.len()
                ))
            })?;
        let len_bytes = len.to_le_bytes();
        let result = self
            .out
            .write_all(&len_bytes)
            .and_then(|_| {
                self.out
                    .write_all(&crc32fast::hash(&len_bytes).to_le_bytes())
            })
            .and_then(|_| self.out.write_all(&crc32fast::hash(&payload).to_le_bytes()))
            .and_then(|_| self.out.write_all(&payload));
        self.payload = payload;
        result.map_err(|source| RecordingError::Write {
            path: self.path.clone(),
            source,
        })?;
        self.frames += 1;
        Ok(())
    }

    /// Flushes and syncs the file; returns the number of frames written.
    pub fn finish(self) -> Result<u64, RecordingError> {
        let path = self.path;
        let file = self.out.into_inner().map_err(|e| RecordingError::Write {
            path: path.clone(),
            source: e.into_error(),
        })?;
        file.sync_all()
            .map_err(|source| RecordingError::Write { path, source })?;
        Ok(self.frames)
    }
}
