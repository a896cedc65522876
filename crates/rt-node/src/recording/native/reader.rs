//! Reading a native file: the preamble and header checked against this build, the frames up to
//! the last whole one, and their conversion into a [`Recording`].

use std::path::Path;

use super::format::{
    interface_muscle_order, NativeHeader, NativeRecord, FORMAT_VERSION, FRAME_HEAD_BYTES, MAGIC,
    MAX_FRAME_BYTES, MAX_SAMPLE_RATE_HZ, PREAMBLE_BYTES,
};
use super::timeline::{EmgTimeline, JointTimeline};
use crate::messages::{MSG_VERSION, OLDEST_SAME_LAYOUT_VERSION};
use crate::recording::data::{AngleTrack, EmgData, LoadWarning, Recording};
use crate::recording::error::RecordingError;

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
    /// Byte offset of each record's frame in the file, for messages.
    pub offsets: Vec<u64>,
    /// `Some` if the file ends inside a frame.
    pub truncation: Option<Truncation>,
}

impl NativeFile {
    /// Reads a native file from disk.
    pub fn read(path: impl AsRef<Path>) -> Result<NativeFile, RecordingError> {
        let path = path.as_ref();
        let bytes = crate::input_file::read(path)?;
        Self::parse(&bytes, path)
    }

    /// Decodes a native file held in memory; `path` names it in messages.
    pub fn parse(data: &[u8], path: &Path) -> Result<NativeFile, RecordingError> {
        let (header, header_end) = read_header(data, path)?;
        read_frames(header, data, header_end, path)
    }

    /// The EMG blocks as one uniform stream (NaN across a gap between blocks, with a warning),
    /// the joint states as the angle track; torque records are not part of a [`Recording`].
    pub fn into_recording(self, path: &Path) -> Result<Recording, RecordingError> {
        let n_channels = self.header.channel_labels.len();
        let mut emg_clock = EmgTimeline::new(self.header.sample_rate_hz, n_channels);
        let mut joint_clock = JointTimeline::default();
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
                byte_offset: self.offsets[index],
                problem,
            };
            match record {
                NativeRecord::Emg(block) => {
                    let gap = emg_clock.place(block).map_err(frame_error)?;
                    t0_ns.get_or_insert(block.t_ns);
                    if gap > 0 {
                        warnings.push(LoadWarning::EmgGap {
                            frame_index: index as u64,
                            missing_samples: gap,
                        });
                        samples.resize(samples.len() + gap as usize * n_channels, f64::NAN);
                    }
                    samples.extend(block.samples.iter().map(|&v| v as f64));
                }
                NativeRecord::Joint(joint) => {
                    let t_s = joint_clock.place(joint).map_err(frame_error)?;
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
                sample_rate_hz: self.header.sample_rate_hz,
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

/// The preamble and header, checked against this build; returns the header and where the
/// frames start.
fn read_header(data: &[u8], path: &Path) -> Result<(NativeHeader, usize), RecordingError> {
    let error = |byte_offset: usize, field: &'static str, problem: String| {
        header_error(path, byte_offset, field, problem)
    };
    if data.len() < PREAMBLE_BYTES {
        return Err(error(
            data.len(),
            "preamble",
            format!(
                "file is {} bytes, shorter than the {PREAMBLE_BYTES}-byte preamble",
                data.len()
            ),
        ));
    }
    if &data[..8] != MAGIC {
        return Err(error(
            0,
            "magic",
            "not a native recording (no `EMGELBOW`)".into(),
        ));
    }
    let version = u16::from_le_bytes([data[8], data[9]]);
    if version != FORMAT_VERSION {
        return Err(error(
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
            error(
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
        return Err(error(PREAMBLE_BYTES, "header", "CRC-32 mismatch".into()));
    }
    let header: NativeHeader = postcard::from_bytes(header_bytes)
        .map_err(|e| error(PREAMBLE_BYTES, "header", format!("does not decode: {e}")))?;
    check_header(&header, path)?;
    Ok((header, header_end))
}

/// A decoded header this build can read records under: a `MSG_VERSION` with this build's
/// layouts, the same muscle order, a plausible rate, a unit per channel.
fn check_header(header: &NativeHeader, path: &Path) -> Result<(), RecordingError> {
    let error =
        |field: &'static str, problem: String| header_error(path, PREAMBLE_BYTES, field, problem);
    if !(OLDEST_SAME_LAYOUT_VERSION..=MSG_VERSION).contains(&header.msg_version) {
        return Err(error(
            "msg_version",
            format!(
                "{}, this build reads {OLDEST_SAME_LAYOUT_VERSION}..={MSG_VERSION}",
                header.msg_version
            ),
        ));
    }
    if header.muscle_order != interface_muscle_order() {
        return Err(error(
            "muscle_order",
            format!(
                "{:?}, expected {:?}",
                header.muscle_order,
                interface_muscle_order()
            ),
        ));
    }
    if !(header.sample_rate_hz > 0.0 && header.sample_rate_hz <= MAX_SAMPLE_RATE_HZ) {
        return Err(error(
            "sample_rate_hz",
            format!(
                "{} Hz is not in (0, {MAX_SAMPLE_RATE_HZ}]",
                header.sample_rate_hz
            ),
        ));
    }
    if header.units.len() != header.channel_labels.len() {
        return Err(error(
            "units",
            format!(
                "{} units for {} channels",
                header.units.len(),
                header.channel_labels.len()
            ),
        ));
    }
    Ok(())
}

fn header_error(
    path: &Path,
    byte_offset: usize,
    field: &'static str,
    problem: String,
) -> RecordingError {
    RecordingError::NativeHeader {
        path: path.to_path_buf(),
        byte_offset: byte_offset as u64,
        field,
        problem,
    }
}

/// The file under `header`: the frames from `offset` to the end, the byte offset of each, and
/// where a cut file stopped.
fn read_frames(
    header: NativeHeader,
    data: &[u8],
    mut offset: usize,
    path: &Path,
) -> Result<NativeFile, RecordingError> {
    let mut records = Vec::new();
    let mut offsets = Vec::new();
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
        if crc32fast::hash(&data[offset + FRAME_HEAD_BYTES..frame_end]) != u32_at(data, offset + 8)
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
        offsets.push(offset as u64);
        offset = frame_end;
    }
    Ok(NativeFile {
        header,
        records,
        offsets,
        truncation,
    })
}

fn u32_at(data: &[u8], offset: usize) -> u32 {
    u32::from_le_bytes(data[offset..offset + 4].try_into().expect("4 bytes"))
}
