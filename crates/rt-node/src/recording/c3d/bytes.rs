//! Numbers in a C3D file's processor format (Intel, DEC or MIPS), read with the byte offset at
//! hand so that every error can say where the file is at fault.

use std::path::Path;

use crate::recording::error::RecordingError;

/// The processor whose number format the file uses, from byte 4 of the parameter section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Processor {
    Intel,
    Dec,
    Mips,
}

impl Processor {
    /// The processor of a parameter-section code: 84 Intel, 85 DEC, 86 MIPS.
    pub fn from_code(code: u8) -> Option<Processor> {
        match code {
            84 => Some(Processor::Intel),
            85 => Some(Processor::Dec),
            86 => Some(Processor::Mips),
            _ => None,
        }
    }
}

/// Reads numbers in the file's processor format, with the byte offset for errors.
pub(super) struct Bytes<'a> {
    pub data: &'a [u8],
    pub processor: Processor,
    pub path: &'a Path,
}

impl<'a> Bytes<'a> {
    pub fn error(&self, offset: usize, field: &str, problem: impl Into<String>) -> RecordingError {
        RecordingError::C3d {
            path: self.path.to_path_buf(),
            byte_offset: offset as u64,
            field: field.to_string(),
            problem: problem.into(),
        }
    }

    pub fn slice(
        &self,
        offset: usize,
        len: usize,
        field: &str,
    ) -> Result<&'a [u8], RecordingError> {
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

    pub fn u8(&self, offset: usize, field: &str) -> Result<u8, RecordingError> {
        Ok(self.slice(offset, 1, field)?[0])
    }

    pub fn i8(&self, offset: usize, field: &str) -> Result<i8, RecordingError> {
        Ok(self.u8(offset, field)? as i8)
    }

    pub fn u16(&self, offset: usize, field: &str) -> Result<u16, RecordingError> {
        let b: [u8; 2] = self.slice(offset, 2, field)?.try_into().expect("2 bytes");
        Ok(self.u16_of(b))
    }

    pub fn u16_of(&self, b: [u8; 2]) -> u16 {
        match self.processor {
            Processor::Intel | Processor::Dec => u16::from_le_bytes(b),
            Processor::Mips => u16::from_be_bytes(b),
        }
    }

    pub fn i16(&self, offset: usize, field: &str) -> Result<i16, RecordingError> {
        Ok(self.u16(offset, field)? as i16)
    }

    pub fn f32(&self, offset: usize, field: &str) -> Result<f32, RecordingError> {
        let b: [u8; 4] = self.slice(offset, 4, field)?.try_into().expect("4 bytes");
        Ok(self.f32_of(b))
    }

    pub fn f32_of(&self, b: [u8; 4]) -> f32 {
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
