//! A native file written from the three services' messages as they arrive (`rt-node record`).
//!
//! The file is created at once, so a bad path fails before anything is recorded; the header
//! needs the EMG rate and channel count, so it is written at the first EMG frame. Up to
//! [`MAX_PENDING_RECORDS`] joint states and torque samples that arrive before it are held (the
//! latest ones) and written right after the header.
//!
//! Every message is checked against the reader's rules ([`super::timeline`]) before it is
//! written: one the file could not hold readably (a frame past the contract, a change of rate or
//! channel count, a stamp that goes back, a gap past the bound) stops the recording with an
//! error, and the file keeps everything before it. A recorder that never saw an EMG frame
//! removes its file when dropped: without a header it would be unreadable.

use std::collections::VecDeque;
use std::fs::File;
use std::path::PathBuf;

use super::format::{EmgBlock, JointRecord, NativeHeader, NativeRecord, MAX_SAMPLE_RATE_HZ};
use super::timeline::{EmgTimeline, JointTimeline};
use super::writer::NativeWriter;
use crate::messages::{EmgFrame, JointState, TorqueSample, MAX_CHANNELS, MAX_SAMPLES_PER_FRAME};
use crate::recording::error::RecordingError;

/// Joint states and torque samples held until the first EMG frame: 10 s of both at 1 kHz,
/// about 3 MB. Older ones are dropped (and counted): a stream without EMG cannot fill memory.
pub const MAX_PENDING_RECORDS: usize = 20_000;

/// Where the file stands.
enum Output {
    /// Created and empty: no EMG frame yet.
    AwaitingHeader(File),
    Open {
        writer: NativeWriter,
        emg_clock: EmgTimeline,
    },
    /// Closed by `finish`, or after the header could not be written.
    Finished,
}

/// Writes live messages into a native file that its reader always reads.
/// Not for the 1 kHz thread: it allocates and blocks.
pub struct NativeRecorder {
    path: PathBuf,
    output: Output,
    joint_clock: JointTimeline,
    pending: VecDeque<NativeRecord>,
    dropped_before_emg: u64,
}

impl NativeRecorder {
    /// Creates (or truncates) the file at `path`.
    pub fn create(path: impl Into<PathBuf>) -> Result<Self, RecordingError> {
        let path = path.into();
        let file = File::create(&path).map_err(|cause| RecordingError::Write {
            path: path.clone(),
            cause,
        })?;
        Ok(Self {
            path,
            output: Output::AwaitingHeader(file),
            joint_clock: JointTimeline::default(),
            pending: VecDeque::new(),
            dropped_before_emg: 0,
        })
    }

    /// Appends the frame's samples in use, writing the header first on the first frame.
    pub fn write_emg(&mut self, frame: &EmgFrame) -> Result<(), RecordingError> {
        let at = || format!("EMG frame seq {}", frame.seq);
        within_contract(frame).map_err(|problem| self.stopped(at(), problem))?;
        let block = EmgBlock::from(frame);
        if let Output::AwaitingHeader(_) = self.output {
            self.write_header(&block)?;
        }
        let Output::Open { writer, emg_clock } = &mut self.output else {
            return Err(closed(&self.path));
        };
        if let Err(problem) = emg_clock.place(&block) {
            return Err(RecordingError::RecordingStopped {
                path: self.path.clone(),
                at: at(),
                problem,
            });
        }
        writer.write_frame(&NativeRecord::Emg(block))
    }

    pub fn write_joint(&mut self, state: &JointState) -> Result<(), RecordingError> {
        let record = JointRecord::from(state);
        self.joint_clock
            .place(&record)
            .map_err(|problem| self.stopped(format!("joint state seq {}", state.seq), problem))?;
        self.write(NativeRecord::Joint(record))
    }

    pub fn write_torque(&mut self, sample: &TorqueSample) -> Result<(), RecordingError> {
        self.write(NativeRecord::Torque(*sample))
    }

    /// Joint states and torque samples dropped before the first EMG frame, past
    /// [`MAX_PENDING_RECORDS`].
    pub fn dropped_before_emg(&self) -> u64 {
        self.dropped_before_emg
    }

    /// Flushes and closes the file; returns the number of frames written. Without any EMG frame
    /// there is no header, so it is an error, and the file is removed.
    pub fn finish(mut self) -> Result<u64, RecordingError> {
        match std::mem::replace(&mut self.output, Output::Finished) {
            Output::Open { writer, .. } => writer.finish(),
            Output::AwaitingHeader(_) => {
                let _ = std::fs::remove_file(&self.path);
                Err(RecordingError::NoEmgRecorded {
                    path: self.path.clone(),
                    discarded: self.pending.len() as u64 + self.dropped_before_emg,
                })
            }
            Output::Finished => Err(closed(&self.path)),
        }
    }

    fn stopped(&self, at: String, problem: String) -> RecordingError {
        RecordingError::RecordingStopped {
            path: self.path.clone(),
            at,
            problem,
        }
    }

    fn write(&mut self, record: NativeRecord) -> Result<(), RecordingError> {
        match &mut self.output {
            Output::Open { writer, .. } => writer.write_frame(&record),
            Output::Finished => Err(closed(&self.path)),
            Output::AwaitingHeader(_) => {
                if self.pending.len() == MAX_PENDING_RECORDS {
                    self.pending.pop_front();
                    self.dropped_before_emg += 1;
                }
                self.pending.push_back(record);
                Ok(())
            }
        }
    }

    /// The header from `first`, a frame within the contract: its rate, channels `ch0`, `ch1`, …
    /// in volts; then the records held until now.
    fn write_header(&mut self, first: &EmgBlock) -> Result<(), RecordingError> {
        let Output::AwaitingHeader(file) = std::mem::replace(&mut self.output, Output::Finished)
        else {
            return Err(closed(&self.path));
        };
        let (rate_hz, n_channels) = (f64::from(first.sample_rate_hz), first.n_channels as usize);
        let labels = (0..n_channels).map(|c| format!("ch{c}")).collect();
        let header = NativeHeader::new(rate_hz, labels, vec!["V".to_owned(); n_channels]);
        let mut writer = NativeWriter::on_file(file, &self.path, &header)
            .inspect_err(|_| drop(std::fs::remove_file(&self.path)))?;
        for record in self.pending.drain(..) {
            writer.write_frame(&record)?;
        }
        self.output = Output::Open {
            writer,
            emg_clock: EmgTimeline::new(rate_hz, n_channels),
        };
        Ok(())
    }
}

impl Drop for NativeRecorder {
    /// A file without a header is unreadable: it goes.
    fn drop(&mut self) {
        if let Output::AwaitingHeader(_) = self.output {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// The error of a write after the recording ended on an earlier one.
fn closed(path: &std::path::Path) -> RecordingError {
    RecordingError::Write {
        path: path.to_path_buf(),
        cause: std::io::Error::other("the recording ended on an earlier error"),
    }
}

/// Why `frame` breaks the interface contract (interfaces.md) or gives a header the reader
/// refuses: a rate outside (0, 1 MHz], no channels or more than 16, more than 32 samples.
fn within_contract(frame: &EmgFrame) -> Result<(), String> {
    let rate = f64::from(frame.sample_rate_hz);
    if !(rate > 0.0 && rate <= MAX_SAMPLE_RATE_HZ) {
        return Err(format!(
            "sample rate {rate} Hz is not in (0, {MAX_SAMPLE_RATE_HZ}]"
        ));
    }
    if !(1..=MAX_CHANNELS).contains(&(frame.n_channels as usize)) {
        return Err(format!(
            "{} channels, not in 1..={MAX_CHANNELS}",
            frame.n_channels
        ));
    }
    if frame.n_samples as usize > MAX_SAMPLES_PER_FRAME {
        return Err(format!(
            "{} samples, more than {MAX_SAMPLES_PER_FRAME}",
            frame.n_samples
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::native::NativeFile;
    use crate::recording::Recording;

    fn temp_path(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("native-recorder-{}-{name}", std::process::id()))
    }

    /// A frame of `n_samples` × `n_channels` at `rate_hz`, stamped `t_ns`.
    fn frame(seq: u64, t_ns: u64, rate_hz: f32, n_channels: u32, n_samples: u32) -> EmgFrame {
        let mut frame = EmgFrame::zeroed();
        (frame.seq, frame.t_ns, frame.sample_rate_hz) = (seq, t_ns, rate_hz);
        (frame.n_channels, frame.n_samples) = (n_channels, n_samples);
        frame.samples[..2].copy_from_slice(&[0.5, -0.5]);
        frame
    }

    fn joint(seq: u64, t_ns: u64) -> JointState {
        JointState {
            seq,
            t_ns,
            angle_rad: 0.25,
            ..JointState::default()
        }
    }

    #[test]
    fn records_before_the_first_emg_frame_follow_the_header() {
        let path = temp_path("joint-first.emgrec");
        let mut recorder = NativeRecorder::create(&path).unwrap();
        recorder.write_joint(&joint(0, 5)).unwrap();
        recorder.write_emg(&frame(0, 7, 2000.0, 2, 1)).unwrap();
        assert_eq!(recorder.finish().unwrap(), 2);

        let file = NativeFile::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(file.header.sample_rate_hz, 2000.0);
        assert_eq!(file.header.channel_labels, ["ch0", "ch1"]);
        assert_eq!(file.header.units, ["V", "V"]);
        assert_eq!(
            file.records,
            [
                NativeRecord::Joint(JointRecord::from(&joint(0, 5))),
                NativeRecord::Emg(EmgBlock {
                    t_ns: 7,
                    sample_rate_hz: 2000.0,
                    n_channels: 2,
                    samples: vec![0.5, -0.5],
                }),
            ]
        );
    }

    /// Issue 15, defect 14: a file without EMG would have a header of rate 0, which the reader
    /// refuses; the recording is an error instead, and the file created at the start is gone.
    #[test]
    fn without_emg_finishing_is_an_error_and_no_file_is_left() {
        let path = temp_path("no-emg.emgrec");
        let mut recorder = NativeRecorder::create(&path).unwrap();
        assert!(path.exists(), "the output is created at the start");
        recorder.write_joint(&JointState::default()).unwrap();
        recorder.write_torque(&TorqueSample::default()).unwrap();
        let err = recorder.finish().unwrap_err().to_string();
        assert!(err.contains("no EMG frame arrived"), "{err}");
        assert!(err.contains("2 joint states and torque samples"), "{err}");
        assert!(!path.exists(), "an unreadable file was left");
    }

    /// Issue 15, defect 14: before the first EMG frame only the latest
    /// [`MAX_PENDING_RECORDS`] are held; the older ones are dropped and counted.
    #[test]
    fn records_held_before_the_first_emg_frame_are_bounded() {
        let path = temp_path("pending.emgrec");
        let mut recorder = NativeRecorder::create(&path).unwrap();
        let sent = MAX_PENDING_RECORDS as u64 + 1_000;
        for k in 0..sent {
            recorder.write_joint(&joint(k, 1_000 + k)).unwrap();
        }
        assert_eq!(recorder.pending.len(), MAX_PENDING_RECORDS);
        assert_eq!(recorder.dropped_before_emg(), 1_000);
        recorder.write_emg(&frame(0, sent, 2000.0, 2, 1)).unwrap();
        assert_eq!(recorder.finish().unwrap(), MAX_PENDING_RECORDS as u64 + 1);
        let file = NativeFile::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(
            file.records[0],
            NativeRecord::Joint(JointRecord::from(&joint(1_000, 2_000))),
            "the oldest are the ones dropped"
        );
    }

    /// Issue 15, defect 14: every message the reader would refuse stops the recording with an
    /// error naming it, and what was written before it reads back whole. `first` frames go in
    /// (2 kHz, 2 channels, 2 samples each, contiguous), then `bad`.
    #[test]
    fn a_message_the_reader_would_refuse_stops_the_recording_and_the_file_stays_readable() {
        let ms = 1_000_000;
        let cases: [(&str, EmgFrame, &str); 6] = [
            ("rate-change", frame(2, 2 * ms, 4000.0, 2, 2), "4000 Hz"),
            (
                "channels-change",
                frame(2, 2 * ms, 2000.0, 3, 2),
                "3 channels",
            ),
            ("backwards", frame(2, ms / 2, 2000.0, 2, 2), "overlaps"),
            (
                "too-many-samples",
                frame(2, 2 * ms, 2000.0, 2, 33),
                "33 samples",
            ),
            ("nan-rate", frame(2, 2 * ms, f32::NAN, 2, 2), "NaN Hz"),
            (
                "gap-past-bound",
                frame(2, 10_000_000 * ms, 2000.0, 2, 2),
                "bounded by",
            ),
        ];
        for (name, bad, needle) in cases {
            let path = temp_path(name);
            let mut recorder = NativeRecorder::create(&path).unwrap();
            for k in 0..2 {
                recorder.write_emg(&frame(k, k * ms, 2000.0, 2, 2)).unwrap();
            }
            let err = recorder.write_emg(&bad).unwrap_err().to_string();
            assert!(
                err.contains("recording stopped at EMG frame seq 2"),
                "{name}: {err}"
            );
            assert!(err.contains(needle), "{name}: {err}");
            assert_eq!(recorder.finish().unwrap(), 2, "{name}");
            let read = Recording::load(&path);
            std::fs::remove_file(&path).unwrap();
            assert_eq!(read.unwrap().emg.n_samples(), 4, "{name}");
        }
        // A joint state that does not advance.
        let path = temp_path("joint-backwards");
        let mut recorder = NativeRecorder::create(&path).unwrap();
        recorder.write_emg(&frame(0, 0, 2000.0, 2, 2)).unwrap();
        recorder.write_joint(&joint(0, ms)).unwrap();
        let err = recorder.write_joint(&joint(1, ms)).unwrap_err().to_string();
        assert!(err.contains("joint state seq 1"), "{err}");
        assert_eq!(recorder.finish().unwrap(), 2);
        let read = Recording::load(&path);
        std::fs::remove_file(&path).unwrap();
        assert_eq!(read.unwrap().angle.unwrap().times_s.len(), 1);
    }

    /// Issue 15, defect 14: a first frame at rate 0 or NaN would make a header the reader
    /// refuses; it stops the recording, and no file is left.
    #[test]
    fn a_first_frame_without_a_usable_rate_leaves_no_file() {
        for rate in [0.0, f32::NAN, -2000.0] {
            let path = temp_path("first-rate");
            let mut recorder = NativeRecorder::create(&path).unwrap();
            let err = recorder.write_emg(&frame(0, 0, rate, 2, 2)).unwrap_err();
            assert!(err.to_string().contains("is not in (0, 1000000]"), "{err}");
            assert!(matches!(
                recorder.finish(),
                Err(RecordingError::NoEmgRecorded { .. })
            ));
            assert!(!path.exists(), "rate {rate}: an unreadable file was left");
        }
    }
}
