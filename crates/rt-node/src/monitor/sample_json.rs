//! One [`TorqueSample`] as the JSON object of the UDP stream (`interfaces.md`) and of the
//! Foxglove torque channel: flat numbers a plotting tool finds by name, activations in an object
//! keyed by muscle name (PlotJuggler shows it as `activations/TRIlong` and so on).

use nms_core::Muscle;
use serde::ser::{Serialize, SerializeMap, Serializer};

use crate::messages::TorqueSample;

/// The JSON view of one sample; serialise it with `serde_json`.
#[derive(Debug, serde::Serialize)]
pub struct SampleJson {
    pub seq: u64,
    /// `t_ns` · 1e-9: the tick's CLOCK_MONOTONIC time, seconds.
    pub t_s: f64,
    pub net_torque_nm: f64,
    pub flexor_nm: f64,
    pub extensor_nm: f64,
    pub angle_deg: f64,
    pub status: u32,
    pub activations: Activations,
}

/// The activations in use, keyed by muscle name in the interface's order.
#[derive(Debug)]
pub struct Activations {
    values: [f32; nms_core::N_MUSCLES],
    in_use: usize,
}

impl SampleJson {
    pub fn of(sample: &TorqueSample) -> Self {
        let mut values = [0.0; nms_core::N_MUSCLES];
        let in_use = sample.muscles_in_use().min(values.len());
        values[..in_use].copy_from_slice(&sample.activation[..in_use]);
        Self {
            seq: sample.seq,
            t_s: sample.t_ns as f64 * 1e-9,
            net_torque_nm: sample.torque_nm,
            flexor_nm: sample.flexor_nm,
            extensor_nm: sample.extensor_nm,
            angle_deg: sample.angle_rad.to_degrees(),
            status: sample.status,
            activations: Activations { values, in_use },
        }
    }

    /// The object's bytes, written into `buffer` (cleared first, reused between samples).
    pub fn write_into(&self, buffer: &mut Vec<u8>) {
        buffer.clear();
        // Writing numbers and fixed names into a Vec cannot fail; non-finite floats become null.
        let _ = serde_json::to_writer(&mut *buffer, self);
    }
}

impl Serialize for Activations {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.in_use))?;
        for (muscle, value) in Muscle::ALL.iter().zip(&self.values[..self.in_use]) {
            map.serialize_entry(muscle.name(), value)?;
        }
        map.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_object_has_the_interface_fields_and_activations_by_muscle_name() {
        let mut sample = TorqueSample {
            seq: 7,
            t_ns: 1_500_000_000,
            torque_nm: 2.5,
            status: 0x81,
            n_muscles: 6,
            ..TorqueSample::default()
        };
        sample.activation[3] = 0.25;
        let mut bytes = Vec::new();
        SampleJson::of(&sample).write_into(&mut bytes);
        let value: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(value["seq"], 7);
        assert_eq!(value["t_s"], 1.5);
        assert_eq!(value["net_torque_nm"], 2.5);
        assert_eq!(value["status"], 0x81);
        assert_eq!(value["activations"]["BIClong"], 0.25);
        assert_eq!(value["activations"].as_object().unwrap().len(), 6);
    }

    #[test]
    fn muscles_past_the_count_in_use_are_left_out() {
        let sample = TorqueSample {
            n_muscles: 2,
            ..TorqueSample::default()
        };
        let mut bytes = Vec::new();
        SampleJson::of(&sample).write_into(&mut bytes);
        let value: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
        // serde_json's map is sorted by key.
        let names: Vec<&String> = value["activations"].as_object().unwrap().keys().collect();
        assert_eq!(names, ["TRIlat", "TRIlong"]);
    }
}
