//! C3D files (C3D User Guide, c3d.org): the POINT (marker) and ANALOG data.
//!
//! Written here because the Rust crate c3dio 0.8.0 returns `InvalidParameterData` on the
//! pyomeca test file (checked 2026-12; see `shared/data/emg/pyomeca_shoulder_elbow_c3d/README.md`).
//!
//! What is read:
//! - the header block (points, analog values per frame, frames, scale, data start, rate);
//! - the parameter section (processor type Intel, DEC or MIPS; groups and parameters);
//! - the data section, integer or floating-point (negative `POINT:SCALE`).
//!
//! Analog values become volts as the guide defines: `(raw − ANALOG:OFFSET[c]) ×
//! ANALOG:SCALE[c] × ANALOG:GEN_SCALE`, then × 1e-3 for channels whose `ANALOG:UNITS` is mV
//! (× 1e-6 for µV). A marker is invalid in a frame when its residual word is negative, a
//! coordinate is not finite, or all three coordinates are exactly 0 (how several writers mark a
//! gap). Time 0 is the first stored frame. Frame counts above 65535 (`TRIAL:ACTUAL_END_FIELD`)
//! are not supported.

use std::collections::HashMap;
use std::path::Path;

use super::table::shorten;
use super::{elbow_angle, volts_per_unit, EmgData, LoadWarning, Recording, RecordingError};
use crate::config::Markers;

/// Byte 1 of every C3D file.
pub const KEY_BYTE: u8 = 0x50;
const BLOCK: usize = 512;

/// A C3D file's point and analog data, decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct C3dFile {
    pub point_rate_hz: f64,
    pub analog_rate_hz: f64,
    pub n_frames: usize,
    pub point_labels: Vec<String>,
    /// `POINT:UNITS`, e.g. `"mm"`.
    pub point_units: String,
    /// `points[frame * point_labels.len() + p]`: position of marker `p`, `None` where invalid.
    pub points: Vec<Option<[f64; 3]>>,
    pub analog_labels: Vec<String>,
    /// Units after conversion: `"V"` for voltage channels, else `ANALOG:UNITS` as written.
    pub analog_units: Vec<String>,
    /// `analog[s * analog_labels.len() + c]`, scaled (volts for voltage channels).
    pub analog: Vec<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Processor {
    Intel,
    Dec,
    Mips,
}

/// Reads numbers in the file's processor format, with the byte offset for errors.
struct Bytes<'a> {
    data: &'a [u8],
    processor: Processor,
    path: &'a Path,
}

impl<'a> Bytes<'a> {
    fn error(&self, offset: usize, field: &str, problem: impl Into<String>) -> RecordingError {
        RecordingError::C3d {
            path: self.path.to_path_buf(),
            byte_offset: offset as u64,
            field: field.to_string(),
            problem: problem.into(),
        }
    }

    fn slice(&self, offset: usize, len: usize, field: &str) -> Result<&'a [u8], RecordingError> {
        offset
            .checked_add(len)
            .and_then(|end| self.data.get(offset..end))
            .ok_or_else(|| {
                self.error(
                    offset,
                    field,
                    format!(
                        "file ends at byte {}, {len} bytes needed here",
                        self.data.len()
                    ),
                )
            })
    }

    fn u8(&self, offset: usize, field: &str) -> Result<u8, RecordingError> {
        Ok(self.slice(offset, 1, field)?[0])
    }

    fn i8(&self, offset: usize, field: &str) -> Result<i8, RecordingError> {
        Ok(self.u8(offset, field)? as i8)
    }

    fn u16(&self, offset: usize, field: &str) -> Result<u16, RecordingError> {
        let b: [u8; 2] = self.slice(offset, 2, field)?.try_into().expect("2 bytes");
        Ok(self.u16_of(b))
    }

    fn u16_of(&self, b: [u8; 2]) -> u16 {
        match self.processor {
            Processor::Intel | Processor::Dec => u16::from_le_bytes(b),
            Processor::Mips => u16::from_be_bytes(b),
        }
    }

    fn i16(&self, offset: usize, field: &str) -> Result<i16, RecordingError> {
        Ok(self.u16(offset, field)? as i16)
    }

    fn f32(&self, offset: usize, field: &str) -> Result<f32, RecordingError> {
        let b: [u8; 4] = self.slice(offset, 4, field)?.try_into().expect("4 bytes");
        Ok(self.f32_of(b))
    }

    fn f32_of(&self, b: [u8; 4]) -> f32 {
        match self.processor {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Mips => f32::from_be_bytes(b),
            // VAX F_floating: two little-endian 16-bit words, sign and exponent in the first;
            // exponent bias 128 and mantissa 0.1f, hence IEEE bits / 4.
            Processor::Dec => {
                let high = u16::from_le_bytes([b[0], b[1]]) as u32;
                let low = u16::from_le_bytes([b[2], b[3]]) as u32;
                f32::from_bits((high << 16) | low) / 4.0
            }
        }
    }
}

/// One parameter: its type (-1 char, 1 byte, 2 int16, 4 float), dimensions and raw data.
struct Parameter<'a> {
    data_type: i8,
    dims: Vec<usize>,
    data: &'a [u8],
    offset: usize,
}

/// The parameter section, keyed by `GROUP:NAME` in upper case.
struct Parameters<'a> {
    by_name: HashMap<String, Parameter<'a>>,
}

impl<'a> Parameters<'a> {
    fn parse(bytes: &Bytes<'a>, start: usize) -> Result<Self, RecordingError> {
        let mut groups: HashMap<u8, String> = HashMap::new();
        let mut pending: Vec<(u8, String, Parameter<'a>)> = Vec::new();
        let mut pos = start + 4;
        loop {
            let name_len = bytes.i8(pos, "parameter name length")?.unsigned_abs() as usize;
            if name_len == 0 {
                break;
            }
            let id = bytes.i8(pos + 1, "parameter group id")?;
            let name_bytes = bytes.slice(pos + 2, name_len, "parameter name")?;
            let name = shorten(&printable(name_bytes)).trim().to_ascii_uppercase();
            let offset_pos = pos + 2 + name_len;
            let next_offset = bytes.i16(offset_pos, "parameter offset to next")?;
            if id < 0 {
                groups.insert(id.unsigned_abs(), name);
            } else if id > 0 {
                let field = format!("parameter {name}");
                let data_type = bytes.i8(offset_pos + 2, &field)?;
                if ![-1, 1, 2, 4].contains(&data_type) {
                    return Err(bytes.error(
                        offset_pos + 2,
                        &field,
                        format!("data type {data_type} is not -1, 1, 2 or 4"),
                    ));
                }
                let n_dims = bytes.u8(offset_pos + 3, &field)? as usize;
                let dims: Vec<usize> = bytes
                    .slice(offset_pos + 4, n_dims, &field)?
                    .iter()
                    .map(|&d| d as usize)
                    .collect();
                let len = dims
                    .iter()
                    .try_fold(data_type.unsigned_abs() as usize, |n, &d| n.checked_mul(d))
                    .ok_or_else(|| bytes.error(offset_pos + 4, &field, "dimensions overflow"))?;
                let data_pos = offset_pos + 4 + n_dims;
                let data = bytes.slice(data_pos, len, &field)?;
                pending.push((
                    id.unsigned_abs(),
                    name,
                    Parameter {
                        data_type,
                        dims,
                        data,
                        offset: data_pos,
                    },
                ));
            }
            if next_offset == 0 {
                break; // 0 marks the last parameter
            }
            if next_offset < 0 {
                // Records only point forward; a negative offset is damage (0xFFFF in an
                // erased section), not an end marker.
                return Err(bytes.error(
                    offset_pos,
                    "parameter offset to next",
                    format!("{next_offset}: records only point forward"),
                ));
            }
            pos = offset_pos + next_offset as usize;
        }
        if !groups.values().any(|g| g == "POINT") {
            // Every writer stores the POINT group (USED, SCALE, RATE, DATA_START); without it
            // the header alone would give frames with unknown labels and scales.
            return Err(bytes.error(start, "parameter section", "no POINT group"));
        }
        let mut by_name = HashMap::new();
        for (group_id, name, parameter) in pending {
            let group = groups
                .get(&group_id)
                .cloned()
                .unwrap_or_else(|| format!("#{group_id}"));
            by_name.insert(format!("{group}:{name}"), parameter);
        }
        Ok(Self { by_name })
    }

    fn get(&self, key: &str) -> Option<&Parameter<'a>> {
        self.by_name.get(key)
    }

    /// A numeric parameter as f64 values, whatever its stored type.
    fn numbers(&self, bytes: &Bytes<'a>, key: &str) -> Result<Option<Vec<f64>>, RecordingError> {
        let Some(p) = self.get(key) else {
            return Ok(None);
        };
        let values = match p.data_type {
            1 => p.data.iter().map(|&b| b as i8 as f64).collect(),
            2 => p
                .data
                .chunks_exact(2)
                .map(|c| bytes.u16_of([c[0], c[1]]) as i16 as f64)
                .collect(),
            4 => p
                .data
                .chunks_exact(4)
                .map(|c| bytes.f32_of([c[0], c[1], c[2], c[3]]) as f64)
                .collect(),
            _ => return Err(bytes.error(p.offset, key, "expected a number, found characters")),
        };
        Ok(Some(values))
    }

    /// Like [`numbers`](Self::numbers), continued by `KEY2`, `KEY3`, … for more than 255 entries.
    fn numbers_continued(
        &self,
        bytes: &Bytes<'a>,
        key: &str,
    ) -> Result<Option<Vec<f64>>, RecordingError> {
        let Some(mut values) = self.numbers(bytes, key)? else {
            return Ok(None);
        };
        for k in 2.. {
            match self.numbers(bytes, &format!("{key}{k}"))? {
                Some(more) => values.extend(more),
                None => break,
            }
        }
        Ok(Some(values))
    }

    /// The first value of a numeric parameter.
    fn number(&self, bytes: &Bytes<'a>, key: &str) -> Result<Option<f64>, RecordingError> {
        Ok(self.numbers(bytes, key)?.and_then(|v| v.first().copied()))
    }

    /// A character parameter as strings (one per column of a 2-D array), continued by `KEY2`, ….
    fn strings(&self, bytes: &Bytes<'a>, key: &str) -> Result<Option<Vec<String>>, RecordingError> {
        let one = |key: &str| -> Result<Option<Vec<String>>, RecordingError> {
            let Some(p) = self.get(key) else {
                return Ok(None);
            };
            if p.data_type != -1 {
                return Err(bytes.error(p.offset, key, "expected characters, found numbers"));
            }
            let width = p.dims.first().copied().unwrap_or(p.data.len()).max(1);
            Ok(Some(
                p.data
                    .chunks(width)
                    .map(|c| printable(c).trim().to_string())
                    .collect(),
            ))
        };
        let Some(mut values) = one(key)? else {
            return Ok(None);
        };
        for k in 2.. {
            match one(&format!("{key}{k}"))? {
                Some(more) => values.extend(more),
                None => break,
            }
        }
        Ok(Some(values))
    }
}

impl C3dFile {
    /// Decodes a C3D file held in memory; `path` names it in messages.
    pub fn parse(data: &[u8], path: &Path) -> Result<C3dFile, RecordingError> {
        let mut bytes = Bytes {
            data,
            processor: Processor::Intel,
            path,
        };
        bytes.slice(0, BLOCK, "header")?;
        if data[1] != KEY_BYTE {
            return Err(bytes.error(1, "header key", format!("0x{:02x}, expected 0x50", data[1])));
        }
        let parameter_block = data[0] as usize;
        if parameter_block == 0 {
            return Err(bytes.error(0, "header parameter block", "0; blocks count from 1"));
        }
        let parameter_start = (parameter_block - 1) * BLOCK;
        let processor_code = bytes.u8(parameter_start + 3, "processor type")?;
        bytes.processor = match processor_code {
            84 => Processor::Intel,
            85 => Processor::Dec,
            86 => Processor::Mips,
            other => {
                return Err(bytes.error(
                    parameter_start + 3,
                    "processor type",
                    format!("{other}, expected 84, 85 or 86"),
                ))
            }
        };
        let parameters = Parameters::parse(&bytes, parameter_start)?;

        let header_points = bytes.u16(2, "header point count")? as usize;
        let analog_per_frame = bytes.u16(4, "header analog values per frame")? as usize;
        let first_frame = bytes.u16(6, "header first frame")? as usize;
        let last_frame = bytes.u16(8, "header last frame")? as usize;
        let header_scale = bytes.f32(12, "header scale")? as f64;
        let header_data_start = bytes.u16(16, "header data start")? as usize;
        let header_spf = bytes.u16(18, "header analog samples per frame")? as usize;
        let header_rate = bytes.f32(20, "header frame rate")? as f64;

        let n_frames = (last_frame + 1)
            .checked_sub(first_frame)
            .filter(|&n| n > 0)
            .ok_or_else(|| {
                bytes.error(
                    6,
                    "header frames",
                    format!("last frame {last_frame} before first frame {first_frame}"),
                )
            })?;
        let n_points = match parameters.number(&bytes, "POINT:USED")? {
            Some(n) => n as u16 as usize,
            None => header_points,
        };
        let point_scale = parameters
            .number(&bytes, "POINT:SCALE")?
            .unwrap_or(header_scale);
        let is_float = point_scale < 0.0;
        let data_start_block = match parameters.number(&bytes, "POINT:DATA_START")? {
            Some(b) if b >= 1.0 => b as u16 as usize,
            _ => header_data_start,
        };
        if data_start_block == 0 {
            return Err(bytes.error(16, "header data start", "block 0; blocks count from 1"));
        }
        let point_rate_hz = parameters
            .number(&bytes, "POINT:RATE")?
            .unwrap_or(header_rate);
        if !(point_rate_hz.is_finite() && point_rate_hz > 0.0) {
            return Err(bytes.error(
                20,
                "POINT:RATE",
                format!("{point_rate_hz} Hz is not a positive rate"),
            ));
        }

        let n_analog = match parameters.number(&bytes, "ANALOG:USED")? {
            Some(n) => n as u16 as usize,
            None if header_spf > 0 => analog_per_frame / header_spf,
            None => 0,
        };
        let samples_per_frame = match (n_analog, header_spf) {
            (0, _) => 0,
            (_, 0) => analog_per_frame / n_analog,
            (_, spf) => spf,
        };
        if n_analog * samples_per_frame != analog_per_frame {
            return Err(bytes.error(
                4,
                "header analog values per frame",
                format!("{analog_per_frame} is not ANALOG:USED {n_analog} × {samples_per_frame} samples per frame"),
            ));
        }

        let point_labels = labels(&parameters, &bytes, "POINT:LABELS", n_points, "P")?;
        let point_units = parameters
            .strings(&bytes, "POINT:UNITS")?
            .and_then(|u| u.into_iter().next())
            .unwrap_or_default();
        let analog_labels = labels(&parameters, &bytes, "ANALOG:LABELS", n_analog, "A")?;
        let mut analog_units = parameters
            .strings(&bytes, "ANALOG:UNITS")?
            .unwrap_or_default();
        analog_units.resize(n_analog, String::new());
        let scales = per_channel(&parameters, &bytes, "ANALOG:SCALE", n_analog, 1.0)?;
        let unsigned = parameters
            .strings(&bytes, "ANALOG:FORMAT")?
            .is_some_and(|f| {
                f.first()
                    .is_some_and(|s| s.eq_ignore_ascii_case("UNSIGNED"))
            });
        let mut offsets = per_channel(&parameters, &bytes, "ANALOG:OFFSET", n_analog, 0.0)?;
        if unsigned {
            offsets
                .iter_mut()
                .for_each(|o| *o = *o as i16 as u16 as f64);
        }
        let gen_scale = parameters
            .number(&bytes, "ANALOG:GEN_SCALE")?
            .unwrap_or(1.0);
        let to_volts: Vec<f64> = analog_units
            .iter()
            .map(|u| volts_per_unit(u).unwrap_or(1.0))
            .collect();
        let gains: Vec<f64> = scales
            .iter()
            .zip(&to_volts)
            .map(|(s, v)| s * gen_scale * v)
            .collect();
        for unit in &mut analog_units {
            if volts_per_unit(unit).is_some() {
                *unit = "V".into();
            }
        }

        // The data section: per frame, 4 words per point, then samples_per_frame × n_analog words.
        let word = if is_float { 4 } else { 2 };
        let frame_words = n_points * 4 + analog_per_frame;
        let frame_bytes = frame_words * word;
        let data_start = (data_start_block - 1) * BLOCK;
        let needed = n_frames
            .checked_mul(frame_bytes)
            .and_then(|n| n.checked_add(data_start));
        if needed.is_none_or(|end| end > data.len()) {
            let whole_frames = data.len().saturating_sub(data_start) / frame_bytes.max(1);
            return Err(bytes.error(
                data_start + whole_frames * frame_bytes,
                &format!("data frame {}", whole_frames + 1),
                format!(
                    "file ends at byte {}: {n_frames} frames of {frame_bytes} bytes need {} bytes from byte {data_start}",
                    data.len(),
                    n_frames as u128 * frame_bytes as u128
                ),
            ));
        }
        let read_value = |at: usize| -> f64 {
            let b = &data[at..at + word];
            if is_float {
                bytes.f32_of([b[0], b[1], b[2], b[3]]) as f64
            } else if unsigned {
                bytes.u16_of([b[0], b[1]]) as f64
            } else {
                bytes.u16_of([b[0], b[1]]) as i16 as f64
            }
        };
        let coordinate_scale = if is_float { 1.0 } else { point_scale };
        let mut points = Vec::with_capacity(n_frames * n_points);
        let mut analog = Vec::with_capacity(n_frames * analog_per_frame);
        for frame in 0..n_frames {
            let frame_start = data_start + frame * frame_bytes;
            for p in 0..n_points {
                let at = frame_start + p * 4 * word;
                let xyz = [
                    read_value(at),
                    read_value(at + word),
                    read_value(at + 2 * word),
                ]
                .map(|v| v * coordinate_scale);
                let residual = if is_float {
                    read_value(at + 3 * word)
                } else {
                    bytes.u16_of([data[at + 6], data[at + 7]]) as i16 as f64
                };
                let valid = residual >= 0.0 && xyz.iter().all(|v| v.is_finite()) && xyz != [0.0; 3];
                points.push(valid.then_some(xyz));
            }
            let analog_start = frame_start + n_points * 4 * word;
            for s in 0..samples_per_frame {
                for c in 0..n_analog {
                    let raw = read_value(analog_start + (s * n_analog + c) * word);
                    analog.push((raw - offsets[c]) * gains[c]);
                }
            }
        }
        Ok(C3dFile {
            point_rate_hz,
            analog_rate_hz: point_rate_hz * samples_per_frame as f64,
            n_frames,
            point_labels,
            point_units,
            points,
            analog_labels,
            analog_units,
            analog,
        })
    }

    /// The recording: every analog channel as EMG, and the elbow angle from the markers named in
    /// `markers` ([`elbow_angle`]); without those markers the angle is `None` and a warning says why.
    pub fn into_recording(
        self,
        path: &Path,
        markers: &Markers,
    ) -> Result<Recording, RecordingError> {
        let mut warnings = Vec::new();
        let angle = if self.point_labels.is_empty() {
            None
        } else {
            match elbow_angle::from_markers(&self, markers) {
                Ok((track, gaps)) => {
                    warnings.extend(gaps);
                    Some(track)
                }
                Err(problem) => {
                    warnings.push(LoadWarning::NoElbowAngle { problem });
                    None
                }
            }
        };
        Ok(Recording {
            source: path.to_path_buf(),
            emg: EmgData {
                sample_rate_hz: self.analog_rate_hz,
                labels: self.analog_labels,
                units: self.analog_units,
                t0_s: 0.0,
                samples: self.analog,
            },
            angle,
            warnings,
        })
    }
}

/// Text of a C3D character field: NUL padding dropped, other control characters shown as `?`
/// so that a damaged file cannot break an error message over several lines.
fn printable(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes)
        .trim_end_matches(['\0', ' '])
        .chars()
        .map(|c| if c.is_control() { '?' } else { c })
        .collect()
}

/// `n` labels from a LABELS parameter; missing or blank ones become `P3`, `A7`, ….
fn labels(
    parameters: &Parameters,
    bytes: &Bytes,
    key: &str,
    n: usize,
    prefix: &str,
) -> Result<Vec<String>, RecordingError> {
    let mut labels = parameters.strings(bytes, key)?.unwrap_or_default();
    labels.resize(n, String::new());
    for (i, label) in labels.iter_mut().enumerate() {
        if label.is_empty() {
            *label = format!("{prefix}{}", i + 1);
        }
    }
    Ok(labels)
}

/// `n` per-channel numbers (ANALOG:SCALE, ANALOG:OFFSET); absent parameter → `default` for all,
/// too short an array → error, since a guessed scale would give wrong volts.
fn per_channel(
    parameters: &Parameters,
    bytes: &Bytes,
    key: &str,
    n: usize,
    default: f64,
) -> Result<Vec<f64>, RecordingError> {
    match parameters.numbers_continued(bytes, key)? {
        None => Ok(vec![default; n]),
        Some(values) if values.len() >= n => Ok(values[..n].to_vec()),
        Some(values) => {
            let offset = parameters.get(key).map_or(0, |p| p.offset);
            Err(bytes.error(
                offset,
                key,
                format!("{} values for {n} channels", values.len()),
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dec_floats_are_vax_f_floating() {
        let bytes = Bytes {
            data: &[],
            processor: Processor::Dec,
            path: Path::new("dec.c3d"),
        };
        // VAX F 1.0: exponent 129, fraction 0 → words 0x4080, 0x0000 (C3D User Guide, DEC format).
        assert_eq!(bytes.f32_of([0x80, 0x40, 0x00, 0x00]), 1.0);
        // -0.01, the usual floating-point POINT:SCALE: IEEE bits of -0.04, words swapped.
        let ieee = (-0.04f32).to_bits();
        let (high, low) = ((ieee >> 16) as u16, ieee as u16);
        let [h0, h1] = high.to_le_bytes();
        let [l0, l1] = low.to_le_bytes();
        assert_eq!(bytes.f32_of([h0, h1, l0, l1]), -0.01);
    }
}
