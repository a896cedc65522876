//! C3D files (C3D User Guide, c3d.org): the POINT (marker) and ANALOG data.
//!
//! Written here because the Rust crate c3dio 0.8.0 returns `InvalidParameterData` on the
//! pyomeca test file (checked 2026-12; see `shared/data/emg/pyomeca_shoulder_elbow_c3d/README.md`).
//!
//! What is read, one reader each:
//! - the header block (points, analog values per frame, frames, scale, data start, rate):
//!   `header`;
//! - the parameter section (groups and parameters): `parameters`, in the processor's number
//!   format (Intel, DEC or MIPS): `bytes`;
//! - the data section, integer or floating-point (negative `POINT:SCALE`): its shape in
//!   `layout`, the markers in `points`, the analog channels in `analog`.
//!
//! Analog values become volts as the guide defines: `(raw − ANALOG:OFFSET[c]) ×
//! ANALOG:SCALE[c] × ANALOG:GEN_SCALE`, then × 1e-3 for channels whose `ANALOG:UNITS` is mV
//! (× 1e-6 for µV). A marker is invalid in a frame when its residual word is negative, a
//! coordinate is not finite, or all three coordinates are exactly 0 (how several writers mark a
//! gap). Time 0 is the first stored frame. Frame counts above 65535 (`TRIAL:ACTUAL_END_FIELD`)
//! are not supported.

mod analog;
mod bytes;
mod header;
mod layout;
mod parameters;
mod points;

use std::path::Path;

use super::data::{EmgData, LoadWarning, Recording};
use super::elbow_angle::{self, MarkerTrajectories};
use super::error::RecordingError;
use crate::config::Markers;
use analog::AnalogChannels;
use header::Header;
pub use header::KEY_BYTE;
use layout::{DataSection, Layout};
use parameters::Parameters;
use points::{read_points, PointChannels};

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

impl C3dFile {
    /// Decodes a C3D file held in memory; `path` names it in messages.
    pub fn parse(data: &[u8], path: &Path) -> Result<C3dFile, RecordingError> {
        let (bytes, header) = Header::read(data, path)?;
        let parameters = Parameters::parse(&bytes, header.parameter_start)?;
        let layout = Layout::resolve(&header, &parameters, &bytes)?;
        let point_channels = PointChannels::read(&parameters, &bytes, &layout)?;
        let analog_channels = AnalogChannels::read(&parameters, &bytes, &layout)?;
        let section = DataSection::new(&bytes, &layout, analog_channels.unsigned)?;
        Ok(C3dFile {
            point_rate_hz: layout.point_rate_hz,
            analog_rate_hz: layout.point_rate_hz * layout.samples_per_frame as f64,
            n_frames: layout.n_frames,
            point_labels: point_channels.labels,
            point_units: point_channels.units,
            points: read_points(&section, &layout),
            analog: analog_channels.read_samples(&section, &layout),
            analog_labels: analog_channels.labels,
            analog_units: analog_channels.units,
        })
    }

    /// The markers' positions per frame, as the elbow angle takes them.
    pub fn marker_trajectories(&self) -> MarkerTrajectories<'_> {
        MarkerTrajectories {
            rate_hz: self.point_rate_hz,
            n_frames: self.n_frames,
            labels: &self.point_labels,
            positions: &self.points,
        }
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
            match elbow_angle::from_markers(&self.marker_trajectories(), markers) {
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
