//! The shape of the C3D data section, and one word of it decoded.
//!
//! Per frame the section holds 4 words per point (x, y, z, residual), then
//! `samples_per_frame × n_analog` analog words; a word is an int16, or a float when
//! `POINT:SCALE` is negative.

use super::bytes::Bytes;
use super::header::{Header, BLOCK};
use super::parameters::Parameters;
use crate::recording::error::RecordingError;

/// What the header says, overridden by the POINT and ANALOG parameters where they are present.
pub(super) struct Layout {
    pub n_frames: usize,
    pub n_points: usize,
    pub point_scale: f64,
    pub data_start_block: usize,
    pub point_rate_hz: f64,
    pub n_analog: usize,
    pub samples_per_frame: usize,
    pub analog_per_frame: usize,
}

impl Layout {
    pub fn resolve(
        header: &Header,
        parameters: &Parameters,
        bytes: &Bytes,
    ) -> Result<Layout, RecordingError> {
        let (first_frame, last_frame) = (header.first_frame, header.last_frame);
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
        let n_points = match parameters.number(bytes, "POINT:USED")? {
            Some(n) => n as u16 as usize,
            None => header.points,
        };
        let point_scale = parameters
            .number(bytes, "POINT:SCALE")?
            .unwrap_or(header.scale);
        let data_start_block = match parameters.number(bytes, "POINT:DATA_START")? {
            Some(b) if b >= 1.0 => b as u16 as usize,
            _ => header.data_start_block,
        };
        if data_start_block == 0 {
            return Err(bytes.error(16, "header data start", "block 0; blocks count from 1"));
        }
        let point_rate_hz = parameters
            .number(bytes, "POINT:RATE")?
            .unwrap_or(header.rate_hz);
        if !(point_rate_hz.is_finite() && point_rate_hz > 0.0) {
            return Err(bytes.error(
                20,
                "POINT:RATE",
                format!("{point_rate_hz} Hz is not a positive rate"),
            ));
        }
        let (n_analog, samples_per_frame) = analog_shape(header, parameters, bytes)?;
        Ok(Layout {
            n_frames,
            n_points,
            point_scale,
            data_start_block,
            point_rate_hz,
            n_analog,
            samples_per_frame,
            analog_per_frame: header.analog_per_frame,
        })
    }

    /// Floating-point data is marked by a negative `POINT:SCALE`.
    pub fn is_float(&self) -> bool {
        self.point_scale < 0.0
    }
}

/// Analog channels and samples per frame; their product must be the header's analog values
/// per frame.
fn analog_shape(
    header: &Header,
    parameters: &Parameters,
    bytes: &Bytes,
) -> Result<(usize, usize), RecordingError> {
    let (analog_per_frame, header_spf) = (header.analog_per_frame, header.analog_samples_per_frame);
    let n_analog = match parameters.number(bytes, "ANALOG:USED")? {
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
    Ok((n_analog, samples_per_frame))
}

/// The data section of a file known to hold all its frames.
pub(super) struct DataSection<'a> {
    bytes: &'a Bytes<'a>,
    is_float: bool,
    /// `ANALOG:FORMAT` is `UNSIGNED`: integer words are read as u16 (coordinates included).
    unsigned: bool,
    /// Bytes per word: 2 or 4.
    pub word: usize,
    /// First byte of the section.
    pub start: usize,
    pub frame_bytes: usize,
}

impl<'a> DataSection<'a> {
    /// The section `layout` describes, or an error naming the first frame the file cuts.
    pub fn new(
        bytes: &'a Bytes<'a>,
        layout: &Layout,
        unsigned: bool,
    ) -> Result<Self, RecordingError> {
        let is_float = layout.is_float();
        let word = if is_float { 4 } else { 2 };
        let frame_words = layout.n_points * 4 + layout.analog_per_frame;
        let frame_bytes = frame_words * word;
        let start = (layout.data_start_block - 1) * BLOCK;
        let n_frames = layout.n_frames;
        let len = bytes.data.len();
        let needed = n_frames
            .checked_mul(frame_bytes)
            .and_then(|n| n.checked_add(start));
        if needed.is_none_or(|end| end > len) {
            let whole_frames = len.saturating_sub(start) / frame_bytes.max(1);
            return Err(bytes.error(
                start + whole_frames * frame_bytes,
                &format!("data frame {}", whole_frames + 1),
                format!(
                    "file ends at byte {len}: {n_frames} frames of {frame_bytes} bytes need {} bytes from byte {start}",
                    n_frames as u128 * frame_bytes as u128
                ),
            ));
        }
        Ok(Self {
            bytes,
            is_float,
            unsigned,
            word,
            start,
            frame_bytes,
        })
    }

    pub fn is_float(&self) -> bool {
        self.is_float
    }

    /// First byte of frame `frame` (counted from 0).
    pub fn frame_start(&self, frame: usize) -> usize {
        self.start + frame * self.frame_bytes
    }

    /// The word at byte `at` as a number: float, u16 or i16.
    pub fn value(&self, at: usize) -> f64 {
        let b = &self.bytes.data[at..at + self.word];
        if self.is_float {
            self.bytes.f32_of([b[0], b[1], b[2], b[3]]) as f64
        } else if self.unsigned {
            self.bytes.u16_of([b[0], b[1]]) as f64
        } else {
            self.signed(at)
        }
    }

    /// The integer word at byte `at` read as i16, whatever `ANALOG:FORMAT` says.
    pub fn signed(&self, at: usize) -> f64 {
        let data = self.bytes.data;
        self.bytes.u16_of([data[at], data[at + 1]]) as i16 as f64
    }
}
