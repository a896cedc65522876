//! A native file written from the three services' messages as they arrive (`rt-node record`).
//!
//! The header needs the EMG rate and channel count, so the file opens at the first EMG frame;
//! joint states and torque samples that arrive before it are held and written right after the
//! header.

use std::path::PathBuf;

use super::format::{EmgBlock, JointRecord, NativeHeader, NativeRecord};
use super::writer::NativeWriter;
use crate::messages::{EmgFrame, JointState, TorqueSample};
use crate::recording::error::RecordingError;

/// Holds records until the first EMG frame gives the header its rate and channel count.
/// Not for the 1 kHz thread: it allocates and blocks.
pub struct NativeRecorder {
    path: PathBuf,
    writer: Option<NativeWriter>,
    pending: Vec<NativeRecord>,
}

impl NativeRecorder {
    /// Nothing is created until the first EMG frame (or [`finish`](Self::finish)).
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            writer: None,
            pending: Vec::new(),
        }
    }

    /// Opens the file on the first EMG frame, then appends the frame's samples in use.
    pub fn write_emg(&mut self, frame: &EmgFrame) -> Result<(), RecordingError> {
        let block = EmgBlock::from(frame);
        let (rate_hz, n_channels) = (f64::from(block.sample_rate_hz), block.n_channels as usize);
        self.open(rate_hz, n_channels)?
            .write_frame(&NativeRecord::Emg(block))
    }

    pub fn write_joint(&mut self, state: &JointState) -> Result<(), RecordingError> {
        self.write(NativeRecord::Joint(JointRecord::from(state)))
    }

    pub fn write_torque(&mut self, sample: &TorqueSample) -> Result<(), RecordingError> {
        self.write(NativeRecord::Torque(*sample))
    }

    /// Closes the file and returns the number of frames written; with no EMG at all, the header
    /// says rate 0 and no channels.
    pub fn finish(mut self) -> Result<u64, RecordingError> {
        self.open(0.0, 0)?;
        self.writer.take().expect("opened").finish()
    }

    fn write(&mut self, record: NativeRecord) -> Result<(), RecordingError> {
        match &mut self.writer {
            Some(w) => w.write_frame(&record),
            None => {
                self.pending.push(record);
                Ok(())
            }
        }
    }

    /// The writer, created with a header of `ch0`, `ch1`, … in volts if it is not open yet.
    fn open(
        &mut self,
        rate_hz: f64,
        n_channels: usize,
    ) -> Result<&mut NativeWriter, RecordingError> {
        if self.writer.is_none() {
            let labels = (0..n_channels).map(|c| format!("ch{c}")).collect();
            let header = NativeHeader::new(rate_hz, labels, vec!["V".to_owned(); n_channels]);
            let mut writer = NativeWriter::create(&self.path, &header)?;
            for record in self.pending.drain(..) {
                writer.write_frame(&record)?;
            }
            self.writer = Some(writer);
        }
        Ok(self.writer.as_mut().expect("opened above"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::native::NativeFile;

    fn temp_path(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("native-recorder-{}-{name}", std::process::id()))
    }

    #[test]
    fn records_before_the_first_emg_frame_follow_the_header() {
        let path = temp_path("joint-first.emgrec");
        let mut recorder = NativeRecorder::new(&path);
        let joint = JointState {
            t_ns: 5,
            angle_rad: 0.25,
            ..JointState::default()
        };
        recorder.write_joint(&joint).unwrap();
        let mut frame = EmgFrame::zeroed();
        (frame.t_ns, frame.sample_rate_hz) = (7, 2000.0);
        (frame.n_channels, frame.n_samples) = (2, 1);
        frame.samples[..2].copy_from_slice(&[0.5, -0.5]);
        recorder.write_emg(&frame).unwrap();
        assert_eq!(recorder.finish().unwrap(), 2);

        let file = NativeFile::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(file.header.sample_rate_hz, 2000.0);
        assert_eq!(file.header.channel_labels, ["ch0", "ch1"]);
        assert_eq!(file.header.units, ["V", "V"]);
        assert_eq!(
            file.records,
            [
                NativeRecord::Joint(JointRecord::from(&joint)),
                NativeRecord::Emg(EmgBlock {
                    t_ns: 7,
                    sample_rate_hz: 2000.0,
                    n_channels: 2,
                    samples: vec![0.5, -0.5],
                }),
            ]
        );
    }

    #[test]
    fn without_emg_the_header_has_no_channels() {
        let path = temp_path("no-emg.emgrec");
        let mut recorder = NativeRecorder::new(&path);
        recorder.write_joint(&JointState::default()).unwrap();
        assert_eq!(recorder.finish().unwrap(), 1);
        let bytes = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        // The reader refuses rate 0, so the file says only that nothing was recorded.
        let err = NativeFile::parse(&bytes, &path).unwrap_err().to_string();
        assert!(err.contains("sample_rate_hz"), "{err}");
    }
}
