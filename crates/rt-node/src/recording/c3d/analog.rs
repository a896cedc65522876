//! C3D ANALOG data: the channels' labels and units, and their samples scaled to volts.

use super::bytes::Bytes;
use super::layout::{DataSection, Layout};
use super::parameters::Parameters;
use crate::recording::data::volts_per_unit;
use crate::recording::error::RecordingError;

/// What the ANALOG group says about each channel.
pub(super) struct AnalogChannels {
    pub labels: Vec<String>,
    /// `"V"` for voltage channels (their values are converted), else `ANALOG:UNITS` as written.
    pub units: Vec<String>,
    /// `ANALOG:FORMAT` is `UNSIGNED`.
    pub unsigned: bool,
    offsets: Vec<f64>,
    /// `ANALOG:SCALE[c] × ANALOG:GEN_SCALE`, × the unit's factor to volts.
    gains: Vec<f64>,
}

impl AnalogChannels {
    pub fn read(
        parameters: &Parameters,
        bytes: &Bytes,
        layout: &Layout,
    ) -> Result<Self, RecordingError> {
        let n_analog = layout.n_analog;
        let labels = parameters.labels(bytes, "ANALOG:LABELS", n_analog, "A")?;
        let mut units = parameters
            .strings(bytes, "ANALOG:UNITS")?
            .unwrap_or_default();
        units.resize(n_analog, String::new());
        let scales = parameters.per_channel(bytes, "ANALOG:SCALE", n_analog, 1.0)?;
        let unsigned = parameters
            .strings(bytes, "ANALOG:FORMAT")?
            .is_some_and(|f| {
                f.first()
                    .is_some_and(|s| s.eq_ignore_ascii_case("UNSIGNED"))
            });
        let mut offsets = parameters.per_channel(bytes, "ANALOG:OFFSET", n_analog, 0.0)?;
        if unsigned {
            offsets
                .iter_mut()
                .for_each(|o| *o = *o as i16 as u16 as f64);
        }
        let gen_scale = parameters.number(bytes, "ANALOG:GEN_SCALE")?.unwrap_or(1.0);
        let gains = scales
            .iter()
            .zip(&units)
            .map(|(s, u)| s * gen_scale * volts_per_unit(u).unwrap_or(1.0))
            .collect();
        for unit in &mut units {
            if volts_per_unit(unit).is_some() {
                *unit = "V".into();
            }
        }
        Ok(Self {
            labels,
            units,
            unsigned,
            offsets,
            gains,
        })
    }

    /// Every analog sample, sample-major: `(raw − OFFSET[c]) × gain[c]`.
    pub fn read_samples(&self, section: &DataSection, layout: &Layout) -> Vec<f64> {
        let n_analog = layout.n_analog;
        let point_bytes = layout.n_points * 4 * section.word;
        let mut analog = Vec::with_capacity(layout.n_frames * layout.analog_per_frame);
        for frame in 0..layout.n_frames {
            let analog_start = section.frame_start(frame) + point_bytes;
            for s in 0..layout.samples_per_frame {
                for c in 0..n_analog {
                    let raw = section.value(analog_start + (s * n_analog + c) * section.word);
                    analog.push((raw - self.offsets[c]) * self.gains[c]);
                }
            }
        }
        analog
    }
}
