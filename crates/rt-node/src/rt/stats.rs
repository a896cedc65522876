//! Statistics of the real-time loop, written by the 1 kHz thread and read by any other thread
//! without a lock: plain atomic counters and a fixed-bucket histogram of atomics. The writer
//! never waits and never allocates; a reader may see a snapshot that is a few ticks stale or
//! mixes two adjacent ticks, which is fine for monitoring.

use core::sync::atomic::{AtomicU64, Ordering};

/// Width of one histogram bucket, ns (1 µs).
pub const BUCKET_WIDTH_NS: u64 = 1_000;
/// Number of buckets; the last one collects everything from 2.047 ms up.
pub const BUCKETS: usize = 2048;

/// Counts of durations in 1 µs buckets from 0 to 2.047 ms, plus an overflow bucket, and the
/// exact maximum.
pub struct NanosHistogram {
    buckets: [AtomicU64; BUCKETS],
    max_ns: AtomicU64,
}

impl NanosHistogram {
    /// An empty histogram.
    pub const fn new() -> Self {
        Self {
            buckets: [const { AtomicU64::new(0) }; BUCKETS],
            max_ns: AtomicU64::new(0),
        }
    }

    /// Counts one duration. Real-time use: two relaxed atomic read-modify-writes, no lock.
    pub fn record(&self, duration_ns: u64) {
        let bucket = ((duration_ns / BUCKET_WIDTH_NS) as usize).min(BUCKETS - 1);
        self.buckets[bucket].fetch_add(1, Ordering::Relaxed);
        self.max_ns.fetch_max(duration_ns, Ordering::Relaxed);
    }

    /// Durations counted so far.
    pub fn count(&self) -> u64 {
        self.buckets.iter().map(|b| b.load(Ordering::Relaxed)).sum()
    }

    /// The longest duration counted, ns (0 when empty).
    pub fn max_ns(&self) -> u64 {
        self.max_ns.load(Ordering::Relaxed)
    }

    /// Upper edge of the bucket holding quantile `q` (0..=1), ns: the true quantile is at most
    /// this and more than this minus 1 µs. For the overflow bucket it is the exact maximum.
    /// `None` when empty.
    pub fn quantile_upper_ns(&self, q: f64) -> Option<u64> {
        let counts: Vec<u64> = self
            .buckets
            .iter()
            .map(|b| b.load(Ordering::Relaxed))
            .collect();
        let total: u64 = counts.iter().sum();
        if total == 0 {
            return None;
        }
        let rank = ((q.clamp(0.0, 1.0) * total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (bucket, count) in counts.iter().enumerate() {
            seen += count;
            if seen >= rank {
                return Some(if bucket == BUCKETS - 1 {
                    self.max_ns()
                } else {
                    (bucket as u64 + 1) * BUCKET_WIDTH_NS
                });
            }
        }
        Some(self.max_ns())
    }
}

impl Default for NanosHistogram {
    fn default() -> Self {
        Self::new()
    }
}

/// Everything the loop counts, shared with the control plane through an `Arc`.
#[derive(Default)]
pub struct LoopStats {
    /// Ticks run (samples attempted), i.e. the next `seq`.
    pub ticks: AtomicU64,
    /// Ticks that finished after their deadline (published with OVERRUN).
    pub overruns: AtomicU64,
    /// Ticks skipped after a stall of more than `MAX_CATCH_UP_TICKS` periods (shorter stalls
    /// are caught up, see `catch_up_ticks`).
    pub missed_ticks: AtomicU64,
    /// Ticks already overdue when their turn came (after a stall), run at once without
    /// sleeping; they have no wake-up, so `wakeup_latency` leaves them out.
    pub catch_up_ticks: AtomicU64,
    /// Publishes that failed (loan, send or notify); the loop goes on.
    pub publish_errors: AtomicU64,
    /// Input receives that stopped on an error.
    pub receive_errors: AtomicU64,
    /// EmgFrames handed to the pipeline.
    pub emg_frames: AtomicU64,
    /// Ticks that used up their EMG budget with frames still waiting (EMG_OVERFLOW).
    pub emg_over_budget_ticks: AtomicU64,
    /// JointStates received.
    pub joint_states: AtomicU64,
    /// Wake-up latency: actual wake-up minus scheduled time, ns, of every tick the loop slept
    /// for (not the catch-up ticks: one stall counts once, as in a cyclictest-style loop).
    pub wakeup_latency: NanosHistogram,
    /// Work per tick: wake-up to the end of publishing, ns.
    pub compute_time: NanosHistogram,
}

/// A copy of the counters at one moment, for printing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoopStatsSnapshot {
    pub ticks: u64,
    pub overruns: u64,
    pub missed_ticks: u64,
    pub catch_up_ticks: u64,
    pub publish_errors: u64,
    pub receive_errors: u64,
    pub emg_frames: u64,
    pub emg_over_budget_ticks: u64,
    pub joint_states: u64,
    /// 99th percentile of the work per tick (bucket upper edge), ns.
    pub compute_p99_ns: u64,
    /// 99.9th percentile of the work per tick (bucket upper edge), ns.
    pub compute_p999_ns: u64,
    /// Longest work per tick, ns.
    pub compute_max_ns: u64,
    /// Longest wake-up latency, ns.
    pub wakeup_latency_max_ns: u64,
}

impl LoopStats {
    /// Reads every counter (not allocation-free; for the control plane, not the 1 kHz thread).
    pub fn snapshot(&self) -> LoopStatsSnapshot {
        let load = |a: &AtomicU64| a.load(Ordering::Relaxed);
        LoopStatsSnapshot {
            ticks: load(&self.ticks),
            overruns: load(&self.overruns),
            missed_ticks: load(&self.missed_ticks),
            catch_up_ticks: load(&self.catch_up_ticks),
            publish_errors: load(&self.publish_errors),
            receive_errors: load(&self.receive_errors),
            emg_frames: load(&self.emg_frames),
            emg_over_budget_ticks: load(&self.emg_over_budget_ticks),
            joint_states: load(&self.joint_states),
            compute_p99_ns: self.compute_time.quantile_upper_ns(0.99).unwrap_or(0),
            compute_p999_ns: self.compute_time.quantile_upper_ns(0.999).unwrap_or(0),
            compute_max_ns: self.compute_time.max_ns(),
            wakeup_latency_max_ns: self.wakeup_latency.max_ns(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_come_from_the_right_bucket() {
        let sut = NanosHistogram::new();
        assert_eq!(sut.quantile_upper_ns(0.5), None);
        // 990 ticks of 10.5 µs, 9 of 300.2 µs, 1 of 5 ms
        (0..990).for_each(|_| sut.record(10_500));
        (0..9).for_each(|_| sut.record(300_200));
        sut.record(5_000_000);
        assert_eq!(sut.count(), 1000);
        assert_eq!(sut.quantile_upper_ns(0.5), Some(11_000));
        assert_eq!(sut.quantile_upper_ns(0.99), Some(11_000));
        assert_eq!(sut.quantile_upper_ns(0.995), Some(301_000));
        assert_eq!(
            sut.quantile_upper_ns(1.0),
            Some(5_000_000),
            "overflow bucket reports the max"
        );
        assert_eq!(sut.max_ns(), 5_000_000);
    }

    #[test]
    fn another_thread_reads_without_a_lock() {
        let stats = std::sync::Arc::new(LoopStats::default());
        let writer = {
            let stats = stats.clone();
            std::thread::spawn(move || {
                for _ in 0..10_000 {
                    stats.ticks.fetch_add(1, Ordering::Relaxed);
                    stats.compute_time.record(20_000);
                }
            })
        };
        writer.join().unwrap();
        let snap = stats.snapshot();
        assert_eq!(snap.ticks, 10_000);
        assert_eq!(snap.compute_p99_ns, 21_000);
    }
}
