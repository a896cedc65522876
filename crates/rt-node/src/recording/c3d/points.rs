//! C3D POINT data: marker positions per frame, and the rule for an invalid marker.

use super::bytes::Bytes;
use super::layout::{DataSection, Layout};
use super::parameters::Parameters;
use crate::recording::error::RecordingError;

/// `POINT:LABELS` and `POINT:UNITS`.
pub(super) struct PointChannels {
    pub labels: Vec<String>,
    pub units: String,
}

impl PointChannels {
    pub fn read(
        parameters: &Parameters,
        bytes: &Bytes,
        layout: &Layout,
    ) -> Result<Self, RecordingError> {
        Ok(Self {
            labels: parameters.labels(bytes, "POINT:LABELS", layout.n_points, "P")?,
            units: parameters
                .strings(bytes, "POINT:UNITS")?
                .and_then(|u| u.into_iter().next())
                .unwrap_or_default(),
        })
    }
}

/// Every frame's marker positions, frame-major; `None` where the residual word is negative, a
/// coordinate is not finite, or all three are exactly 0.
pub(super) fn read_points(section: &DataSection, layout: &Layout) -> Vec<Option<[f64; 3]>> {
    let word = section.word;
    let coordinate_scale = if section.is_float() {
        1.0
    } else {
        layout.point_scale
    };
    let mut points = Vec::with_capacity(layout.n_frames * layout.n_points);
    for frame in 0..layout.n_frames {
        let frame_start = section.frame_start(frame);
        for p in 0..layout.n_points {
            let at = frame_start + p * 4 * word;
            let xyz = [at, at + word, at + 2 * word].map(|a| section.value(a) * coordinate_scale);
            let residual_at = at + 3 * word;
            let residual = if section.is_float() {
                section.value(residual_at)
            } else {
                section.signed(residual_at)
            };
            let valid = residual >= 0.0 && xyz.iter().all(|v| v.is_finite()) && xyz != [0.0; 3];
            points.push(valid.then_some(xyz));
        }
    }
    points
}
