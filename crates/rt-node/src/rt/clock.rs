//! CLOCK_MONOTONIC in nanoseconds, and sleeping until an absolute time on it.
//!
//! Absolute deadlines keep the 1 kHz grid from drifting: tick k is due at t0 + k·period however
//! long earlier ticks took, which relative sleeps cannot promise.

/// Nanoseconds since an arbitrary fixed point (CLOCK_MONOTONIC), the clock of every `t_ns` field.
///
/// Real-time use: `clock_gettime(CLOCK_MONOTONIC)` is served by the vDSO on Linux, no syscall,
/// no lock, no allocation.
pub fn monotonic_now_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    debug_assert_eq!(rc, 0, "CLOCK_MONOTONIC must exist");
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns`; returns at once if it already has.
///
/// Real-time use: this is the loop's one intended blocking call, the wait for the next tick.
/// `clock_nanosleep(TIMER_ABSTIME)` neither allocates nor takes a lock; a signal interrupting
/// it (EINTR) just sleeps again towards the same absolute deadline.
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remainder pointer may be null with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                core::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

/// `start_ns` plus a span of `seconds`: the one conversion of seconds into a deadline. It
/// saturates at `u64::MAX` (585 years on) rather than wrapping into the past; NaN or a negative
/// span gives `start_ns`. The flags' ranges (`cli::flag_range`) keep real spans far from both.
pub fn deadline_ns(start_ns: u64, seconds: f64) -> u64 {
    // `as` saturates (NaN to 0), and so does the sum: no input overflows.
    start_ns.saturating_add((seconds * 1e9) as u64)
}

/// Longest sleep of [`sleep_until_ns_unless`] between two looks at its stop condition.
const STOP_LOOK_PERIOD_NS: u64 = 20_000_000;

/// Sleeps until `deadline_ns` as [`sleep_until_ns`] does, but looks at `stop` every 20 ms and
/// returns `false` as soon as it holds (`true` once the deadline is reached). A slow replay
/// waits up to a second for its next tick; a SIGTERM in that wait must end it at once, and a
/// signal's EINTR alone cannot promise that (it may land just before the sleep starts).
pub fn sleep_until_ns_unless(deadline_ns: u64, stop: impl Fn() -> bool) -> bool {
    loop {
        if stop() {
            return false;
        }
        let now = monotonic_now_ns();
        if now >= deadline_ns {
            return true;
        }
        sleep_until_ns(deadline_ns.min(now.saturating_add(STOP_LOOK_PERIOD_NS)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_deadline_never_wraps_into_the_past() {
        assert_eq!(deadline_ns(1_000, 1.5), 1_500_001_000);
        assert_eq!(deadline_ns(1_000, 1e300), u64::MAX);
        assert_eq!(deadline_ns(u64::MAX - 1, 1.0), u64::MAX);
        assert_eq!(deadline_ns(1_000, f64::NAN), 1_000);
        assert_eq!(deadline_ns(1_000, -1.0), 1_000);
    }

    #[test]
    fn a_stop_ends_the_sleep_before_its_deadline() {
        let start = monotonic_now_ns();
        let stop_at = start + 30_000_000;
        let reached =
            sleep_until_ns_unless(deadline_ns(start, 10.0), || monotonic_now_ns() >= stop_at);
        let slept = monotonic_now_ns() - start;
        assert!(!reached && slept < 1_000_000_000, "slept {slept} ns");
        assert!(sleep_until_ns_unless(start, || false));
    }

    #[test]
    fn sleeping_until_a_deadline_never_returns_before_it() {
        let deadline = monotonic_now_ns() + 2_000_000;
        sleep_until_ns(deadline);
        assert!(monotonic_now_ns() >= deadline);
    }

    #[test]
    fn a_past_deadline_returns_without_sleeping_forever() {
        let before = monotonic_now_ns();
        sleep_until_ns(before.saturating_sub(1_000_000_000));
        assert!(monotonic_now_ns() >= before);
    }
}
