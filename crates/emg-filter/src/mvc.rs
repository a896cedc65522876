//! MVC normalisation: envelope volts → excitation u in [0, 1].
//!
//! `u = clip(envelope / MVC, 0, 1)` (paper §2.1; the clipping is P2 of `paper-model.md`). The
//! MVC value is the envelope, in volts, of a maximal voluntary contraction: configured per
//! muscle (`[mvc]` in the config), or measured from an MVC recording with
//! [`peak_envelope`](crate::peak_envelope).

use core::fmt;

use crate::faults::FaultFlags;
use crate::sample::Sample;

/// Why an MVC value could not be set or measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MvcError {
    /// The MVC value is not a positive finite number of volts.
    NotPositive {
        /// The value given, volts.
        mvc_v: f64,
    },
    /// The MVC recording has no samples.
    EmptyRecording,
    /// A sample of the MVC recording was non-finite or saturated, so its peak is not trustworthy.
    FaultInRecording {
        /// Index of the first faulty sample.
        sample: usize,
        /// The fault flags raised there.
        flags: FaultFlags,
    },
    /// The envelope never rose above zero (a silent or disconnected channel).
    NoActivity,
}

impl fmt::Display for MvcError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NotPositive { mvc_v } => {
                write!(f, "MVC value {mvc_v} V is not a positive finite number")
            }
            Self::EmptyRecording => write!(f, "the MVC recording has no samples"),
            Self::FaultInRecording { sample, flags } => write!(
                f,
                "the MVC recording is faulty from sample {sample} (fault flags {:#04x})",
                flags.bits()
            ),
            Self::NoActivity => write!(f, "the MVC recording shows no activity (peak envelope 0)"),
        }
    }
}

impl core::error::Error for MvcError {}

/// Divides an envelope by the MVC value and clips to [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MvcNormalizer<T: Sample> {
    inverse_mvc: T,
}

impl<T: Sample> MvcNormalizer<T> {
    /// A normaliser for an MVC envelope of `mvc_v` volts.
    ///
    /// # Errors
    ///
    /// [`MvcError::NotPositive`] unless `mvc_v` is positive and finite.
    pub fn new(mvc_v: f64) -> Result<Self, MvcError> {
        if mvc_v.is_finite() && mvc_v > 0.0 {
            Ok(Self {
                inverse_mvc: T::from_f64(1.0 / mvc_v),
            })
        } else {
            Err(MvcError::NotPositive { mvc_v })
        }
    }

    /// `u = clip(envelope / MVC, 0, 1)`; NaN gives 0.
    #[inline]
    pub fn normalize(&self, envelope: T) -> T {
        // Plain comparisons rather than `max`/`min` (same result, NaN → 0 included): they
        // compile to one SIMD compare each across the lanes of a `ChainBank`.
        let u = envelope * self.inverse_mvc;
        let at_most_one = if u < T::one() { u } else { T::one() };
        if u > T::zero() {
            at_most_one
        } else {
            T::zero()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalize_divides_and_clips() {
        let sut = MvcNormalizer::<f64>::new(0.5e-3).unwrap();
        assert_eq!(sut.normalize(0.25e-3), 0.5);
        assert_eq!(sut.normalize(1e-3), 1.0);
        assert_eq!(sut.normalize(-1e-6), 0.0);
        assert_eq!(sut.normalize(f64::NAN), 0.0);
        assert_eq!(sut.normalize(f64::INFINITY), 1.0);
        assert_eq!(
            MvcNormalizer::<f32>::new(0.0),
            Err(MvcError::NotPositive { mvc_v: 0.0 })
        );
    }
}
