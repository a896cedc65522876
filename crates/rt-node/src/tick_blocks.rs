//! A recording cut into what a live source publishes each millisecond: the joint state of the
//! tick, then an `EmgFrame` with the samples that complete it. `offline` feeds these straight
//! into the pipeline and `replay` publishes them, so both give the pipeline the same input.

use emg_filter::TickClock;
use nms_core::Muscle;

use crate::messages::{EmgFrame, JointState, MAX_CHANNELS, MAX_SAMPLES_PER_FRAME};
use crate::recording::Recording;

const NS_PER_MS: u64 = 1_000_000;

/// Which recording channel goes out on each `EmgFrame` channel: the six `<M>_emg_v` columns in
/// the interface's muscle order when the recording has them all (so the default config's
/// channel i = muscle i works), otherwise the recording's channels in file order, the first 16.
///
/// A recording with more than 16 channels first loses those that are zero throughout: unused
/// amplifier slots (the pyomeca C3D has 19 of its 38 so, and its biceps and triceps lie past
/// the first 16), so that the channels with signal fit in a frame.
pub fn frame_channels(rec: &Recording) -> Vec<usize> {
    let by_muscle: Option<Vec<usize>> = Muscle::ALL
        .iter()
        .map(|m| rec.emg.channel_index(&format!("{}_emg_v", m.name())))
        .collect();
    by_muscle.unwrap_or_else(|| {
        let all = 0..rec.emg.n_channels();
        if rec.emg.n_channels() <= MAX_CHANNELS {
            return all.collect();
        }
        all.filter(|&c| rec.emg.channel(c).any(|v| v != 0.0))
            .take(MAX_CHANNELS)
            .collect()
    })
}

/// How many of the recording's channels [`frame_channels`] leaves out of a frame, which carries
/// at most 16: what `offline` and `replay` warn about, since those channels are never seen.
pub fn channels_left_out(rec: &Recording) -> usize {
    if rec.emg.n_channels() <= MAX_CHANNELS {
        return 0;
    }
    rec.emg.n_channels() - frame_channels(rec).len()
}

/// What one millisecond of the recording publishes.
#[derive(Debug, Clone, Copy)]
pub struct TickBlock {
    /// Index of the tick from the recording's first sample.
    pub tick: u64,
    /// The tick's time on the recording's clock, s (`t0_s + tick` ms).
    pub time_s: f64,
    /// `None` when the recording has no angle.
    pub joint: Option<JointState>,
    /// The samples with time in (previous tick, this tick]; empty for none.
    pub frame: EmgFrame,
}

/// Iterates a recording tick by tick; sample times are `base_ns` + their offset in the stream.
pub struct TickBlocks<'a> {
    rec: &'a Recording,
    channels: Vec<usize>,
    clock: TickClock,
    base_ns: u64,
    tick: u64,
    next_sample: u64,
    frame_seq: u64,
}

impl<'a> TickBlocks<'a> {
    /// Fails when the rate is outside what the tick hand-off supports (500 Hz – 10 kHz).
    pub fn new(rec: &'a Recording, base_ns: u64) -> anyhow::Result<Self> {
        let rate = rec.emg.sample_rate_hz as f32;
        let clock = TickClock::new(f64::from(rate)).map_err(|e| {
            anyhow::anyhow!(
                "{}: {e}, the rates whose samples the 1 ms ticks can carry",
                rec.source.display()
            )
        })?;
        anyhow::ensure!(
            rec.emg.n_samples() > 0,
            "{}: no EMG samples",
            rec.source.display()
        );
        Ok(Self {
            rec,
            channels: frame_channels(rec),
            clock,
            base_ns,
            tick: 0,
            next_sample: 0,
            frame_seq: 0,
        })
    }

    /// How many ticks the recording gives (the last one that has a sample).
    pub fn tick_count(&self) -> u64 {
        let n = self.rec.emg.n_samples() as u64;
        self.clock.first_tick_of_sample(n - 1) + 1
    }
}

impl Iterator for TickBlocks<'_> {
    type Item = TickBlock;

    fn next(&mut self) -> Option<TickBlock> {
        let total = self.rec.emg.n_samples() as u64;
        if self.next_sample >= total {
            return None;
        }
        let end = self.clock.samples_through_tick(self.tick).min(total);
        let mut frame = EmgFrame::zeroed();
        frame.seq = self.frame_seq;
        frame.t_ns = self.base_ns + self.clock.sample_time_ns(self.next_sample);
        frame.sample_rate_hz = self.rec.emg.sample_rate_hz as f32;
        frame.n_channels = self.channels.len() as u32;
        let width = self.rec.emg.n_channels();
        let count = (end - self.next_sample) as usize;
        debug_assert!(
            count <= MAX_SAMPLES_PER_FRAME,
            "at most 10 samples per ms at 10 kHz"
        );
        for s in 0..count {
            let row = (self.next_sample as usize + s) * width;
            for (c, &source) in self.channels.iter().enumerate() {
                frame.samples[s * MAX_CHANNELS + c] = self.rec.emg.samples[row + source] as f32;
            }
        }
        frame.n_samples = count as u32;
        if count > 0 {
            self.frame_seq += 1;
        }
        let time_s = self.rec.emg.t0_s + self.tick as f64 / 1000.0;
        let t_ns = self.base_ns + self.tick * NS_PER_MS;
        let joint = self.rec.angle.as_ref().and_then(|track| {
            let angle_deg = track.elbow_angle_deg_at(time_s)?;
            Some(JointState {
                seq: self.tick,
                t_ns,
                angle_rad: angle_deg.to_radians(),
                velocity_rad_s: 0.0,
            })
        });
        let block = TickBlock {
            tick: self.tick,
            time_s,
            joint,
            frame,
        };
        self.next_sample = end;
        self.tick += 1;
        Some(block)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::EmgData;

    fn recording(n_channels: usize, silent: &[usize]) -> Recording {
        let n_samples = 4;
        let samples = (0..n_samples * n_channels)
            .map(|i| {
                if silent.contains(&(i % n_channels)) {
                    0.0
                } else {
                    1e-4
                }
            })
            .collect();
        Recording {
            source: "test".into(),
            emg: EmgData {
                sample_rate_hz: 2000.0,
                labels: (0..n_channels).map(|c| format!("ch{c}")).collect(),
                units: vec!["V".into(); n_channels],
                t0_s: 0.0,
                samples,
            },
            angle: None,
            warnings: vec![],
        }
    }

    #[test]
    fn up_to_16_channels_go_out_as_they_are_even_when_silent() {
        assert_eq!(frame_channels(&recording(3, &[1])), vec![0, 1, 2]);
    }

    #[test]
    fn past_16_channels_the_silent_ones_make_room() {
        // 20 channels, 0 and 5..=8 all zero: the 15 with signal, then nothing more to take.
        let rec = recording(20, &[0, 5, 6, 7, 8]);
        let expected: Vec<usize> = [1, 2, 3, 4].into_iter().chain(9..20).collect();
        assert_eq!(frame_channels(&rec), expected);
        // 20 channels all with signal: the first 16.
        assert_eq!(
            frame_channels(&recording(20, &[])),
            (0..16).collect::<Vec<_>>()
        );
    }
}
