//! The C3D header block (the file's first 512 bytes): where the parameter section starts, and
//! the counts, scale, rate and data start that the POINT and ANALOG parameters may override.

use std::path::Path;

use super::bytes::{Bytes, Processor};
use crate::recording::error::RecordingError;

/// Byte 1 of every C3D file.
pub const KEY_BYTE: u8 = 0x50;
/// Header, parameter section and data section start on blocks of this many bytes.
pub(super) const BLOCK: usize = 512;

/// The header block's fields, read in the file's processor format.
pub(super) struct Header {
    /// First byte of the parameter section.
    pub parameter_start: usize,
    pub points: usize,
    pub analog_per_frame: usize,
    pub first_frame: usize,
    pub last_frame: usize,
    pub scale: f64,
    /// Block (counted from 1) where the data section starts.
    pub data_start_block: usize,
    pub analog_samples_per_frame: usize,
    pub rate_hz: f64,
}

impl Header {
    /// Checks the header block and the key byte, takes the processor from the parameter
    /// section's fourth byte, and reads the header fields in that processor's format.
    pub fn read<'a>(data: &'a [u8], path: &'a Path) -> Result<(Bytes<'a>, Header), RecordingError> {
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
        bytes.processor = Processor::from_code(processor_code).ok_or_else(|| {
            bytes.error(
                parameter_start + 3,
                "processor type",
                format!("{processor_code}, expected 84, 85 or 86"),
            )
        })?;
        let header = Header {
            parameter_start,
            points: bytes.u16(2, "header point count")? as usize,
            analog_per_frame: bytes.u16(4, "header analog values per frame")? as usize,
            first_frame: bytes.u16(6, "header first frame")? as usize,
            last_frame: bytes.u16(8, "header last frame")? as usize,
            scale: bytes.f32(12, "header scale")? as f64,
            data_start_block: bytes.u16(16, "header data start")? as usize,
            analog_samples_per_frame: bytes.u16(18, "header analog samples per frame")? as usize,
            rate_hz: bytes.f32(20, "header frame rate")? as f64,
        };
        Ok((bytes, header))
    }
}
