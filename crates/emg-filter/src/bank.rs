//! The chain of every channel of a stream at once: the stages of [`ChannelChain`] for up to
//! [`MAX_BANK_CHANNELS`] channels, laid out structure-of-arrays across channels so that the
//! compiler runs a group of adjacent channels with each SIMD instruction. The code is plain
//! Rust over fixed-size lane arrays, compiled twice: for the build's target (SSE2, the x86-64
//! baseline: groups of 8 `f32` or 4 `f64`) and, with the `std` feature on x86-64, for AVX2
//! (groups of 8), which [`ChainBank::new`] picks when the CPU reports it.
//! Binaries need no target flag and run on any x86-64.
//!
//! Bit for bit the chain of [`ChannelChain`], channel by channel: every section runs the very
//! recurrence of biquad's `DirectForm2Transposed::run`, operation for operation, on
//! coefficients rounded by the same function (neither kernel enables FMA, so both round
//! alike), and the fault check runs [`FaultDetector::check`](crate::FaultDetector::check)
//! itself whenever a sample could raise or hold a flag. The tests of this module check every
//! envelope, excitation and flag of every kernel the CPU has against independent
//! [`ChannelChain`]s. [`ChannelChain`] stays the single-channel API and the reference.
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

/// Widest group of channels computed together.
const MAX_LANES: usize = 8;

/// Sections before rectification: the band-pass, then every mains band-stop.
const MAX_CASCADE: usize = MAX_SECTIONS * (1 + MAX_NOTCH_HARMONICS);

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

/// One value per channel, aligned so that a group of lanes loads as whole SIMD registers.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct PerChannel<T>([T; MAX_BANK_CHANNELS]);

impl<T: Copy> PerChannel<T> {
    /// The `L` values of group `g` (channels `g·L .. g·L + L`).
    #[inline(always)]
    fn group_mut<const L: usize>(&mut self, g: usize) -> &mut [T; L] {
        &mut self.0.as_chunks_mut::<L>().0[g]
    }
}

/// A coefficient repeated in every lane of a group.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Splat<T>([T; MAX_LANES]);

impl<T: Copy> Splat<T> {
    #[inline(always)]
    fn lanes<const L: usize>(&self) -> &[T; L] {
        &self.0.as_chunks::<L>().0[0]
    }
}

/// Which numerator a section has. Three of the four sections of a Butterworth band-pass have
/// a double zero at z = 1 or z = −1, i.e. a numerator of exactly 1 ∓ 2z⁻¹ + z⁻²: multiplying
/// by 1 changes nothing and by ±2 equals ±(x + x) exactly, so those sections skip three of
/// five multiplications and still round like the full recurrence.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Numerator {
    Full,
    /// 1 + 2z⁻¹ + z⁻² (double zero at z = −1).
    DoubleZeroAtMinusOne,
    /// 1 − 2z⁻¹ + z⁻² (double zero at z = 1).
    DoubleZeroAtPlusOne,
}

/// One second-order section, its coefficients repeated across lanes.
#[derive(Clone, Copy, Debug)]
struct Section<T> {
    numerator: Numerator,
    b0: Splat<T>,
    b1: Splat<T>,
    b2: Splat<T>,
    a1: Splat<T>,
    a2: Splat<T>,
}

/// The state of one section in every channel.
#[derive(Clone, Copy, Debug)]
struct SectionState<T> {
    s1: PerChannel<T>,
    s2: PerChannel<T>,
}

impl<T: Sample> Section<T> {
    fn new(c: Coefficients<T>) -> Self {
        let (one, two) = (T::one(), T::one() + T::one());
        let numerator = match (c.b0 == one && c.b2 == one, c.b1) {
            (true, b1) if b1 == two => Numerator::DoubleZeroAtMinusOne,
            (true, b1) if b1 == -two => Numerator::DoubleZeroAtPlusOne,
            _ => Numerator::Full,
        };
        let splat = |v| Splat([v; MAX_LANES]);
        Self {
            numerator,
            b0: splat(c.b0),
            b1: splat(c.b1),
            b2: splat(c.b2),
            a1: splat(c.a1),
            a2: splat(c.a2),
        }
    }

    /// Direct form II transposed exactly as biquad 0.5 `DirectForm2Transposed::run` computes
    /// it: `out = s1 + b0·x; s1 = s2 + b1·x − a1·out; s2 = b2·x − a2·out`, the same operations
    /// in the same order (so the same rounding), in the `L` lanes of group `g`.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // one index over seven lane arrays reads best
    fn run<const L: usize>(&self, state: &mut SectionState<T>, g: usize, x: &mut [T; L]) {
        let (s1, s2) = (state.s1.group_mut::<L>(g), state.s2.group_mut::<L>(g));
        let (a1, a2) = (self.a1.lanes::<L>(), self.a2.lanes::<L>());
        match self.numerator {
            Numerator::Full => {
                let (b0, b1, b2) = (
                    self.b0.lanes::<L>(),
                    self.b1.lanes::<L>(),
                    self.b2.lanes::<L>(),
                );
                for l in 0..L {
                    let input = x[l];
                    let out = s1[l] + b0[l] * input;
                    s1[l] = s2[l] + b1[l] * input - a1[l] * out;
                    s2[l] = b2[l] * input - a2[l] * out;
                    x[l] = out;
                }
            }
            // b0 = b2 = 1, b1 = ±2: b0·x = x, b1·x = ±(x + x), b2·x = x, all exact.
            Numerator::DoubleZeroAtMinusOne => {
                for l in 0..L {
                    let input = x[l];
                    let out = s1[l] + input;
                    s1[l] = s2[l] + (input + input) - a1[l] * out;
                    s2[l] = input - a2[l] * out;
                    x[l] = out;
                }
            }
            Numerator::DoubleZeroAtPlusOne => {
                for l in 0..L {
                    let input = x[l];
                    let out = s1[l] + input;
                    s1[l] = s2[l] - (input + input) - a1[l] * out;
                    s2[l] = input - a2[l] * out;
                    x[l] = out;
                }
            }
        }
    }
}

/// How [`ChainBank::process`] runs, chosen once by [`Kernel::detect`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kernel {
    /// Compiled for the build's target (SSE2 on x86-64).
    Baseline,
    /// Compiled for AVX2, used only where the CPU reports it.
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    Avx2,
}

impl Kernel {
    /// The widest kernel this CPU runs.
    fn detect() -> Self {
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        if std::is_x86_feature_detected!("avx2") {
            return Self::Avx2;
        }
        Self::Baseline
    }
}

/// The results of the newest sample.
#[derive(Clone, Copy, Debug)]
struct Newest<T> {
    envelope: PerChannel<T>,
    excitation: PerChannel<T>,
    faults: PerChannel<FaultFlags>,
}

/// The chains of `channels` channels at one sample rate, all with the same [`ChainConfig`].
/// Build a new one when the rate changes.
#[derive(Clone, Copy, Debug)]
pub struct ChainBank<T: Sample> {
    channels: usize,
    kernel: Kernel,
    thresholds: FaultThresholds<T>,
    detectors: FaultLanes<T, MAX_BANK_CHANNELS>,
    cascade: [Section<T>; MAX_CASCADE],
    cascade_state: [SectionState<T>; MAX_CASCADE],
    cascade_len: usize,
    envelope_filter: [Section<T>; MAX_SECTIONS],
    envelope_state: [SectionState<T>; MAX_SECTIONS],
    envelope_len: usize,
    normalizer: Option<MvcNormalizer<T>>,
    /// The channel each lane reads: its own, or for a lane past the channel count the last
    /// channel (in the same group, the only one with such lanes), so that the lane is exactly
    /// as quiet as a real channel and never keeps the fault check off its fast path.
    source: PerChannel<usize>,
    newest: Newest<T>,
}

impl<T: Sample> ChainBank<T> {
    /// Designs every filter of `config` for `channels` channels of a stream at `fs_hz`; zero
    /// state, as [`ChannelChain::new`](crate::ChannelChain::new) for each channel.
    ///
    /// # Errors
    ///
    /// [`BankError::ChannelCount`] unless `1 ≤ channels ≤ MAX_BANK_CHANNELS`, else
    /// [`BankError::Chain`] with the error [`ChannelChain::new`](crate::ChannelChain::new)
    /// gives.
    pub fn new(config: &ChainConfig, fs_hz: f64, channels: usize) -> Result<Self, BankError> {
        if channels == 0 || channels > MAX_BANK_CHANNELS {
            return Err(BankError::ChannelCount { channels });
        }
        let identity = Section::new(Coefficients {
            b0: T::one(),
            b1: T::zero(),
            b2: T::zero(),
            a1: T::zero(),
            a2: T::zero(),
        });
        let mut cascade = [identity; MAX_CASCADE];
        let mut cascade_len = 0;
        let mut append = |sos: &Sos| {
            for row in sos.sections() {
                cascade[cascade_len] = Section::new(section_coefficients(row));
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
        let mut envelope_filter = [identity; MAX_SECTIONS];
        for (section, row) in envelope_filter.iter_mut().zip(design.envelope.sections()) {
            *section = Section::new(section_coefficients(row));
        }
        let zero = PerChannel([T::zero(); MAX_BANK_CHANNELS]);
        let state = SectionState { s1: zero, s2: zero };
        Ok(Self {
            channels,
            kernel: Kernel::detect(),
            thresholds: design.faults,
            detectors: FaultLanes::new(),
            cascade,
            cascade_state: [state; MAX_CASCADE],
            cascade_len,
            envelope_filter,
            envelope_state: [state; MAX_SECTIONS],
            envelope_len: design.envelope.sections().len(),
            normalizer: design.normalizer,
            source: PerChannel(core::array::from_fn(|c| c.min(channels - 1))),
            newest: Newest {
                envelope: zero,
                excitation: zero,
                faults: PerChannel([FaultFlags::NONE; MAX_BANK_CHANNELS]),
            },
        })
    }

    /// The number of channels.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Runs one raw sample (volts) of every channel through every stage: `raw[c]` is channel
    /// c; a channel beyond `raw.len()` gets NaN (it is missing: a NON_FINITE fault), entries
    /// beyond the channel count are ignored. A row padded to [`MAX_BANK_CHANNELS`] (as an
    /// `EmgFrame` row is) is the fastest: every group is one load. Never fails, never
    /// allocates; read the results
    /// with [`envelopes`](Self::envelopes), [`excitations`](Self::excitations) and
    /// [`faults`](Self::faults).
    #[inline]
    pub fn process(&mut self, raw: &[T]) {
        match self.kernel {
            Kernel::Baseline => self.process_baseline(raw),
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            // SAFETY: `Kernel::detect` picks `Avx2` only when the CPU reports AVX2, the one
            // requirement of `process_avx2`.
            Kernel::Avx2 => unsafe { self.process_avx2(raw) },
        }
    }

    /// [`process`](Self::process) for the build's target. On x86-64 (SSE2): 8 `f32` or 4
    /// `f64` per group, two registers per operation, which measured faster than one or four.
    #[inline(always)]
    fn process_baseline(&mut self, raw: &[T]) {
        if core::mem::size_of::<T>() == 4 {
            self.process_groups::<8>(raw);
        } else {
            self.process_groups::<4>(raw);
        }
    }

    /// [`process`](Self::process) compiled for AVX2: groups of 8 lanes, one register of
    /// `f32` or two of `f64` per operation (16 `f32` lanes measured slower: the compiler no
    /// longer unrolls the lane loops).
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    #[target_feature(enable = "avx2")]
    fn process_avx2(&mut self, raw: &[T]) {
        self.process_groups::<8>(raw);
    }

    /// [`process`](Self::process) in groups of `L` adjacent channels.
    #[inline(always)]
    fn process_groups<const L: usize>(&mut self, raw: &[T]) {
        for g in 0..self.channels.div_ceil(L) {
            let mut x = group_input::<T, L>(raw, g, self.channels, &self.source);
            self.detectors.check::<L>(
                g,
                &self.thresholds,
                &mut x,
                self.newest.faults.group_mut::<L>(g),
            );
            for (section, state) in self.cascade[..self.cascade_len]
                .iter()
                .zip(&mut self.cascade_state)
            {
                section.run::<L>(state, g, &mut x);
            }
            for v in &mut x {
                *v = v.abs();
            }
            for (section, state) in self.envelope_filter[..self.envelope_len]
                .iter()
                .zip(&mut self.envelope_state)
            {
                section.run::<L>(state, g, &mut x);
            }
            *self.newest.envelope.group_mut::<L>(g) = x;
            if let Some(normalizer) = &self.normalizer {
                *self.newest.excitation.group_mut::<L>(g) = x.map(|e| normalizer.normalize(e));
            }
        }
    }

    /// Envelope of each channel at the newest sample, volts.
    #[inline]
    pub fn envelopes(&self) -> &[T] {
        &self.newest.envelope.0[..self.channels]
    }

    /// Excitation u = clip(envelope / MVC, 0, 1) of each channel at the newest sample; all 0
    /// when no MVC is configured.
    #[inline]
    pub fn excitations(&self) -> &[T] {
        &self.newest.excitation.0[..self.channels]
    }

    /// Fault flags of each channel at the newest sample.
    #[inline]
    pub fn faults(&self) -> &[FaultFlags] {
        &self.newest.faults.0[..self.channels]
    }
}

/// The input of group `g` (channels `g·L .. g·L + L`): `raw[source[c]]`, NaN for a channel
/// `raw` lacks.
#[inline(always)]
fn group_input<T: Sample, const L: usize>(
    raw: &[T],
    g: usize,
    channels: usize,
    source: &PerChannel<usize>,
) -> [T; L] {
    let first = g * L;
    if let Some(Ok(lanes)) = raw.get(first..first + L).map(<[T; L]>::try_from) {
        if first + L <= channels {
            return lanes;
        }
        // A partial group read from a padded row (as an `EmgFrame` row is): one load, then
        // the lanes past the count take the last channel, as `source` says.
        let last = raw[channels - 1];
        return core::array::from_fn(|l| if first + l < channels { lanes[l] } else { last });
    }
    let source = &source.0.as_chunks::<L>().0[g];
    if raw.len() >= channels {
        // Every source is a channel, so `raw` has it.
        return core::array::from_fn(|l| raw[source[l]]);
    }
    core::array::from_fn(|l| raw.get(source[l]).copied().unwrap_or_else(T::nan))
}

#[cfg(test)]
mod tests;
