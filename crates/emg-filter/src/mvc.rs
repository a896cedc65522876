//! MVC normalisation: envelope volts → excitation u in [0, 1].
//!
//! `u = clip(envelope / MVC, 0, 1)` (paper §2.1; the clipping is P2 of `paper-model.md`). The
//! MVC value is the envelope, in volts, of a maximal voluntary contraction: configured per
//! muscle (`[mvc]` in the config), or measured with [`peak_envelope`] from an MVC recording.

use core::fmt;

use crate::chain::ChannelChain;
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

/// The MVC value of a recording: the peak of the chain's envelope over all samples, in volts.
///
/// `chain` should be freshly built (zero state) from the same band-pass and envelope settings
/// as the live chain, so that both envelopes share one scale; its own MVC setting is ignored.
///
/// # Errors
///
/// [`MvcError::EmptyRecording`], [`MvcError::FaultInRecording`] (a NaN/Inf or saturated
/// sample), or [`MvcError::NoActivity`] if the envelope never exceeds 0.
pub fn peak_envelope<T: Sample>(
    mut chain: ChannelChain<T>,
    samples: &[T],
) -> Result<f64, MvcError> {
    if samples.is_empty() {
        return Err(MvcError::EmptyRecording);
    }
    let mut peak = T::zero();
    for (i, &x) in samples.iter().enumerate() {
        let stage = chain.process(x);
        if stage
            .faults
            .intersects(FaultFlags::NON_FINITE | FaultFlags::SATURATED)
        {
            return Err(MvcError::FaultInRecording {
                sample: i,
                flags: stage.faults,
            });
        }
        peak = peak.max(stage.envelope);
    }
    if peak > T::zero() {
        Ok(peak.to_f64())
    } else {
        Err(MvcError::NoActivity)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::ChainConfig;

    fn fresh_chain() -> ChannelChain<f64> {
        ChannelChain::new(&ChainConfig::default(), 1000.0).unwrap()
    }

    #[test]
    fn peak_envelope_of_a_steady_sine_is_its_rectified_mean() {
        // A 100 Hz sine ramping up over 1.5 s (as a real MVC does; a sudden onset would add the
        // envelope filter's 4 % step overshoot) to 1 mV, held 1.5 s. It sits mid band: |x|
        // averages 2A/π, and the 6 Hz envelope leaves < 1 % of the 200 Hz rectification
        // ripple; the 2 % bound covers that.
        let amplitude = 1e-3;
        let samples: Vec<f64> = (0..3000)
            .map(|n| {
                let ramp = (n as f64 / 1500.0).min(1.0);
                ramp * amplitude * (2.0 * core::f64::consts::PI * 100.0 * n as f64 / 1000.0).sin()
            })
            .collect();
        let peak = peak_envelope(fresh_chain(), &samples).unwrap();
        let expected = 2.0 * amplitude / core::f64::consts::PI;
        assert!(
            (peak / expected - 1.0).abs() < 0.02,
            "peak {peak}, expected {expected}"
        );
    }

    #[test]
    fn unusable_recordings_are_refused() {
        assert_eq!(
            peak_envelope(fresh_chain(), &[]),
            Err(MvcError::EmptyRecording)
        );
        assert_eq!(
            peak_envelope(fresh_chain(), &[0.0; 500]),
            Err(MvcError::NoActivity)
        );
        let mut samples = [1e-4; 50];
        samples[17] = f64::NAN;
        assert_eq!(
            peak_envelope(fresh_chain(), &samples),
            Err(MvcError::FaultInRecording {
                sample: 17,
                flags: FaultFlags::NON_FINITE
            })
        );
    }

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
