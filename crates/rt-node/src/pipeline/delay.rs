//! The electromechanical delay `[activation] delay_ms`: a transport delay of whole ticks on the
//! excitation u, before every activation model, starting from zeros (as the calibration fits it).

use emg_filter::activation::MAX_DELAY_TICKS;

/// A delay line of `delay_ticks` ticks, in a fixed ring.
#[derive(Debug, Clone, Copy)]
pub(super) struct ExcitationDelay {
    ring: [f64; MAX_DELAY_TICKS + 1],
    delay_ticks: usize,
    head: usize,
}

impl ExcitationDelay {
    /// `delay_ticks` is at most `MAX_DELAY_TICKS` (the configuration design checks it).
    pub(super) fn new(delay_ticks: usize) -> Self {
        Self {
            ring: [0.0; MAX_DELAY_TICKS + 1],
            delay_ticks: delay_ticks.min(MAX_DELAY_TICKS),
            head: 0,
        }
    }

    /// Pushes this tick's u and returns the one from `delay_ticks` ticks ago.
    pub(super) fn step(&mut self, u: f64) -> f64 {
        self.ring[self.head] = u;
        let len = self.ring.len();
        let out = self.ring[(self.head + len - self.delay_ticks) % len];
        self.head = (self.head + 1) % len;
        out
    }

    pub(super) fn reset(&mut self) {
        self.ring = [0.0; MAX_DELAY_TICKS + 1];
        self.head = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_delay_of_two_ticks_starts_from_zeros_and_shifts_by_two() {
        let mut d = ExcitationDelay::new(2);
        let out: Vec<f64> = [1.0, 2.0, 3.0, 4.0].iter().map(|&u| d.step(u)).collect();
        assert_eq!(out, [0.0, 0.0, 1.0, 2.0]);
        d.reset();
        assert_eq!(d.step(9.0), 0.0);
    }

    #[test]
    fn no_delay_passes_through() {
        let mut d = ExcitationDelay::new(0);
        assert_eq!(d.step(0.25), 0.25);
    }
}
