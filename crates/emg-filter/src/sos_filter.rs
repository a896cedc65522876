//! Running a designed cascade of second-order sections, one sample at a time.

use biquad::{Biquad, Coefficients, DirectForm2Transposed};

use crate::butterworth::{Sos, MAX_SECTIONS};
use crate::sample::Sample;

/// A causal cascade of up to [`MAX_SECTIONS`] biquads in direct form II transposed (the form
/// biquad recommends for fixed coefficients), starting from a zero state.
///
/// `y = H(z)·x` with `H(z) = Π_i (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²)` over the
/// sections of the [`Sos`] it was built from, in order; equal to `scipy.signal.sosfilt` with
/// zero initial conditions.
#[derive(Clone, Copy, Debug)]
pub struct SosFilter<T: Sample> {
    sections: [DirectForm2Transposed<T>; MAX_SECTIONS],
    len: usize,
}

impl<T: Sample> SosFilter<T> {
    /// A filter running `sos`, with coefficients rounded to `T` and a zero state.
    pub fn new(sos: &Sos) -> Self {
        let mut sections = [DirectForm2Transposed::new(identity()); MAX_SECTIONS];
        for (df2t, row) in sections.iter_mut().zip(sos.sections()) {
            *df2t = DirectForm2Transposed::new(section_coefficients(row));
        }
        Self {
            sections,
            len: sos.sections().len(),
        }
    }

    /// A filter without sections: the output equals the input (a placeholder for unused slots).
    pub fn passthrough() -> Self {
        Self {
            sections: [DirectForm2Transposed::new(identity()); MAX_SECTIONS],
            len: 0,
        }
    }

    /// Passes one sample through every section; never allocates.
    #[inline]
    pub fn process(&mut self, x: T) -> T {
        self.sections[..self.len]
            .iter_mut()
            .fold(x, |acc, section| section.run(acc))
    }

    /// Zeroes the state of every section.
    pub fn reset(&mut self) {
        for section in &mut self.sections[..self.len] {
            section.reset_state();
        }
    }
}

/// The coefficients of one `[b0, b1, b2, a0, a1, a2]` row, rounded to `T`: the one rounding
/// both [`SosFilter`] and [`ChainBank`](crate::ChainBank) use.
pub(crate) fn section_coefficients<T: Sample>(row: &[f64; 6]) -> Coefficients<T> {
    // scipy normalises every row to a0 = 1; divide anyway so any Sos is honoured.
    let a0 = row[3];
    Coefficients {
        b0: T::from_f64(row[0] / a0),
        b1: T::from_f64(row[1] / a0),
        b2: T::from_f64(row[2] / a0),
        a1: T::from_f64(row[4] / a0),
        a2: T::from_f64(row[5] / a0),
    }
}

fn identity<T: Sample>() -> Coefficients<T> {
    Coefficients {
        b0: T::one(),
        b1: T::zero(),
        b2: T::zero(),
        a1: T::zero(),
        a2: T::zero(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::butterworth::{butter, Band};

    #[test]
    fn lowpass_passes_dc_with_unit_gain() {
        // A Butterworth low-pass has |H(1)| = 1: a constant input settles to itself.
        let sos = butter(2, Band::Lowpass { cutoff_hz: 6.0 }, 1000.0).unwrap();
        let mut filter = SosFilter::<f64>::new(&sos);
        let mut y = 0.0;
        for _ in 0..5000 {
            y = filter.process(1.0);
        }
        assert!((y - 1.0).abs() < 1e-9, "settled at {y}");
        filter.reset();
        assert_eq!(filter.process(0.0), 0.0);
    }
}
