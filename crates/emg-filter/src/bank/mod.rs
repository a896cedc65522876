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
//! Three parts, each using only those before it: `lanes`, the SIMD-agnostic lane types and
//! the biquad recurrence over a group of channels; `kernels`, a pass over the groups compiled
//! once per CPU feature set and the run-time choice between them (all of the crate's
//! `unsafe`); `chain_bank`, the public [`ChainBank`], which supplies that pass.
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

mod chain_bank;
mod kernels;
mod lanes;

pub use chain_bank::{BankError, BankRow, ChainBank, MAX_BANK_ROWS};
pub use lanes::{Row, MAX_BANK_CHANNELS};

#[cfg(test)]
mod tests;
