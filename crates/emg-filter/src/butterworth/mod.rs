//! Digital Butterworth design as second-order sections, identical to
//! `scipy.signal.butter(N, Wn, btype, fs=fs, output='sos')` (scipy 1.17).
//!
//! The design follows scipy's path step by step, because matching its output to 1e-9 needs the
//! same section order, pole/zero pairing and gain placement, not just the same transfer function:
//!
//! 1. analog prototype (`buttap`): poles `p_m = −exp(iπm/(2N))`, `m = −N+1, −N+3, …, N−1`, gain 1;
//! 2. pre-warping with `fs = 2`: `ω = 4·tan(π·Wn/2)`, `Wn = f/(fs/2)`;
//! 3. frequency transform (`lp2lp_zpk`, `lp2hp_zpk`, `lp2bp_zpk`, `lp2bs_zpk`);
//! 4. bilinear transform `z = (4 + s)/(4 − s)` (`bilinear_zpk`);
//! 5. pairing into sections (`zpk2sos`, pairing `'nearest'`): the pole nearest the unit circle
//!    goes into the last section, each pole pair takes the nearest zeros, and the overall gain
//!    multiplies the numerator of the first section.
//!
//! [`butter`] does steps 1 to 4; step 5 and the [`Sos`] it fills are in `sections`, the
//! complex arithmetic of both, rounded as numpy rounds it, in `numpy_complex`.
//!
//! Everything runs on fixed-size arrays: designing never allocates, so a node may redesign
//! when a stream's sample rate changes.
//!
//! # Examples
//!
//! ```
//! use emg_filter::{butter, Band};
//! // The default sEMG band-pass: 4th order, 20–450 Hz, at 1 kHz (8 poles, 4 sections).
//! let sos = butter(4, Band::Bandpass { low_hz: 20.0, high_hz: 450.0 }, 1000.0).unwrap();
//! assert_eq!(sos.sections().len(), 4);
//! ```
//!
//! # Errors
//!
//! [`DesignError`] for an order outside 1..=8, a sample rate that is not a positive finite
//! number, a cut-off outside (0, fs/2), or band edges that are not increasing.

mod numpy_complex;
mod sections;

use core::f64::consts::PI;
use core::fmt;

use num_complex::Complex64;
use num_traits::{Float, Zero};

use crate::butterworth::numpy_complex::{div, sqrt};
use crate::butterworth::sections::{zpk_to_sos, RootList};

pub use sections::{Sos, MAX_SECTIONS};

/// Highest Butterworth order [`butter`] designs.
pub const MAX_ORDER: u8 = 8;

/// Filter type and cut-off frequencies (Hz), as `btype` and `Wn` of `scipy.signal.butter`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Band {
    /// Passes below `cutoff_hz`.
    Lowpass {
        /// −3 dB frequency, Hz.
        cutoff_hz: f64,
    },
    /// Passes above `cutoff_hz`.
    Highpass {
        /// −3 dB frequency, Hz.
        cutoff_hz: f64,
    },
    /// Passes between the edges; order N gives 2N poles (scipy semantics).
    Bandpass {
        /// Lower −3 dB edge, Hz.
        low_hz: f64,
        /// Upper −3 dB edge, Hz.
        high_hz: f64,
    },
    /// Stops between the edges; order N gives 2N poles (scipy semantics).
    Bandstop {
        /// Lower −3 dB edge, Hz.
        low_hz: f64,
        /// Upper −3 dB edge, Hz.
        high_hz: f64,
    },
}

/// Why a Butterworth design was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DesignError {
    /// The order is outside 1..=[`MAX_ORDER`].
    OrderOutOfRange {
        /// The order asked for.
        order: u8,
    },
    /// The sample rate is not a positive finite number.
    InvalidSampleRate {
        /// The rate given, Hz.
        fs_hz: f64,
    },
    /// A cut-off is not strictly between 0 and the Nyquist frequency.
    CutoffOutsideNyquist {
        /// The offending cut-off, Hz.
        cutoff_hz: f64,
        /// Nyquist frequency fs/2, Hz.
        nyquist_hz: f64,
    },
    /// The band edges of a band-pass or band-stop are not increasing.
    BandEdgesReversed {
        /// Lower edge given, Hz.
        low_hz: f64,
        /// Upper edge given, Hz.
        high_hz: f64,
    },
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::OrderOutOfRange { order } => {
                write!(f, "Butterworth order {order} is outside 1..={MAX_ORDER}")
            }
            Self::InvalidSampleRate { fs_hz } => {
                write!(f, "sample rate {fs_hz} Hz is not a positive finite number")
            }
            Self::CutoffOutsideNyquist {
                cutoff_hz,
                nyquist_hz,
            } => write!(
                f,
                "cut-off {cutoff_hz} Hz is outside (0, {nyquist_hz}) Hz (0 to Nyquist)"
            ),
            Self::BandEdgesReversed { low_hz, high_hz } => write!(
                f,
                "band edges {low_hz} Hz and {high_hz} Hz are not increasing"
            ),
        }
    }
}

impl core::error::Error for DesignError {}

/// Designs a digital Butterworth filter of `order` (1..=8) at sample rate `fs_hz`, returning
/// the same second-order sections as `scipy.signal.butter(order, Wn, btype, fs=fs_hz,
/// output='sos')`.
///
/// # Errors
///
/// See [`DesignError`]; the checks are scipy's (`0 < Wn < fs/2`, `Wn[0] < Wn[1]`).
pub fn butter(order: u8, band: Band, fs_hz: f64) -> Result<Sos, DesignError> {
    if order == 0 || order > MAX_ORDER {
        return Err(DesignError::OrderOutOfRange { order });
    }
    if !(fs_hz.is_finite() && fs_hz > 0.0) {
        return Err(DesignError::InvalidSampleRate { fs_hz });
    }
    let nyquist_hz = fs_hz / 2.0;
    let check = |cutoff_hz: f64| {
        if cutoff_hz > 0.0 && cutoff_hz < nyquist_hz {
            Ok(())
        } else {
            Err(DesignError::CutoffOutsideNyquist {
                cutoff_hz,
                nyquist_hz,
            })
        }
    };
    // scipy normalises Wn = f/(fs/2) and then pre-warps with fs = 2: ω = 2·2·tan(π·Wn/2).
    let warp = |cutoff_hz: f64| 4.0 * Float::tan(PI * (cutoff_hz / nyquist_hz) / 2.0);

    let n = usize::from(order);
    let mut poles = RootList::new();
    for i in 0..n {
        let m = (2 * i) as f64 - (n as f64 - 1.0);
        // numpy divides the complex `1j·π·m` by `2N` with Smith's algorithm: a reciprocal product.
        let angle = PI * m * (1.0 / (2.0 * n as f64));
        poles.push(-Complex64::new(0.0, angle).exp());
    }
    let mut zeros = RootList::new();
    let gain;
    match band {
        Band::Lowpass { cutoff_hz } => {
            check(cutoff_hz)?;
            let wo = warp(cutoff_hz);
            poles.map(|p| p * wo);
            gain = Float::powi(wo, order.into());
        }
        Band::Highpass { cutoff_hz } => {
            check(cutoff_hz)?;
            let wo = warp(cutoff_hz);
            gain = div(Complex64::new(1.0, 0.0), product_of_negated(&poles)).re;
            poles.map(|p| div(Complex64::new(wo, 0.0), p));
            zeros.push_repeated(Complex64::zero(), n);
        }
        Band::Bandpass { low_hz, high_hz } | Band::Bandstop { low_hz, high_hz } => {
            check(low_hz)?;
            if low_hz.partial_cmp(&high_hz) != Some(core::cmp::Ordering::Less) {
                return Err(DesignError::BandEdgesReversed { low_hz, high_hz });
            }
            check(high_hz)?;
            let (w_low, w_high) = (warp(low_hz), warp(high_hz));
            let bw = w_high - w_low;
            let wo = Float::sqrt(w_low * w_high);
            let lowpass_poles = poles;
            let half_bw = bw / 2.0;
            let stop = matches!(band, Band::Bandstop { .. });
            if stop {
                gain = div(Complex64::new(1.0, 0.0), product_of_negated(&lowpass_poles)).re;
            } else {
                gain = Float::powi(bw, order.into());
            }
            // lp2bp_zpk: p·bw/2 ± sqrt((p·bw/2)² − wo²); lp2bs_zpk: the same on (bw/2)/p.
            let shifted = |p: Complex64| {
                if stop {
                    div(Complex64::new(half_bw, 0.0), p)
                } else {
                    p * bw / 2.0
                }
            };
            poles = RootList::new();
            for &p in lowpass_poles.as_slice() {
                let q = shifted(p);
                poles.push(q + sqrt(q * q - wo * wo));
            }
            for &p in lowpass_poles.as_slice() {
                let q = shifted(p);
                poles.push(q - sqrt(q * q - wo * wo));
            }
            if stop {
                zeros.push_repeated(Complex64::new(0.0, wo), n);
                zeros.push_repeated(Complex64::new(0.0, -wo), n);
            } else {
                zeros.push_repeated(Complex64::zero(), n);
            }
        }
    }
    let (zeros, poles, gain) = bilinear(&zeros, &poles, gain);
    Ok(zpk_to_sos(zeros, poles, gain))
}

/// `Π(−p)` in list order, as scipy's `prod(-p)`.
fn product_of_negated(roots: &RootList) -> Complex64 {
    roots
        .as_slice()
        .iter()
        .fold(Complex64::new(1.0, 0.0), |acc, &r| acc * -r)
}

/// scipy's `bilinear_zpk(z, p, k, fs=2)`: `z = (4 + s)/(4 − s)`; zeros at infinity go to −1.
fn bilinear(zeros: &RootList, poles: &RootList, gain: f64) -> (RootList, RootList, f64) {
    const FS2: f64 = 4.0;
    let map = |s: Complex64| div(FS2 + s, FS2 - s);
    let mut z_out = RootList::new();
    let mut p_out = RootList::new();
    let mut num = Complex64::new(1.0, 0.0);
    let mut den = Complex64::new(1.0, 0.0);
    for &z in zeros.as_slice() {
        z_out.push(map(z));
        num *= FS2 - z;
    }
    for &p in poles.as_slice() {
        p_out.push(map(p));
        den *= FS2 - p;
    }
    z_out.push_repeated(Complex64::new(-1.0, 0.0), poles.len() - zeros.len());
    (z_out, p_out, gain * (num / den).re)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_rows_close(got: &Sos, want: &[[f64; 6]]) {
        assert_eq!(got.sections().len(), want.len());
        for (g, w) in got.sections().iter().zip(want) {
            for (x, y) in g.iter().zip(w) {
                assert!((x - y).abs() < 1e-12, "{g:?} vs {w:?}");
            }
        }
    }

    #[test]
    fn first_order_lowpass_matches_bilinear_closed_form() {
        // H(s) = ω/(s + ω) under z = (4 + s)/(4 − s): b = ω/(4 + ω)·[1, 1], a = [1, (ω − 4)/(4 + ω)].
        let sos = butter(1, Band::Lowpass { cutoff_hz: 100.0 }, 1000.0).unwrap();
        let w = 4.0 * (PI * 0.2 / 2.0).tan();
        let g = w / (4.0 + w);
        assert_rows_close(&sos, &[[g, g, 0.0, 1.0, (w - 4.0) / (4.0 + w), 0.0]]);
    }

    #[test]
    fn bad_designs_are_refused_with_the_value_at_fault() {
        let lp = |f| Band::Lowpass { cutoff_hz: f };
        assert_eq!(
            butter(0, lp(10.0), 1000.0),
            Err(DesignError::OrderOutOfRange { order: 0 })
        );
        assert_eq!(
            butter(9, lp(10.0), 1000.0),
            Err(DesignError::OrderOutOfRange { order: 9 })
        );
        assert_eq!(
            butter(2, lp(500.0), 1000.0),
            Err(DesignError::CutoffOutsideNyquist {
                cutoff_hz: 500.0,
                nyquist_hz: 500.0
            })
        );
        assert!(matches!(
            butter(2, lp(10.0), f64::NAN),
            Err(DesignError::InvalidSampleRate { .. })
        ));
        assert_eq!(
            butter(
                2,
                Band::Bandpass {
                    low_hz: 450.0,
                    high_hz: 20.0
                },
                1000.0
            ),
            Err(DesignError::BandEdgesReversed {
                low_hz: 450.0,
                high_hz: 20.0
            })
        );
        assert!(matches!(
            butter(2, lp(f64::NAN), 1000.0),
            Err(DesignError::CutoffOutsideNyquist { .. })
        ));
    }
}
