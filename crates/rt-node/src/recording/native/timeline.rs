//! Where the records of a native file fall in time: the one rule the reader places records by
//! and the recorder checks live messages against before writing them, so that every file the
//! recorder writes is one the reader reads.
//!
//! EMG blocks share the header's rate and channel count and lie on one uniform clock from the
//! first block: a block may start after the previous one ends (the gap is filled with NaN, up to
//! a bound on all gaps together) but not before it. Joint states advance strictly in time.

use super::format::{EmgBlock, JointRecord};

/// The NaN filling of all gaps between EMG blocks together adds at most this many values
/// (samples × channels): 128 MiB as f64, e.g. 23 min of 6 channels at 2 kHz. A file that needs
/// more has broken stamps rather than a paused stream, and is refused before any of it is
/// allocated.
const MAX_GAP_FILL_VALUES: u64 = 1 << 24;

/// The EMG clock of one file, as far as its blocks have been placed.
#[derive(Debug, Clone)]
pub(super) struct EmgTimeline {
    rate_hz: f64,
    n_channels: usize,
    max_fill_samples: u64,
    /// Stamp of the first EMG block.
    t0_ns: Option<u64>,
    /// EMG samples placed so far, the NaN filling included.
    samples: u64,
    filled_samples: u64,
}

impl EmgTimeline {
    /// The clock of a file whose header states this EMG rate and channel count.
    pub fn new(rate_hz: f64, n_channels: usize) -> Self {
        Self {
            rate_hz,
            n_channels,
            max_fill_samples: MAX_GAP_FILL_VALUES / n_channels.max(1) as u64,
            t0_ns: None,
            samples: 0,
            filled_samples: 0,
        }
    }

    /// Places `block` after the blocks before it: returns how many NaN samples go before it, or
    /// why it cannot follow them (nothing is placed then).
    pub fn place(&mut self, block: &EmgBlock) -> Result<u64, String> {
        let n_channels = self.n_channels;
        if block.n_channels as usize != n_channels
            || !block.samples.len().is_multiple_of(n_channels.max(1))
        {
            return Err(format!(
                "EMG block of {} channels and {} values; the header has {n_channels} channels",
                block.n_channels,
                block.samples.len()
            ));
        }
        let rate = self.rate_hz;
        // f32 against the header's f64: 1e-6 is ten f32 roundings.
        let rate_matches = (f64::from(block.sample_rate_hz) - rate).abs() / rate <= 1e-6; // false for NaN
        if !rate_matches {
            return Err(format!(
                "EMG block at {} Hz; the header says {rate} Hz",
                block.sample_rate_hz
            ));
        }
        let t0 = self.t0_ns.unwrap_or(block.t_ns);
        let position = (block.t_ns as f64 - t0 as f64) * 1e-9 * rate;
        let gap = (position - self.samples as f64).round();
        if gap < 0.0 {
            return Err(format!(
                "EMG block at {} ns overlaps the previous one",
                block.t_ns
            ));
        }
        if self.filled_samples as f64 + gap > self.max_fill_samples as f64 {
            return Err(format!(
                "EMG block at {} ns leaves a gap of {} s ({gap} samples at {rate} Hz) after the previous one; the NaN filling of all gaps together is bounded by {} samples ({MAX_GAP_FILL_VALUES} values over {n_channels} channels)",
                block.t_ns,
                gap / rate,
                self.max_fill_samples,
            ));
        }
        let gap = gap as u64;
        self.t0_ns = Some(t0);
        self.filled_samples += gap;
        self.samples += gap + (block.samples.len() / n_channels.max(1)) as u64;
        Ok(gap)
    }
}

/// The joint-state clock of one file, as far as its joint states have been placed.
#[derive(Debug, Clone, Default)]
pub(super) struct JointTimeline {
    last_s: Option<f64>,
}

impl JointTimeline {
    /// Places `joint` after the joint states before it: returns its time in seconds, or why it
    /// cannot follow them (nothing is placed then).
    pub fn place(&mut self, joint: &JointRecord) -> Result<f64, String> {
        let t_s = joint.t_ns as f64 * 1e-9;
        if self.last_s.is_some_and(|last| t_s <= last) {
            return Err(format!("joint state at {} ns does not advance", joint.t_ns));
        }
        self.last_s = Some(t_s);
        Ok(t_s)
    }
}
