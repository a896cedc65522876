//! The chain of every channel of a stream at once: the stages of [`ChainConfig`] for up to
//! [`MAX_BANK_CHANNELS`] channels, laid out structure-of-arrays across channels so that the
//! compiler runs a group of adjacent channels with each SIMD instruction. The code is plain
//! Rust over fixed-size lane arrays, compiled for the build's target (SSE2, the x86-64
//! baseline) and, with the `std` feature on x86-64, for AVX2 and for AVX-512F, which
//! [`ChainBank::new`] picks when the CPU reports them. Binaries need no target flag and run on
//! any x86-64.
//!
//! [`ChainBank::process_rows`] takes the samples of a whole frame at once. With AVX-512 (32
//! vector registers), the default chain (a band-pass of 4 sections and an envelope of 1, the
//! chain `interfaces.md` names) keeps each group's filter states in registers from one sample
//! to the next and writes them back once per call: its section counts are constants of the
//! compiled code, which is what lets them stay there. Elsewhere, and for any other chain, each
//! section loads and stores its states per sample.
//!
//! Bit for bit the chain of [`ChannelChain`], channel by channel: every section runs the very
//! recurrence of biquad's `DirectForm2Transposed::run`, operation for operation, on
//! coefficients rounded by the same function (no kernel enables FMA, so all round alike), and the fault check runs [`FaultDetector::check`](crate::FaultDetector::check)
//! itself whenever a sample could raise or hold a flag. The tests of this module check every
//! envelope, excitation and flag of every kernel the CPU has against independent
//! [`ChannelChain`]s. [`ChannelChain`] stays the single-channel API and the reference.
//!
//! # Examples
//!
//! ```
//! use emg_filter::{ChainBank, ChainConfig, FaultFlags, MAX_BANK_CHANNELS};
//! let config = ChainConfig { mvc_v: Some(0.9e-3), ..ChainConfig::default() };
//! let mut bank = ChainBank::<f32>::new(&config, 2000.0, 6).unwrap();
//! // One sample of every channel; channel 5 is missing, so it is a NaN fault.
//! bank.process(&[1e-4, 2e-4, -1e-4, 0.5e-4, 3e-4]);
//! assert!(bank.faults()[0].is_empty() && (0.0..=1.0).contains(&bank.excitations()[0]));
//! assert_eq!(bank.faults()[5], FaultFlags::NON_FINITE);
//! assert_eq!(bank.envelopes().len(), 6);
//!
//! // A frame of 4 samples, as rows padded to 16 channels; every row's outputs are kept, and
//! // the newest row's are those `envelopes` gives.
//! let rows: Vec<[f32; MAX_BANK_CHANNELS]> =
//!     (0..4).map(|n| [1e-4 * (n as f32 - 1.5); MAX_BANK_CHANNELS]).collect();
//! bank.process_rows(&rows);
//! assert_eq!(bank.rows().len(), 4);
//! assert_eq!(bank.rows().last().unwrap().envelopes, bank.envelopes());
//! ```
//!
//! [`ChannelChain`]: crate::ChannelChain
//! [`ChainConfig`]: crate::ChainConfig

use core::fmt;

use biquad::Coefficients;

use crate::butterworth::{Sos, MAX_SECTIONS};
use crate::chain::{ChainConfig, ChainDesign, ChainError, MAX_NOTCH_HARMONICS};
use crate::faults::detector_lanes::FaultLanes;
use crate::faults::{FaultFlags, FaultThresholds};
use crate::mvc::MvcNormalizer;
use crate::sample::Sample;
use crate::sos_filter::section_coefficients;

/// Most channels one bank runs (the 16 channels of an `EmgFrame`).
pub const MAX_BANK_CHANNELS: usize = 16;

/// Most rows one call of [`ChainBank::process_rows`] keeps the outputs of (the 32 samples of
/// an `EmgFrame`).
pub const MAX_BANK_ROWS: usize = 32;

/// One sample of every channel, padded to [`MAX_BANK_CHANNELS`] (as an `EmgFrame` row is).
pub type Row<T> = [T; MAX_BANK_CHANNELS];

/// Widest group of channels computed together.
const MAX_LANES: usize = 8;

/// Fewest rows per call for which the AVX-512 kernel beats the AVX2 one in `f64`: its states
/// go to memory and back once per call, as 512-bit values, which costs more than the AVX2
/// kernel's per-row loads and stores of 256-bit halves over 1 to 3 rows (measured per
/// channel-sample, 6 channels: 5.2 / 3.5 / 2.9 / 2.6 ns for 1 / 2 / 3 / 4 rows, against
/// 3.8 / 3.1 / 2.9 / 2.8 ns).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
const AVX512_F64_MIN_ROWS: usize = 4;

/// Sections of the default chain (`interfaces.md`): `butter(4, [20, 450], 'bandpass')` before
/// rectification, `butter(2, 6, 'lowpass')` after it. Compiled as constants, so that their
/// states stay in registers.
const DEFAULT_CASCADE: usize = 4;
const DEFAULT_ENVELOPE: usize = 1;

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
    fn group<const L: usize>(&self, g: usize) -> &[T; L] {
        &self.0.as_chunks::<L>().0[g]
    }

    /// The same, to write.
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

/// One second-order section, its coefficients repeated across lanes.
#[derive(Clone, Copy, Debug)]
struct Section<T> {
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
        let splat = |v| Splat([v; MAX_LANES]);
        Self {
            b0: splat(c.b0),
            b1: splat(c.b1),
            b2: splat(c.b2),
            a1: splat(c.a1),
            a2: splat(c.a2),
        }
    }

    /// Direct form II transposed exactly as biquad 0.5 `DirectForm2Transposed::run` computes
    /// it: `out = s1 + b0·x; s1 = s2 + b1·x − a1·out; s2 = b2·x − a2·out`, the same operations
    /// in the same order (so the same rounding), in the `L` lanes of a group. The form for any
    /// section; where the chain's form is a constant of the code ([`InRegisters`]), sections
    /// with b0 = b2 = 1 take [`run_unit_outer`](Self::run_unit_outer) instead (choosing per
    /// section at run time measured slower than always taking all five products).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // one index over seven lane arrays reads best
    fn run<const L: usize>(&self, s1: &mut [T; L], s2: &mut [T; L], x: &mut [T; L]) {
        let (b0, b1, b2) = (
            self.b0.lanes::<L>(),
            self.b1.lanes::<L>(),
            self.b2.lanes::<L>(),
        );
        let (a1, a2) = (self.a1.lanes::<L>(), self.a2.lanes::<L>());
        for l in 0..L {
            let input = x[l];
            let out = s1[l] + b0[l] * input;
            s1[l] = s2[l] + b1[l] * input - a1[l] * out;
            s2[l] = b2[l] * input - a2[l] * out;
            x[l] = out;
        }
    }

    /// Whether b0 = b2 = 1, as in the band-pass sections after the first (their numerator
    /// is 1 ± 2z⁻¹ + z⁻²).
    fn has_unit_outer_taps(&self) -> bool {
        self.b0.0[0] == T::one() && self.b2.0[0] == T::one()
    }

    /// [`run`](Self::run) for a section with b0 = b2 = 1: the products by 1 are exact, so
    /// leaving them out rounds alike and saves two products and two coefficients.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // as in `run`
    fn run_unit_outer<const L: usize>(&self, s1: &mut [T; L], s2: &mut [T; L], x: &mut [T; L]) {
        let b1 = self.b1.lanes::<L>();
        let (a1, a2) = (self.a1.lanes::<L>(), self.a2.lanes::<L>());
        for l in 0..L {
            let input = x[l];
            let out = s1[l] + input;
            s1[l] = s2[l] + b1[l] * input - a1[l] * out;
            s2[l] = input - a2[l] * out;
            x[l] = out;
        }
    }
}

/// The states of a group's run of sections (band-pass and notch, or envelope) while a call
/// runs rows through it.
trait GroupSections<T: Sample, const L: usize> {
    /// Runs `x` through `sections`, in order, one state each.
    fn run(&mut self, sections: &[Section<T>], x: &mut [T; L]);
}

/// The states where they are kept between calls: a load and a store per section and row.
struct InPlace<'a, T> {
    states: &'a mut [SectionState<T>],
    group: usize,
}

impl<T: Sample, const L: usize> GroupSections<T, L> for InPlace<'_, T> {
    #[inline(always)]
    fn run(&mut self, sections: &[Section<T>], x: &mut [T; L]) {
        for (section, state) in sections.iter().zip(self.states.iter_mut()) {
            let (s1, s2) = (&mut state.s1, &mut state.s2);
            section.run::<L>(
                s1.group_mut::<L>(self.group),
                s2.group_mut::<L>(self.group),
                x,
            );
        }
    }
}

/// The states of exactly `N` sections copied out for the length of a call, so that the
/// compiler can keep them in registers from row to row (where it has registers enough). For
/// the default chain's form: every section after the first has unit outer taps (the
/// band-pass's; the envelope low-pass is one section), which leaves registers enough for
/// most coefficients too.
struct InRegisters<T, const L: usize, const N: usize> {
    s1: [[T; L]; N],
    s2: [[T; L]; N],
}

impl<T: Sample, const L: usize, const N: usize> InRegisters<T, L, N> {
    /// `states` holds the `N` sections.
    #[inline(always)]
    fn load(states: &[SectionState<T>], group: usize) -> Self {
        Self {
            s1: core::array::from_fn(|k| *states[k].s1.group::<L>(group)),
            s2: core::array::from_fn(|k| *states[k].s2.group::<L>(group)),
        }
    }

    #[inline(always)]
    fn store(&self, states: &mut [SectionState<T>], group: usize) {
        for (k, state) in states.iter_mut().enumerate() {
            *state.s1.group_mut::<L>(group) = self.s1[k];
            *state.s2.group_mut::<L>(group) = self.s2[k];
        }
    }
}

impl<T: Sample, const L: usize, const N: usize> GroupSections<T, L> for InRegisters<T, L, N> {
    /// `sections` are the `N` sections.
    #[inline(always)]
    fn run(&mut self, sections: &[Section<T>], x: &mut [T; L]) {
        // `N` as the trip count, so that the loop unrolls and the states stay in registers.
        let sections = &sections[..N];
        let states = self.s1.iter_mut().zip(&mut self.s2);
        for (k, (section, (s1, s2))) in sections.iter().zip(states).enumerate() {
            if k == 0 {
                section.run::<L>(s1, s2, x);
            } else {
                section.run_unit_outer::<L>(s1, s2, x);
            }
        }
    }
}

/// How [`ChainBank::process_rows`] runs, chosen once by [`Kernel::detect`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kernel {
    /// Compiled for the build's target (SSE2 on x86-64).
    Baseline,
    /// Compiled for AVX2, used only where the CPU reports it.
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    Avx2,
    /// Compiled for AVX-512F with VL, used only where the CPU reports both (and AVX2, which
    /// it uses for short `f64` calls).
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    Avx512,
}

impl Kernel {
    /// The widest kernel this CPU runs.
    fn detect() -> Self {
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        {
            let avx2 = std::is_x86_feature_detected!("avx2");
            if avx2
                && std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512vl")
            {
                return Self::Avx512;
            }
            if avx2 {
                return Self::Avx2;
            }
        }
        Self::Baseline
    }
}

/// The outputs of one row.
#[derive(Clone, Copy, Debug)]
struct RowOutputs<T> {
    envelope: PerChannel<T>,
    excitation: PerChannel<T>,
    faults: PerChannel<FaultFlags>,
}

/// The outputs of one row (one sample of every channel), channel by channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BankRow<'a, T> {
    /// Envelope, volts.
    pub envelopes: &'a [T],
    /// Excitation u = clip(envelope / MVC, 0, 1); all 0 when no MVC is configured.
    pub excitations: &'a [T],
    /// Fault flags.
    pub faults: &'a [FaultFlags],
}

/// What every channel's chain computes, fixed at construction.
#[derive(Clone, Copy, Debug)]
struct Stages<T: Sample> {
    thresholds: FaultThresholds<T>,
    cascade: [Section<T>; MAX_CASCADE],
    cascade_len: usize,
    envelope: [Section<T>; MAX_SECTIONS],
    envelope_len: usize,
    normalizer: Option<MvcNormalizer<T>>,
    /// The form of the default chain, whose states [`InRegisters`] can hold: its section
    /// counts, and unit outer taps in every band-pass section after the first.
    default_form: bool,
}

impl<T: Sample> Stages<T> {
    fn new(
        thresholds: FaultThresholds<T>,
        cascade: ([Section<T>; MAX_CASCADE], usize),
        envelope: ([Section<T>; MAX_SECTIONS], usize),
        normalizer: Option<MvcNormalizer<T>>,
    ) -> Self {
        let default_form = (cascade.1, envelope.1) == (DEFAULT_CASCADE, DEFAULT_ENVELOPE)
            && cascade.0[1..DEFAULT_CASCADE]
                .iter()
                .all(Section::has_unit_outer_taps);
        Self {
            thresholds,
            cascade: cascade.0,
            cascade_len: cascade.1,
            envelope: envelope.0,
            envelope_len: envelope.1,
            normalizer,
            default_form,
        }
    }

    /// The sections before rectification: the band-pass, then every mains band-stop.
    fn cascade(&self) -> &[Section<T>] {
        &self.cascade[..self.cascade_len]
    }

    /// The envelope low-pass.
    fn envelope(&self) -> &[Section<T>] {
        &self.envelope[..self.envelope_len]
    }
}

/// The chains of `channels` channels at one sample rate, all with the same [`ChainConfig`].
/// Build a new one when the rate changes.
#[derive(Clone, Copy, Debug)]
pub struct ChainBank<T: Sample> {
    channels: usize,
    kernel: Kernel,
    stages: Stages<T>,
    detectors: FaultLanes<T, MAX_BANK_CHANNELS>,
    cascade_state: [SectionState<T>; MAX_CASCADE],
    envelope_state: [SectionState<T>; MAX_SECTIONS],
    /// The outputs of each row of the newest call, oldest first; `kept` of them are in use.
    outputs: [RowOutputs<T>; MAX_BANK_ROWS],
    kept: usize,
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
        let mut envelope = [identity; MAX_SECTIONS];
        for (section, row) in envelope.iter_mut().zip(design.envelope.sections()) {
            *section = Section::new(section_coefficients(row));
        }
        let zero = PerChannel([T::zero(); MAX_BANK_CHANNELS]);
        let state = SectionState { s1: zero, s2: zero };
        Ok(Self {
            channels,
            kernel: Kernel::detect(),
            stages: Stages::new(
                design.faults,
                (cascade, cascade_len),
                (envelope, design.envelope.sections().len()),
                design.normalizer,
            ),
            detectors: FaultLanes::new(),
            cascade_state: [state; MAX_CASCADE],
            envelope_state: [state; MAX_SECTIONS],
            outputs: [RowOutputs {
                envelope: zero,
                excitation: zero,
                faults: PerChannel([FaultFlags::NONE; MAX_BANK_CHANNELS]),
            }; MAX_BANK_ROWS],
            kept: 0,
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
    /// [`faults`](Self::faults). [`process_rows`](Self::process_rows) is faster for several
    /// samples.
    #[inline]
    pub fn process(&mut self, raw: &[T]) {
        let mut row = [T::nan(); MAX_BANK_CHANNELS];
        let given = raw.len().min(self.channels);
        row[..given].copy_from_slice(&raw[..given]);
        self.process_rows(core::slice::from_ref(&row));
    }

    /// Runs consecutive samples, one [`Row`] each (`row[c]` is channel c, entries beyond the
    /// channel count are ignored), through every stage, as many calls of
    /// [`process`](Self::process) would, bit for bit. Never fails, never allocates. Afterwards
    /// [`rows`](Self::rows) gives the outputs of each of the newest [`MAX_BANK_ROWS`] rows,
    /// and [`envelopes`](Self::envelopes), [`excitations`](Self::excitations) and
    /// [`faults`](Self::faults) those of the newest row. An empty slice changes nothing.
    #[inline]
    pub fn process_rows(&mut self, rows: &[Row<T>]) {
        // Chunks end at the newest row, so the last chunk is whole when there are more.
        let (head, whole) = rows.split_at(rows.len() % MAX_BANK_ROWS);
        if !head.is_empty() {
            self.process_chunk(head);
        }
        for chunk in whole.chunks_exact(MAX_BANK_ROWS) {
            self.process_chunk(chunk);
        }
    }

    /// [`process_rows`](Self::process_rows) for 1 to [`MAX_BANK_ROWS`] rows.
    fn process_chunk(&mut self, rows: &[Row<T>]) {
        match self.kernel {
            Kernel::Baseline => self.process_chunk_baseline(rows),
            // SAFETY: `Kernel::detect` picks `Avx2` only when the CPU reports AVX2, the one
            // requirement of `process_chunk_avx2`.
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            Kernel::Avx2 => unsafe { self.process_chunk_avx2(rows) },
            // SAFETY: `Kernel::detect` picks `Avx512` only when the CPU reports AVX-512F,
            // AVX-512VL and AVX2, the requirements of both functions.
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            Kernel::Avx512 => unsafe {
                if core::mem::size_of::<T>() == 8 && rows.len() < AVX512_F64_MIN_ROWS {
                    self.process_chunk_avx2(rows);
                } else {
                    self.process_chunk_avx512(rows);
                }
            },
        }
        self.kept = rows.len();
    }

    /// For the build's target. On x86-64 (SSE2): 8 `f32` or 4 `f64` per group, two registers
    /// per operation, which measured faster than one or four; states in place (16 registers).
    #[inline(always)]
    fn process_chunk_baseline(&mut self, rows: &[Row<T>]) {
        if core::mem::size_of::<T>() == 4 {
            self.process_groups::<8, false>(rows);
        } else {
            self.process_groups::<4, false>(rows);
        }
    }

    /// Compiled for AVX2: groups of 8 lanes, one register of `f32` or two of `f64` per
    /// operation (16 `f32` lanes measured slower: the compiler no longer unrolls the lane
    /// loops); states in place, as 16 registers cannot hold them with the coefficients.
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    #[target_feature(enable = "avx2")]
    fn process_chunk_avx2(&mut self, rows: &[Row<T>]) {
        self.process_groups::<8, false>(rows);
    }

    /// Compiled for AVX-512F: groups of 8 lanes, for `f64` one register per operation, and
    /// for `f32` with AVX-512VL the AVX2 layout with 32 registers instead of 16 (16 `f32`
    /// lanes measured slower). The default chain's states stay in registers. `f64` is
    /// compiled without VL: with it, the compiler splits the 8 lanes into two 256-bit halves
    /// again, which measured 1.8 times slower.
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    #[target_feature(enable = "avx512f")]
    fn process_chunk_avx512(&mut self, rows: &[Row<T>]) {
        if core::mem::size_of::<T>() == 4 {
            // SAFETY: `Kernel::Avx512` implies AVX-512VL too (`Kernel::detect`).
            unsafe { self.process_chunk_avx512vl(rows) }
        } else {
            self.process_groups::<8, true>(rows);
        }
    }

    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    #[target_feature(enable = "avx512f,avx512vl")]
    fn process_chunk_avx512vl(&mut self, rows: &[Row<T>]) {
        self.process_groups::<8, true>(rows);
    }

    /// Every group of `L` adjacent channels through `rows`; with `IN_REGISTERS`, the default
    /// chain's states are copied out for the call.
    #[inline(always)]
    fn process_groups<const L: usize, const IN_REGISTERS: bool>(&mut self, rows: &[Row<T>]) {
        let Self {
            channels,
            stages,
            detectors,
            cascade_state,
            envelope_state,
            outputs,
            ..
        } = self;
        for group in 0..channels.div_ceil(L) {
            let input = GroupInput::<L>::new(group, *channels);
            if IN_REGISTERS && stages.default_form {
                let cascade_state = &mut cascade_state[..DEFAULT_CASCADE];
                let envelope_state = &mut envelope_state[..DEFAULT_ENVELOPE];
                let mut cascade = InRegisters::<T, L, DEFAULT_CASCADE>::load(cascade_state, group);
                let mut envelope =
                    InRegisters::<T, L, DEFAULT_ENVELOPE>::load(envelope_state, group);
                run_group(
                    stages,
                    detectors,
                    outputs,
                    rows,
                    &input,
                    &mut cascade,
                    &mut envelope,
                );
                cascade.store(cascade_state, group);
                envelope.store(envelope_state, group);
            } else {
                let mut cascade = InPlace {
                    states: &mut cascade_state[..stages.cascade_len],
                    group,
                };
                let mut envelope = InPlace {
                    states: &mut envelope_state[..stages.envelope_len],
                    group,
                };
                run_group(
                    stages,
                    detectors,
                    outputs,
                    rows,
                    &input,
                    &mut cascade,
                    &mut envelope,
                );
            }
        }
    }

    /// The outputs of each row of the newest call (its newest [`MAX_BANK_ROWS`]), oldest
    /// first.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = BankRow<'_, T>> {
        self.outputs[..self.kept].iter().map(|o| self.view(o))
    }

    /// Row `index` of [`rows`](Self::rows), if there is one.
    pub fn row(&self, index: usize) -> Option<BankRow<'_, T>> {
        self.outputs[..self.kept].get(index).map(|o| self.view(o))
    }

    fn view<'a>(&self, outputs: &'a RowOutputs<T>) -> BankRow<'a, T> {
        BankRow {
            envelopes: &outputs.envelope.0[..self.channels],
            excitations: &outputs.excitation.0[..self.channels],
            faults: &outputs.faults.0[..self.channels],
        }
    }

    /// The outputs of the newest row (all zero before the first).
    fn newest(&self) -> BankRow<'_, T> {
        self.view(&self.outputs[self.kept.saturating_sub(1)])
    }

    /// Envelope of each channel at the newest sample, volts.
    #[inline]
    pub fn envelopes(&self) -> &[T] {
        self.newest().envelopes
    }

    /// Excitation u = clip(envelope / MVC, 0, 1) of each channel at the newest sample; all 0
    /// when no MVC is configured.
    #[inline]
    pub fn excitations(&self) -> &[T] {
        self.newest().excitations
    }

    /// Fault flags of each channel at the newest sample.
    #[inline]
    pub fn faults(&self) -> &[FaultFlags] {
        self.newest().faults
    }
}

/// One group's pass over the rows of a call: every stage, row by row, for the group `input`
/// reads, into one of `outputs` per row. A function of separate references rather than a
/// method, so that the compiler knows that writing the outputs leaves the coefficients as
/// they are and keeps those in registers too.
#[inline(always)]
fn run_group<T: Sample, const L: usize>(
    stages: &Stages<T>,
    detectors: &mut FaultLanes<T, MAX_BANK_CHANNELS>,
    outputs: &mut [RowOutputs<T>],
    rows: &[Row<T>],
    input: &GroupInput<L>,
    cascade: &mut impl GroupSections<T, L>,
    envelope: &mut impl GroupSections<T, L>,
) {
    let g = input.group;
    for (row, outputs) in rows.iter().zip(outputs) {
        let mut x = input.read(row);
        let faults = outputs.faults.group_mut::<L>(g);
        detectors.check::<L>(g, &stages.thresholds, &mut x, faults);
        cascade.run(stages.cascade(), &mut x);
        for v in &mut x {
            *v = v.abs();
        }
        envelope.run(stages.envelope(), &mut x);
        *outputs.envelope.group_mut::<L>(g) = x;
        if let Some(normalizer) = &stages.normalizer {
            *outputs.excitation.group_mut::<L>(g) = x.map(|e| normalizer.normalize(e));
        }
    }
}

/// Where group `g` (channels `g·L .. g·L + L`) reads its lanes in a padded row: one load,
/// then the lanes past the channel count (only the last group has such lanes) take the last
/// channel, so that they are exactly as quiet as a real channel and never keep the fault
/// check off its fast path.
struct GroupInput<const L: usize> {
    group: usize,
    last_channel: usize,
    /// Per lane: a channel of the bank.
    own: [bool; L],
}

impl<const L: usize> GroupInput<L> {
    #[inline(always)]
    fn new(group: usize, channels: usize) -> Self {
        Self {
            group,
            last_channel: channels - 1,
            own: core::array::from_fn(|l| group * L + l < channels),
        }
    }

    #[inline(always)]
    fn read<T: Sample>(&self, row: &Row<T>) -> [T; L] {
        let lanes = row.as_chunks::<L>().0[self.group];
        let last = row[self.last_channel];
        core::array::from_fn(|l| if self.own[l] { lanes[l] } else { last })
    }
}

#[cfg(test)]
mod tests;
