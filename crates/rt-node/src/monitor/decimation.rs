//! The page's share of the 1 kHz torque: one point per [`SAMPLES_PER_POINT`] samples (100 Hz,
//! a point per 1–2 pixel columns of a 10 s plot), the last sample's values, with the status
//! bits OR-ed over the point's samples so that a one-tick OVERRUN or CLAMPED still shows.

use crate::messages::TorqueSample;

/// Samples per point: 10 ms of the node's output.
pub const SAMPLES_PER_POINT: usize = 10;

/// What one point carries: the last sample, and every status bit any of its samples had.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub last: TorqueSample,
    pub status_any: u32,
}

/// Collects samples into points.
#[derive(Debug, Default)]
pub struct Decimator {
    count: usize,
    status_any: u32,
}

impl Decimator {
    /// Takes one sample; every [`SAMPLES_PER_POINT`]-th completes a point.
    pub fn push(&mut self, sample: &TorqueSample) -> Option<Point> {
        self.count += 1;
        self.status_any |= sample.status;
        if self.count < SAMPLES_PER_POINT {
            return None;
        }
        let point = Point {
            last: *sample,
            status_any: self.status_any,
        };
        *self = Self::default();
        Some(point)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_per_ten_samples_keeps_the_last_values_and_every_bit() {
        let mut decimator = Decimator::default();
        let mut points = Vec::new();
        for seq in 0..25u64 {
            let sample = TorqueSample {
                seq,
                torque_nm: seq as f64,
                status: if seq == 3 { 0x20 } else { 0x01 },
                ..TorqueSample::default()
            };
            points.extend(decimator.push(&sample));
        }
        assert_eq!(points.len(), 2);
        assert_eq!(points[0].last.seq, 9);
        assert_eq!(points[0].last.torque_nm, 9.0);
        assert_eq!(points[0].status_any, 0x21, "the OVERRUN of seq 3 is kept");
        assert_eq!(points[1].last.seq, 19);
        assert_eq!(points[1].status_any, 0x01);
    }
}
