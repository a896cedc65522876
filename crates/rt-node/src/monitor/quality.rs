//! The signal quality of one EMG channel, from its raw samples and its chain's fault flags:
//! what a person checks before trusting an electrode.
//!
//! - RMS at rest: the mean-removed RMS of the quietest 250 ms block of the last 10 s (the
//!   noise floor, as long as the subject relaxed at some point).
//! - Mains share: the part of the last whole second's power (mean removed) that lies in the
//!   50 Hz or the 60 Hz bin, whichever is larger. Over exactly one second the bins are 1 Hz
//!   wide, so each is one Goertzel bin, and the mean does not leak into it.
//! - Saturated share: the part of the last whole second the chain flagged SATURATED.
//! - Flat time: how long the chain's FLAT flag has held without a break (0 when not flat).

use std::collections::VecDeque;

use emg_filter::FaultFlags;

/// Length of a rest-RMS block, seconds.
const REST_BLOCK_S: f64 = 0.25;
/// Blocks remembered for the rest RMS: 10 s.
const REST_BLOCKS: usize = 40;
/// The mains frequencies looked at, hertz.
const MAINS_HZ: [f64; 2] = [50.0, 60.0];

/// What the page's quality table shows for one channel.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct QualityFigures {
    /// `None` until a first 250 ms block is complete.
    pub rest_rms_v: Option<f64>,
    /// The larger mains bin, hertz, and its share of the power; `None` until a first second.
    pub mains_hz: Option<f64>,
    pub mains_share: Option<f64>,
    pub saturated_share: Option<f64>,
    pub flat_s: f64,
}

/// Running sums of one block of samples.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    n: usize,
    sum: f64,
    sum_sq: f64,
}

impl Sums {
    fn add(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.sum_sq += x * x;
    }

    /// Σ (x − mean)².
    fn centred_energy(&self) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        (self.sum_sq - self.sum * self.sum / self.n as f64).max(0.0)
    }
}

/// One frequency's Goertzel recurrence over a block.
#[derive(Debug, Clone, Copy)]
struct Goertzel {
    coefficient: f64,
    s1: f64,
    s2: f64,
}

impl Goertzel {
    fn new(hz: f64, rate_hz: f64) -> Self {
        Self {
            coefficient: 2.0 * (2.0 * std::f64::consts::PI * hz / rate_hz).cos(),
            s1: 0.0,
            s2: 0.0,
        }
    }

    fn add(&mut self, x: f64) {
        let s = x + self.coefficient * self.s1 - self.s2;
        self.s2 = self.s1;
        self.s1 = s;
    }

    /// |X_k|² of the block, then starts the next one.
    fn take_power(&mut self) -> f64 {
        let power = self.s1 * self.s1 + self.s2 * self.s2 - self.coefficient * self.s1 * self.s2;
        self.s1 = 0.0;
        self.s2 = 0.0;
        power
    }
}

/// The running statistics of one channel at one sample rate.
#[derive(Debug, Clone)]
pub struct ChannelQuality {
    rest_block_len: usize,
    rest_block: Sums,
    rest_rms: VecDeque<f64>,
    second_len: usize,
    second: Sums,
    second_saturated: usize,
    mains: [Goertzel; 2],
    rate_hz: f64,
    flat_samples: usize,
    figures: QualityFigures,
}

impl ChannelQuality {
    pub fn new(rate_hz: f64) -> Self {
        Self {
            rest_block_len: ((rate_hz * REST_BLOCK_S).round() as usize).max(1),
            rest_block: Sums::default(),
            rest_rms: VecDeque::with_capacity(REST_BLOCKS),
            second_len: (rate_hz.round() as usize).max(1),
            second: Sums::default(),
            second_saturated: 0,
            mains: MAINS_HZ.map(|hz| Goertzel::new(hz, rate_hz)),
            rate_hz,
            flat_samples: 0,
            figures: QualityFigures::default(),
        }
    }

    /// One raw sample, volts (non-finite ones count as 0, as the chain filters them), and the
    /// flags the chain gave it.
    pub fn add(&mut self, raw_v: f64, faults: FaultFlags) {
        let x = if raw_v.is_finite() { raw_v } else { 0.0 };
        self.rest_block.add(x);
        if self.rest_block.n == self.rest_block_len {
            if self.rest_rms.len() == REST_BLOCKS {
                self.rest_rms.pop_front();
            }
            self.rest_rms
                .push_back((self.rest_block.centred_energy() / self.rest_block.n as f64).sqrt());
            self.rest_block = Sums::default();
            self.figures.rest_rms_v = self.rest_rms.iter().copied().reduce(f64::min);
        }
        self.second.add(x);
        self.mains.iter_mut().for_each(|g| g.add(x));
        self.second_saturated += usize::from(faults.contains(FaultFlags::SATURATED));
        if self.second.n == self.second_len {
            self.finish_second();
        }
        self.flat_samples = if faults.contains(FaultFlags::FLAT) {
            self.flat_samples + 1
        } else {
            0
        };
        self.figures.flat_s = self.flat_samples as f64 / self.rate_hz;
    }

    fn finish_second(&mut self) {
        let n = self.second.n as f64;
        let energy = self.second.centred_energy();
        // A sinusoid of amplitude A in bin k: |X_k|² = (A·N/2)², energy A²·N/2 = 2|X_k|²/N.
        let [p50, p60] = self.mains.each_mut().map(|g| 2.0 * g.take_power() / n);
        let (hz, bin) = if p60 > p50 {
            (MAINS_HZ[1], p60)
        } else {
            (MAINS_HZ[0], p50)
        };
        self.figures.mains_hz = Some(hz);
        self.figures.mains_share = Some(if energy > 0.0 {
            (bin / energy).min(1.0)
        } else {
            0.0
        });
        self.figures.saturated_share = Some(self.second_saturated as f64 / n);
        self.second = Sums::default();
        self.second_saturated = 0;
    }

    pub fn figures(&self) -> QualityFigures {
        self.figures
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RATE_HZ: f64 = 2000.0;

    fn feed(quality: &mut ChannelQuality, seconds: f64, signal: impl Fn(f64) -> f64) {
        for k in 0..(seconds * RATE_HZ) as usize {
            quality.add(signal(k as f64 / RATE_HZ), FaultFlags::NONE);
        }
    }

    #[test]
    fn a_pure_mains_tone_is_all_mains_and_its_rms_is_amplitude_over_root_two() {
        let mut q = ChannelQuality::new(RATE_HZ);
        // An offset must not count: the bins of a whole second are orthogonal to DC.
        feed(&mut q, 1.0, |t| {
            0.3 + 1e-3 * (2.0 * std::f64::consts::PI * 60.0 * t).sin()
        });
        let f = q.figures();
        assert_eq!(f.mains_hz, Some(60.0));
        // Rounding only: the offset is 300 times the tone, and the sums of squares and the
        // resonator carry it, losing about 1e-9 of the share.
        assert!((f.mains_share.unwrap() - 1.0).abs() < 1e-7, "{f:?}");
        assert!(
            (f.rest_rms_v.unwrap() - 1e-3 / 2f64.sqrt()).abs() < 1e-12,
            "{f:?}"
        );
    }

    #[test]
    fn a_tone_away_from_mains_has_no_mains_share() {
        let mut q = ChannelQuality::new(RATE_HZ);
        feed(&mut q, 1.0, |t| {
            (2.0 * std::f64::consts::PI * 137.0 * t).sin()
        });
        // Another whole-second bin is orthogonal: zero up to rounding.
        assert!(q.figures().mains_share.unwrap() < 1e-9, "{:?}", q.figures());
    }

    #[test]
    fn rest_rms_is_the_quietest_block_and_flat_time_counts_the_flag() {
        let mut q = ChannelQuality::new(RATE_HZ);
        feed(&mut q, 0.5, |t| {
            if ((t * 1000.0) as u64).is_multiple_of(2) {
                2e-3
            } else {
                -2e-3
            }
        });
        feed(&mut q, 0.25, |t| {
            if ((t * 1000.0) as u64).is_multiple_of(2) {
                1e-5
            } else {
                -1e-5
            }
        });
        assert!(
            (q.figures().rest_rms_v.unwrap() - 1e-5).abs() < 1e-9,
            "{:?}",
            q.figures()
        );
        for _ in 0..500 {
            q.add(0.0, FaultFlags::FLAT);
        }
        assert_eq!(q.figures().flat_s, 0.25);
        q.add(0.0, FaultFlags::NONE);
        assert_eq!(q.figures().flat_s, 0.0);
    }
}
