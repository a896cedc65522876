//! The tick grid: when each tick is due, whether it finished late, and which ticks to skip
//! after a long stall. Pure arithmetic on nanoseconds, so it is tested without any clock.

/// After a stall, up to this many overdue ticks still run, back to back and flagged OVERRUN,
/// so that `seq` stays the tick counter and a controller gets one sample per tick; a longer
/// stall (over 200 ms, close to the 256-sample queue of a torque subscriber) skips the overdue
/// ticks instead of bursting more stale output than a subscriber can hold.
pub const MAX_CATCH_UP_TICKS: u64 = 200;

/// Tick k is scheduled at `t0 + k·period`; its deadline is the next tick's scheduled time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TickSchedule {
    t0_ns: u64,
    period_ns: u64,
    tick: u64,
}

impl TickSchedule {
    /// A grid starting with tick 0 at `t0_ns`, one tick every `period_ns` (at least 1 ns).
    pub fn new(t0_ns: u64, period_ns: u64) -> Self {
        Self {
            t0_ns,
            period_ns: period_ns.max(1),
            tick: 0,
        }
    }

    /// Index of the current tick on the grid (counts skipped ticks too).
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// When the current tick is due, ns.
    pub fn scheduled_ns(&self) -> u64 {
        self.t0_ns + self.tick * self.period_ns
    }

    /// When the current tick must be finished: the next tick's scheduled time, ns.
    pub fn deadline_ns(&self) -> u64 {
        self.scheduled_ns() + self.period_ns
    }

    /// Whether the current tick is already due at `now_ns`, before any sleep: a catch-up tick
    /// after a stall, which runs at once and has no wake-up to measure.
    pub fn is_catch_up(&self, now_ns: u64) -> bool {
        now_ns >= self.scheduled_ns()
    }

    /// Whether the current tick, finishing at `now_ns`, missed its deadline (OVERRUN).
    pub fn is_overrun(&self, now_ns: u64) -> bool {
        now_ns > self.deadline_ns()
    }

    /// Moves to the next tick and returns how many ticks were skipped. Overdue ticks run at
    /// once (catching up) while at most [`MAX_CATCH_UP_TICKS`] are overdue; beyond that the
    /// grid jumps to the first tick still in the future and the ticks in between count as missed.
    pub fn advance(&mut self, now_ns: u64) -> u64 {
        self.tick += 1;
        if now_ns <= self.scheduled_ns() + MAX_CATCH_UP_TICKS * self.period_ns {
            return 0;
        }
        let first_future = (now_ns - self.t0_ns) / self.period_ns + 1;
        let missed = first_future - self.tick;
        self.tick = first_future;
        missed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn ticks_are_due_on_the_absolute_grid() {
        let mut sut = TickSchedule::new(5 * MS, MS);
        assert_eq!(sut.scheduled_ns(), 5 * MS);
        // however long tick 0 took (within its period), tick 1 is due at t0 + 1 ms
        assert_eq!(sut.advance(5 * MS + 900_000), 0);
        assert_eq!(sut.scheduled_ns(), 6 * MS);
        assert_eq!(sut.deadline_ns(), 7 * MS);
    }

    #[test]
    fn a_tick_already_due_before_sleeping_is_a_catch_up() {
        let sut = TickSchedule::new(5 * MS, MS);
        assert!(!sut.is_catch_up(5 * MS - 1), "still ahead: the loop sleeps");
        assert!(sut.is_catch_up(5 * MS));
    }

    #[test]
    fn finishing_after_the_next_ticks_start_is_an_overrun() {
        let sut = TickSchedule::new(0, MS);
        assert!(
            !sut.is_overrun(MS),
            "finishing exactly at the deadline is in time"
        );
        assert!(sut.is_overrun(MS + 1));
    }

    #[test]
    fn up_to_one_period_late_catches_up_without_skipping() {
        let mut sut = TickSchedule::new(0, MS);
        // tick 0 finished at 1.5 ms: tick 1 (due 1 ms, deadline 2 ms) still runs, late
        assert_eq!(sut.advance(MS + MS / 2), 0);
        assert_eq!(sut.tick(), 1);
    }

    #[test]
    fn a_short_stall_runs_every_overdue_tick() {
        let mut sut = TickSchedule::new(0, MS);
        // tick 0 stalled until 4.3 ms: ticks 1..=4 are overdue and run one after another
        for tick in 1..=4 {
            assert_eq!(sut.advance(4 * MS + 300_000), 0);
            assert_eq!(sut.tick(), tick);
        }
        assert_eq!(sut.advance(4 * MS + 400_000), 0);
        assert_eq!(
            sut.scheduled_ns(),
            5 * MS,
            "back on the grid, in the future"
        );
    }

    #[test]
    fn a_long_stall_skips_to_the_next_future_tick_and_counts_the_misses() {
        let mut sut = TickSchedule::new(0, MS);
        // tick 0 stalled until 250.3 ms: more than MAX_CATCH_UP_TICKS overdue, 251 is next
        let now = 250 * MS + 300_000;
        assert_eq!(sut.advance(now), 250);
        assert_eq!(sut.tick(), 251);
        assert!(sut.scheduled_ns() > now);
        // exactly MAX_CATCH_UP_TICKS overdue still catches up
        let mut edge = TickSchedule::new(0, MS);
        assert_eq!(edge.advance((1 + MAX_CATCH_UP_TICKS) * MS), 0);
    }
}
