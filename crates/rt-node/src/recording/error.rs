//! Why a recording could not be read or written.
//!
//! Every message is one line that names the file and the position at fault: a line and column
//! for text formats, a byte offset (and frame index) for binary ones, and the field or channel.

use std::path::PathBuf;

use crate::input_file::InputFileError;

/// Errors of [`Recording::load`](super::Recording::load), the format readers and the native
/// writer.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file could not be opened or read, or is too large to.
    #[error(transparent)]
    Input(#[from] InputFileError),
    /// The file could not be created or written. `cause` is part of the message, not a
    /// `source()`, so a chain printer shows it once.
    #[error("{}: cannot write: {cause}", path.display())]
    Write {
        path: PathBuf,
        cause: std::io::Error,
    },
    /// Neither the extension nor the first bytes say which format the file is in.
    #[error(
        "{}: unknown recording format (expected .c3d, .sto, .mot, .csv, .txt or the native format)",
        path.display()
    )]
    UnknownFormat { path: PathBuf },
    /// A header line of a text format is malformed or lacks a required entry.
    #[error("{}: line {line}: {}", path.display(), one_line(problem))]
    TextHeader {
        path: PathBuf,
        line: u64,
        problem: String,
    },
    /// A required column is absent from the header line.
    #[error("{}: line {line}: missing column `{column}`", path.display())]
    MissingColumn {
        path: PathBuf,
        line: u64,
        column: String,
    },
    /// A data cell of a text format is empty, not a number, or out of place.
    #[error("{}: line {line}, column {column} (`{}`): {}", path.display(), one_line(column_name), one_line(problem))]
    TextCell {
        path: PathBuf,
        line: u64,
        /// 1-based column number.
        column: usize,
        column_name: String,
        problem: String,
    },
    /// A data row has a different number of cells from the header.
    #[error("{}: line {line}: {found} cells, expected {expected}", path.display())]
    RowLength {
        path: PathBuf,
        line: u64,
        found: usize,
        expected: usize,
    },
    /// The time column does not advance by one sample period per row.
    #[error(
        "{}: line {line}: time {time_s} s is off the uniform grid of {sample_rate_hz} Hz (expected {expected_s} s)",
        path.display()
    )]
    NonUniformTime {
        path: PathBuf,
        line: u64,
        time_s: f64,
        expected_s: f64,
        sample_rate_hz: f64,
    },
    /// A C3D header, parameter or data value is malformed or the file ends early.
    #[error("{}: C3D byte {byte_offset}, {}: {}", path.display(), one_line(field), one_line(problem))]
    C3d {
        path: PathBuf,
        byte_offset: u64,
        field: String,
        problem: String,
    },
    /// The native-format header is malformed or of an unsupported version.
    #[error("{}: native header, byte {byte_offset}, {field}: {}", path.display(), one_line(problem))]
    NativeHeader {
        path: PathBuf,
        byte_offset: u64,
        field: &'static str,
        problem: String,
    },
    /// A native-format frame fails its CRC or does not decode.
    #[error("{}: native frame {frame_index} at byte {byte_offset}: {}", path.display(), one_line(problem))]
    NativeFrame {
        path: PathBuf,
        frame_index: u64,
        byte_offset: u64,
        problem: String,
    },
    /// A live message the native file could not hold and stay readable: the recording stops
    /// before it.
    #[error("{}: recording stopped at {at}: {}", path.display(), one_line(problem))]
    RecordingStopped {
        path: PathBuf,
        /// The message, e.g. `EMG frame seq 12`.
        at: String,
        problem: String,
    },
    /// A recording ended before its first EMG frame: without the rate and channels there is no
    /// header, so no file.
    #[error(
        "{}: no EMG frame arrived, so there is nothing to record ({discarded} joint states and torque samples discarded); no file is left",
        path.display()
    )]
    NoEmgRecorded { path: PathBuf, discarded: u64 },
    /// The file holds no EMG samples.
    #[error("{}: no EMG samples", path.display())]
    NoSamples { path: PathBuf },
}

/// Text from a file, made safe for a one-line message: control characters (a quoted CSV header
/// may hold a line break) become spaces.
fn one_line(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}
