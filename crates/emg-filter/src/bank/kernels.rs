//! The CPU-dispatched kernels of [`ChainBank`](crate::ChainBank): one pass over the groups of
//! channels ([`GroupPass`]), compiled for the build's target and, with the `std` feature on
//! x86-64, for AVX2 and for AVX-512F, and the run-time choice between them ([`Kernel`]).
//!
//! Every `unsafe` of the crate is in this file, so that one short file is all there is to
//! audit. It is needed for one thing only: a function compiled with `#[target_feature]` may
//! use instructions the build's target lacks, so calling it is sound only on a CPU that has
//! those features. The invariant that makes each call sound: a [`Kernel`] other than
//! `Baseline` is only ever made where the CPU has reported every feature that kernel's
//! functions enable ([`Kernel::detect`], and the tests, which check the same features
//! first). Each `unsafe` block names the features its call needs.

use crate::bank::lanes::Row;
use crate::sample::Sample;

/// Fewest rows per call for which the AVX-512 kernel beats the AVX2 one in `f64`: its states
/// go to memory and back once per call, as 512-bit values, which costs more than the AVX2
/// kernel's per-row loads and stores of 256-bit halves over 1 to 3 rows (measured per
/// channel-sample, 6 channels: 5.2 / 3.5 / 2.9 / 2.6 ns for 1 / 2 / 3 / 4 rows, against
/// 3.8 / 3.1 / 2.9 / 2.8 ns).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
const AVX512_F64_MIN_ROWS: usize = 4;

/// What every kernel compiles: the rows of one call through every group of `L` adjacent
/// channels; with `IN_REGISTERS`, the states that fit stay in registers for the call.
pub(super) trait GroupPass<T: Sample> {
    /// Runs `rows` through every group of `L` channels.
    fn process_groups<const L: usize, const IN_REGISTERS: bool>(&mut self, rows: &[Row<T>]);
}

/// How [`ChainBank::process_rows`](crate::ChainBank::process_rows) runs, chosen once by
/// [`Kernel::detect`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Kernel {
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
    pub(super) fn detect() -> Self {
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

    /// Runs `pass` over `rows` (1 to [`MAX_BANK_ROWS`](crate::MAX_BANK_ROWS)) as this kernel
    /// compiles it. Deliberately not `#[inline]`: rustc compiles a function in the codegen
    /// unit of its module, and here, in one unit with the kernels it calls, the dispatch lets
    /// LLVM compile them exactly as when the bank was one module (checked on the disassembly).
    pub(super) fn run<T: Sample>(self, pass: &mut impl GroupPass<T>, rows: &[Row<T>]) {
        match self {
            Self::Baseline => baseline(pass, rows),
            // SAFETY: `Kernel::detect` picks `Avx2` only when the CPU reports AVX2, the one
            // requirement of `avx2`.
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            Self::Avx2 => unsafe { avx2(pass, rows) },
            // SAFETY: `Kernel::detect` picks `Avx512` only when the CPU reports AVX-512F,
            // AVX-512VL and AVX2, the requirements of both functions.
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            Self::Avx512 => unsafe {
                if core::mem::size_of::<T>() == 8 && rows.len() < AVX512_F64_MIN_ROWS {
                    avx2(pass, rows);
                } else {
                    avx512(pass, rows);
                }
            },
        }
    }
}

/// For the build's target. On x86-64 (SSE2): 8 `f32` or 4 `f64` per group, two registers
/// per operation, which measured faster than one or four; states in place (16 registers).
#[inline(always)]
fn baseline<T: Sample>(pass: &mut impl GroupPass<T>, rows: &[Row<T>]) {
    if core::mem::size_of::<T>() == 4 {
        pass.process_groups::<8, false>(rows);
    } else {
        pass.process_groups::<4, false>(rows);
    }
}

/// Compiled for AVX2: groups of 8 lanes, one register of `f32` or two of `f64` per
/// operation (16 `f32` lanes measured slower: the compiler no longer unrolls the lane
/// loops); states in place, as 16 registers cannot hold them with the coefficients.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx2")]
fn avx2<T: Sample>(pass: &mut impl GroupPass<T>, rows: &[Row<T>]) {
    pass.process_groups::<8, false>(rows);
}

/// Compiled for AVX-512F: groups of 8 lanes, for `f64` one register per operation, and
/// for `f32` with AVX-512VL the AVX2 layout with 32 registers instead of 16 (16 `f32`
/// lanes measured slower). The default chain's states stay in registers. `f64` is
/// compiled without VL: with it, the compiler splits the 8 lanes into two 256-bit halves
/// again, which measured 1.8 times slower.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx512f")]
fn avx512<T: Sample>(pass: &mut impl GroupPass<T>, rows: &[Row<T>]) {
    if core::mem::size_of::<T>() == 4 {
        // SAFETY: `Kernel::Avx512` implies AVX-512VL too (`Kernel::detect`).
        unsafe { avx512vl(pass, rows) }
    } else {
        pass.process_groups::<8, true>(rows);
    }
}

#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx512f,avx512vl")]
fn avx512vl<T: Sample>(pass: &mut impl GroupPass<T>, rows: &[Row<T>]) {
    pass.process_groups::<8, true>(rows);
}
