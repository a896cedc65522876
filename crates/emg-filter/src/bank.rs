//! The chain of every channel of a stream at once: the stages of [`ChannelChain`] for up to
//! [`MAX_BANK_CHANNELS`] channels, laid out structure-of-arrays across channels so that the
//! compiler runs [`LANES`] channels with each SIMD instruction (SSE2, the x86-64 baseline,
//! holds 4 `f32` or 2 `f64`; no target-specific flag is needed).
//!
//! Bit for bit the chain of [`ChannelChain`], channel by channel: every section runs the very
//! recurrence of biquad's `DirectForm2Transposed::run`, operation for operation and without
//! FMA, on coefficients rounded by the same function, and the fault check is
//! [`FaultDetector::check`](crate::FaultDetector::check) written as selects instead of
//! branches. `tests/bank_equivalence.rs` checks every envelope, excitation and flag against
//! independent [`ChannelChain`]s. [`ChannelChain`] stays the single-channel API and the
//! reference.
//!
//! # Examples
//!
//! ```
//! use emg_filter::{ChainBank, ChainConfig, FaultFlags};
//! let config = ChainConfig { mvc_v: Some(0.9e-3), ..ChainConfig::default() };
//! let mut bank = ChainBank::<f32>::new(&config, 2000.0, 6).unwrap();
//! // One sample of every channel; channel 5 is missing, so it is a NaN fault.
//! bank.process(&[1e-4, 2e-4, -1e-4, 0.5e-4, 3e-4]);
//! assert!(bank.faults()[0].is_empty() && (0.0..=1.0).contains(&bank.excitations()[0]));
//! assert_eq!(bank.faults()[5], FaultFlags::NON_FINITE);
//! assert_eq!(bank.envelopes().len(), 6);
//! ```
//!
//! [`ChannelChain`]: crate::ChannelChain

use core::fmt;

use biquad::Coefficients;

use crate::butterworth::{Sos, MAX_SECTIONS};
use crate::chain::{ChainConfig, ChainDesign, ChainError, MAX_NOTCH_HARMONICS};
use crate::faults::{FaultFlags, FaultLanes, FaultThresholds};
use crate::mvc::MvcNormalizer;
use crate::sample::Sample;
use crate::sos_filter::section_coefficients;

/// Most channels one bank runs (the 16 channels of an `EmgFrame`).
pub const MAX_BANK_CHANNELS: usize = 16;

/// Channels computed side by side: one SSE2 register of `f32`, two of `f64`.
pub const LANES: usize = 4;

const MAX_GROUPS: usize = MAX_BANK_CHANNELS / LANES;

/// Sections before rectification: the band-pass, then every mains band-stop.
const MAX_CASCADE: usize = MAX_SECTIONS * (1 + MAX_NOTCH_HARMONICS);

/// One value per channel of a group.
type Lanes<T> = [T; LANES];

/// Why a bank could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BankError {
    /// The channel count is 0 or above [`MAX_BANK_CHANNELS`].
    ChannelCount {
        /// The count asked for.
        channels: usize,
    },
    /// A stage of the chain is invalid at this rate (the same for every channel).
    Chain(ChainError),
}

impl fmt::Display for BankError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ChannelCount { channels } => {
                write!(f, "{channels} channels is outside 1..={MAX_BANK_CHANNELS}")
            }
            Self::Chain(e) => write!(f, "{e}"),
        }
    }
}

impl core::error::Error for BankError {}

/// The results of the newest sample, lane group by lane group.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct Newest<T: Sample> {
    envelope: [Lanes<T>; MAX_GROUPS],
    excitation: [Lanes<T>; MAX_GROUPS],
    faults: [[FaultFlags; LANES]; MAX_GROUPS],
}

/// One section's coefficients, repeated in every lane (every channel runs the same design).
/// Aligned so that SSE instructions take the lanes straight from memory.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct LaneCoefficients<T: Sample> {
    b0: Lanes<T>,
    b1: Lanes<T>,
    b2: Lanes<T>,
    a1: Lanes<T>,
    a2: Lanes<T>,
}

impl<T: Sample> LaneCoefficients<T> {
    fn splat(c: Coefficients<T>) -> Self {
        Self {
            b0: [c.b0; LANES],
            b1: [c.b1; LANES],
            b2: [c.b2; LANES],
            a1: [c.a1; LANES],
            a2: [c.a2; LANES],
        }
    }

    fn identity() -> Self {
        Self::splat(Coefficients {
            b0: T::one(),
            b1: T::zero(),
            b2: T::zero(),
            a1: T::zero(),
            a2: T::zero(),
        })
    }
}

/// One section's state in every lane.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct LaneState<T: Sample> {
    s1: Lanes<T>,
    s2: Lanes<T>,
}

impl<T: Sample> LaneState<T> {
    fn zero() -> Self {
        Self {
            s1: [T::zero(); LANES],
            s2: [T::zero(); LANES],
        }
    }

    /// Direct form II transposed, exactly as biquad 0.5 `DirectForm2Transposed::run` computes
    /// it (same operations in the same order, so the same rounding), in every lane.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // one index over seven lane arrays reads best
    fn run(&mut self, c: &LaneCoefficients<T>, x: &mut Lanes<T>) {
        for l in 0..LANES {
            let input = x[l];
            let out = self.s1[l] + c.b0[l] * input;
            self.s1[l] = self.s2[l] + c.b1[l] * input - c.a1[l] * out;
            self.s2[l] = c.b2[l] * input - c.a2[l] * out;
            x[l] = out;
        }
    }
}

/// [`LANES`] channels: their filter states and newest results.
#[derive(Clone, Copy, Debug)]
struct LaneGroup<T: Sample> {
    detectors: FaultLanes<T, LANES>,
    cascade: [LaneState<T>; MAX_CASCADE],
    envelope_filter: [LaneState<T>; MAX_SECTIONS],
    /// The channel each lane reads: its own, or for a lane past the channel count the
    /// group's first, so that the lane is exactly as quiet as a real channel and never keeps
    /// the fault check off its fast path.
    source: [usize; LANES],
}

/// The chains of `channels` channels at one sample rate, all with the same [`ChainConfig`].
/// Build a new one when the rate changes.
#[derive(Clone, Copy, Debug)]
pub struct ChainBank<T: Sample> {
    channels: usize,
    thresholds: FaultThresholds<T>,
    cascade: [LaneCoefficients<T>; MAX_CASCADE],
    cascade_len: usize,
    envelope_filter: [LaneCoefficients<T>; MAX_SECTIONS],
    envelope_len: usize,
    normalizer: Option<MvcNormalizer<T>>,
    groups: [LaneGroup<T>; MAX_GROUPS],
    newest: Newest<T>,
}

impl<T: Sample> ChainBank<T> {
    /// Designs every filter of `config` for `channels` channels of a stream at `fs_hz`; zero
    /// state, as [`ChannelChain::new`](crate::ChannelChain::new) for each channel.
    ///
    /// # Errors
    ///
    /// [`BankError::ChannelCount`] unless `1 ≤ channels ≤ MAX_BANK_CHANNELS`, else
    /// [`BankError::Chain`] with the error [`ChannelChain::new`](crate::ChannelChain::new) gives.
    pub fn new(config: &ChainConfig, fs_hz: f64, channels: usize) -> Result<Self, BankError> {
        if channels == 0 || channels > MAX_BANK_CHANNELS {
            return Err(BankError::ChannelCount { channels });
        }
        let mut cascade = [LaneCoefficients::identity(); MAX_CASCADE];
        let mut cascade_len = 0;
        let mut append = |sos: &Sos| {
            for row in sos.sections() {
                cascade[cascade_len] = LaneCoefficients::splat(section_coefficients(row));
                cascade_len += 1;
            }
        };
        let mut notches = [None; MAX_NOTCH_HARMONICS];
        let mut notch_count = 0;
        let design = ChainDesign::new(config, fs_hz, |sos| {
            notches[notch_count] = Some(*sos);
            notch_count += 1;
        })
        .map_err(BankError::Chain)?;
        append(&design.bandpass);
        notches.iter().flatten().for_each(&mut append);
        let mut envelope_filter = [LaneCoefficients::identity(); MAX_SECTIONS];
        for (lanes, row) in envelope_filter.iter_mut().zip(design.envelope.sections()) {
            *lanes = LaneCoefficients::splat(section_coefficients(row));
        }
        let group = LaneGroup {
            detectors: FaultLanes::new(),
            cascade: [LaneState::zero(); MAX_CASCADE],
            envelope_filter: [LaneState::zero(); MAX_SECTIONS],
            source: [0; LANES],
        };
        let mut groups = [group; MAX_GROUPS];
        for (g, group) in groups.iter_mut().enumerate() {
            group.source = core::array::from_fn(|l| {
                let c = g * LANES + l;
                if c < channels {
                    c
                } else {
                    g * LANES
                }
            });
        }
        Ok(Self {
            channels,
            thresholds: design.faults,
            cascade,
            cascade_len,
            envelope_filter,
            envelope_len: design.envelope.sections().len(),
            normalizer: design.normalizer,
            groups,
            newest: Newest {
                envelope: [[T::zero(); LANES]; MAX_GROUPS],
                excitation: [[T::zero(); LANES]; MAX_GROUPS],
                faults: [[FaultFlags::NONE; LANES]; MAX_GROUPS],
            },
        })
    }

    /// The number of channels.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Runs one raw sample (volts) of every channel through every stage: `raw[c]` is channel
    /// c; a channel beyond `raw.len()` gets NaN (it is missing: a NON_FINITE fault), entries
    /// beyond the channel count are ignored. Never fails, never allocates; read the results
    /// with [`envelopes`](Self::envelopes), [`excitations`](Self::excitations) and
    /// [`faults`](Self::faults).
    #[inline]
    pub fn process(&mut self, raw: &[T]) {
        let used_groups = self.channels.div_ceil(LANES);
        let newest = &mut self.newest;
        for (g, group) in self.groups[..used_groups].iter_mut().enumerate() {
            let mut x = lanes_of(raw, &group.source);
            group
                .detectors
                .check(&self.thresholds, &mut x, &mut newest.faults[g]);
            for (state, c) in group.cascade[..self.cascade_len]
                .iter_mut()
                .zip(&self.cascade)
            {
                state.run(c, &mut x);
            }
            for v in &mut x {
                *v = v.abs();
            }
            for (state, c) in group.envelope_filter[..self.envelope_len]
                .iter_mut()
                .zip(&self.envelope_filter)
            {
                state.run(c, &mut x);
            }
            newest.envelope[g] = x;
            if let Some(normalizer) = &self.normalizer {
                newest.excitation[g] = x.map(|e| normalizer.normalize(e));
            }
        }
    }

    /// Envelope of each channel at the newest sample, volts.
    #[inline]
    pub fn envelopes(&self) -> &[T] {
        &self.newest.envelope.as_flattened()[..self.channels]
    }

    /// Excitation u = clip(envelope / MVC, 0, 1) of each channel at the newest sample; all 0
    /// when no MVC is configured.
    #[inline]
    pub fn excitations(&self) -> &[T] {
        &self.newest.excitation.as_flattened()[..self.channels]
    }

    /// Fault flags of each channel at the newest sample.
    #[inline]
    pub fn faults(&self) -> &[FaultFlags] {
        &self.newest.faults.as_flattened()[..self.channels]
    }
}

/// The input of each lane: `raw[source[l]]`, NaN for a channel `raw` lacks.
#[inline(always)]
fn lanes_of<T: Sample>(raw: &[T], source: &[usize; LANES]) -> Lanes<T> {
    let first = source[0];
    if source[LANES - 1] == first + LANES - 1 {
        if let Some(Ok(lanes)) = raw.get(first..first + LANES).map(Lanes::<T>::try_from) {
            return lanes;
        }
    }
    core::array::from_fn(|l| raw.get(source[l]).copied().unwrap_or_else(T::nan))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ChannelChain;

    #[test]
    fn channel_counts_outside_the_bank_are_refused() {
        let config = ChainConfig::default();
        for channels in [0, MAX_BANK_CHANNELS + 1] {
            assert_eq!(
                ChainBank::<f32>::new(&config, 2000.0, channels).map(|_| ()),
                Err(BankError::ChannelCount { channels })
            );
        }
        assert!(ChainBank::<f64>::new(&config, 2000.0, MAX_BANK_CHANNELS).is_ok());
    }

    #[test]
    fn chain_errors_are_those_of_channel_chain() {
        // 450 Hz is above Nyquist at 800 Hz: the band-pass design fails for bank and chain alike.
        let config = ChainConfig::default();
        let chain_error = ChannelChain::<f32>::new(&config, 800.0).unwrap_err();
        assert_eq!(
            ChainBank::<f32>::new(&config, 800.0, 4).map(|_| ()),
            Err(BankError::Chain(chain_error))
        );
    }

    #[test]
    fn missing_channels_are_non_finite_and_extra_entries_ignored() {
        let mut bank = ChainBank::<f64>::new(&ChainConfig::default(), 2000.0, 6).unwrap();
        bank.process(&[1e-4; 4]);
        let nf = FaultFlags::NON_FINITE;
        assert_eq!(
            bank.faults(),
            [
                FaultFlags::NONE,
                FaultFlags::NONE,
                FaultFlags::NONE,
                FaultFlags::NONE,
                nf,
                nf
            ]
        );
        // Entries past the channel count are not channels of the bank.
        let mut bank = ChainBank::<f64>::new(&ChainConfig::default(), 2000.0, 2).unwrap();
        bank.process(&[1e-4, 1e-4, f64::NAN]);
        assert_eq!(bank.faults(), [FaultFlags::NONE; 2]);
        assert_eq!(bank.envelopes().len(), 2);
    }
}
