//! Writing a native file frame by frame.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::format::{frame_head, preamble, NativeHeader, NativeRecord, MAX_FRAME_BYTES};
use crate::recording::error::RecordingError;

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
        let path = path.as_ref();
        let file = File::create(path).map_err(|cause| RecordingError::Write {
            path: path.to_path_buf(),
            cause,
        })?;
        Self::on_file(file, path, header)
    }

    /// Writes the preamble and header into `file`, just created at `path` and still empty.
    pub fn on_file(
        file: File,
        path: impl AsRef<Path>,
        header: &NativeHeader,
    ) -> Result<NativeWriter, RecordingError> {
        let path = path.as_ref().to_path_buf();
        let write_error = |cause| RecordingError::Write {
            path: path.clone(),
            cause,
        };
        let mut out = BufWriter::new(file);
        let header_bytes = postcard::to_stdvec(header).expect("a header always serializes");
        out.write_all(&preamble(&header_bytes))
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
            cause: std::io::Error::new(std::io::ErrorKind::InvalidInput, message),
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
        let result = self
            .out
            .write_all(&frame_head(len, &payload))
            .and_then(|_| self.out.write_all(&payload));
        self.payload = payload;
        result.map_err(|cause| RecordingError::Write {
            path: self.path.clone(),
            cause,
        })?;
        self.frames += 1;
        Ok(())
    }

    /// Flushes and syncs the file; returns the number of frames written.
    pub fn finish(self) -> Result<u64, RecordingError> {
        let path = self.path;
        let file = self.out.into_inner().map_err(|e| RecordingError::Write {
            path: path.clone(),
            cause: e.into_error(),
        })?;
        file.sync_all()
            .map_err(|cause| RecordingError::Write { path, cause })?;
        Ok(self.frames)
    }
}
