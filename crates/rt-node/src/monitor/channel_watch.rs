//! Every EMG channel as the monitor sees it: the node's own filter chain (designed from the
//! same configuration) gives the envelope and the fault flags, [`ChannelQuality`] the quality
//! figures. This is how the page names the channel behind CHANNEL_FAULT: the node's status word
//! says only that a mapped channel is at fault.

use emg_filter::{ChainBank, ChainConfig, FaultFlags, MAX_BANK_CHANNELS};

use super::quality::{ChannelQuality, QualityFigures};
use crate::messages::{EmgFrame, MAX_CHANNELS};

/// A fault within this much EMG time still names its channel. The chain holds a fault's flag
/// for `faults.hold_s` itself (as the node's does); this covers the few milliseconds by which
/// the EMG the monitor has filtered and the torque sample it shows can differ.
const RECENT_FAULT_S: f64 = 0.02;

/// The chains and statistics of the channels the stream carries.
pub struct ChannelWatch {
    chain: ChainConfig,
    stream: Option<Stream>,
}

/// What is kept for one stream rate and channel count; a change of either starts anew.
struct Stream {
    rate_hz: f32,
    bank: ChainBank<f64>,
    quality: Vec<ChannelQuality>,
    /// Samples since each channel's last fault; `None` = none yet.
    since_fault: Vec<Option<usize>>,
    recent_samples: usize,
}

/// One channel's row of the quality table.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ChannelRow {
    pub channel: usize,
    pub envelope_v: f64,
    #[serde(flatten)]
    pub figures: QualityFigures,
}

impl ChannelWatch {
    pub fn new(chain: ChainConfig) -> Self {
        Self {
            chain,
            stream: None,
        }
    }

    /// Filters every sample of `frame`. A frame whose rate the chain cannot be designed for, or
    /// that carries no channel, is skipped (the node flags such a stream itself).
    pub fn push(&mut self, frame: &EmgFrame) {
        let channels = frame.channels_in_use().min(MAX_BANK_CHANNELS);
        if channels == 0 {
            return;
        }
        let same = self
            .stream
            .as_ref()
            .is_some_and(|s| s.rate_hz == frame.sample_rate_hz && s.bank.channels() == channels);
        if !same {
            let rate = f64::from(frame.sample_rate_hz);
            self.stream = ChainBank::new(&self.chain, rate, channels)
                .ok()
                .map(|bank| Stream {
                    rate_hz: frame.sample_rate_hz,
                    bank,
                    quality: vec![ChannelQuality::new(rate); channels],
                    since_fault: vec![None; channels],
                    recent_samples: (rate * RECENT_FAULT_S).ceil() as usize,
                });
        }
        let Some(stream) = &mut self.stream else {
            return;
        };
        let mut rows = [[0.0; MAX_BANK_CHANNELS]; emg_filter::MAX_BANK_ROWS];
        let n = frame.samples_in_use().min(rows.len());
        for (s, row) in rows[..n].iter_mut().enumerate() {
            fill_row(row, frame.sample_row(s).unwrap_or_default());
        }
        stream.bank.process_rows(&rows[..n]);
        for (s, raw) in rows[..n].iter().enumerate() {
            let Some(out) = stream.bank.row(s) else { break };
            let per_channel = stream.quality.iter_mut().zip(&mut stream.since_fault);
            for ((quality, since), (&x, &faults)) in per_channel.zip(raw.iter().zip(out.faults)) {
                quality.add(x, faults);
                *since = if faults != FaultFlags::NONE {
                    Some(0)
                } else {
                    since.map(|k| k + 1)
                };
            }
        }
    }

    /// The newest envelope of every channel, volts.
    pub fn envelopes(&self) -> Vec<f64> {
        self.stream
            .as_ref()
            .map_or_else(Vec::new, |s| s.bank.envelopes().to_vec())
    }

    /// Channels whose chain flagged a fault within the last [`RECENT_FAULT_S`].
    pub fn recently_faulted(&self) -> Vec<usize> {
        let Some(s) = &self.stream else {
            return Vec::new();
        };
        s.since_fault
            .iter()
            .enumerate()
            .filter(|(_, since)| since.is_some_and(|k| k < s.recent_samples))
            .map(|(c, _)| c)
            .collect()
    }

    /// The quality table, one row per channel.
    pub fn rows(&self) -> Vec<ChannelRow> {
        let Some(s) = &self.stream else {
            return Vec::new();
        };
        s.quality
            .iter()
            .zip(s.bank.envelopes())
            .enumerate()
            .map(|(channel, (q, &envelope_v))| ChannelRow {
                channel,
                envelope_v,
                figures: q.figures(),
            })
            .collect()
    }
}

/// One sample of every carried channel into a bank row, as f64.
fn fill_row(row: &mut [f64; MAX_BANK_CHANNELS], samples: &[f32]) {
    for (x, &v) in row.iter_mut().zip(samples.iter().take(MAX_CHANNELS)) {
        *x = f64::from(v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ±0.1 mV alternating: never flat, never saturated.
    fn square(k: usize) -> f32 {
        if k.is_multiple_of(2) {
            1e-4
        } else {
            -1e-4
        }
    }

    fn frame(seq: u64, value: impl Fn(usize) -> f32) -> EmgFrame {
        let mut f = EmgFrame {
            seq,
            t_ns: 1_000_000_000 + seq * 1_000_000,
            sample_rate_hz: 2000.0,
            n_channels: 2,
            n_samples: 2,
            ..EmgFrame::zeroed()
        };
        for s in 0..2 {
            f.set_sample(s, 0, value(seq as usize * 2 + s));
            f.set_sample(
                s,
                1,
                1e-4 * if (seq as usize * 2 + s).is_multiple_of(2) {
                    1.0
                } else {
                    -1.0
                },
            );
        }
        f
    }

    #[test]
    fn a_non_finite_channel_is_named_and_a_clean_one_is_not() {
        let mut watch = ChannelWatch::new(ChainConfig::default());
        for seq in 0..100 {
            watch.push(&frame(seq, |k| if k == 150 { f32::NAN } else { square(k) }));
        }
        assert_eq!(watch.recently_faulted(), vec![0]);
        // Past the chain's 0.2 s hold (sample 550) and the 20 ms after it, no longer recent.
        for seq in 100..300 {
            watch.push(&frame(seq, square));
        }
        assert_eq!(watch.recently_faulted(), Vec::<usize>::new());
        assert_eq!(watch.envelopes().len(), 2);
        assert_eq!(watch.rows().len(), 2);
    }
}
