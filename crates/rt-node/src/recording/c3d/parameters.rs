//! The C3D parameter section: groups (`POINT`, `ANALOG`, …) and their parameters, looked up as
//! `GROUP:NAME` and read as numbers or strings in the file's processor format.

use std::collections::HashMap;

use super::bytes::Bytes;
use crate::recording::error::RecordingError;
use crate::recording::timed_columns::shorten;

/// One parameter: its type (-1 char, 1 byte, 2 int16, 4 float), dimensions and raw data.
pub(super) struct Parameter<'a> {
    data_type: i8,
    dims: Vec<usize>,
    data: &'a [u8],
    /// Byte offset of `data`, for errors.
    pub offset: usize,
}

/// The parameter section, keyed by `GROUP:NAME` in upper case.
pub(super) struct Parameters<'a> {
    by_name: HashMap<String, Parameter<'a>>,
}

impl<'a> Parameters<'a> {
    /// Reads the records from `start` (the section's first byte) to the last one, which has
    /// a zero name length or a zero offset to the next.
    pub fn parse(bytes: &Bytes<'a>, start: usize) -> Result<Self, RecordingError> {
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
                let parameter = Parameter::read(bytes, offset_pos + 2, &name)?;
                pending.push((id.unsigned_abs(), name, parameter));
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

    pub fn get(&self, key: &str) -> Option<&Parameter<'a>> {
        self.by_name.get(key)
    }

    /// A numeric parameter as f64 values, whatever its stored type.
    pub fn numbers(
        &self,
        bytes: &Bytes<'a>,
        key: &str,
    ) -> Result<Option<Vec<f64>>, RecordingError> {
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
    pub fn number(&self, bytes: &Bytes<'a>, key: &str) -> Result<Option<f64>, RecordingError> {
        Ok(self.numbers(bytes, key)?.and_then(|v| v.first().copied()))
    }

    /// A character parameter as strings (one per column of a 2-D array), continued by `KEY2`, ….
    pub fn strings(
        &self,
        bytes: &Bytes<'a>,
        key: &str,
    ) -> Result<Option<Vec<String>>, RecordingError> {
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

    /// `n` labels from a LABELS parameter; missing or blank ones become `P3`, `A7`, ….
    pub fn labels(
        &self,
        bytes: &Bytes<'a>,
        key: &str,
        n: usize,
        prefix: &str,
    ) -> Result<Vec<String>, RecordingError> {
        let mut labels = self.strings(bytes, key)?.unwrap_or_default();
        labels.resize(n, String::new());
        for (i, label) in labels.iter_mut().enumerate() {
            if label.is_empty() {
                *label = format!("{prefix}{}", i + 1);
            }
        }
        Ok(labels)
    }

    /// `n` per-channel numbers (ANALOG:SCALE, ANALOG:OFFSET); absent parameter → `default` for
    /// all, too short an array → error, since a guessed scale would give wrong volts.
    pub fn per_channel(
        &self,
        bytes: &Bytes<'a>,
        key: &str,
        n: usize,
        default: f64,
    ) -> Result<Vec<f64>, RecordingError> {
        match self.numbers_continued(bytes, key)? {
            None => Ok(vec![default; n]),
            Some(values) if values.len() >= n => Ok(values[..n].to_vec()),
            Some(values) => {
                let offset = self.get(key).map_or(0, |p| p.offset);
                Err(bytes.error(
                    offset,
                    key,
                    format!("{} values for {n} channels", values.len()),
                ))
            }
        }
    }
}

impl<'a> Parameter<'a> {
    /// The record after the name and the offset to the next: type, dimensions, data.
    fn read(bytes: &Bytes<'a>, at: usize, name: &str) -> Result<Self, RecordingError> {
        let field = format!("parameter {name}");
        let data_type = bytes.i8(at, &field)?;
        if ![-1, 1, 2, 4].contains(&data_type) {
            return Err(bytes.error(
                at,
                &field,
                format!("data type {data_type} is not -1, 1, 2 or 4"),
            ));
        }
        let n_dims = bytes.u8(at + 1, &field)? as usize;
        let dims: Vec<usize> = bytes
            .slice(at + 2, n_dims, &field)?
            .iter()
            .map(|&d| d as usize)
            .collect();
        let len = dims
            .iter()
            .try_fold(data_type.unsigned_abs() as usize, |n, &d| n.checked_mul(d))
            .ok_or_else(|| bytes.error(at + 2, &field, "dimensions overflow"))?;
        let data_pos = at + 2 + n_dims;
        let data = bytes.slice(data_pos, len, &field)?;
        Ok(Parameter {
            data_type,
            dims,
            data,
            offset: data_pos,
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
