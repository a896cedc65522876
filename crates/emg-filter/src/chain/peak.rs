//! The MVC value of a recording, measured with the chain itself: the peak of its envelope.
//! Beside the chain rather than in `mvc`, so that `mvc` (which the chain uses) never uses the
//! chain.

use crate::chain::ChannelChain;
use crate::faults::FaultFlags;
use crate::mvc::MvcError;
use crate::sample::Sample;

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
}
