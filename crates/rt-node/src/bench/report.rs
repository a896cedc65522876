//! What each process of the benchmark hands back to the harness: one line on its stdout,
//! `rt-node-bench-report {json}`, printed when it ends (on SIGTERM). The node (`rt-node run`)
//! prints the same kind of line built by [`ProcessReport::from_loop_stats`], so the harness
//! reads the node's own compute-time and wake-up-lateness histograms without a stats service.

use std::cell::Cell;
use std::collections::BTreeMap;
use std::sync::atomic::Ordering;

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

use crate::rt::pool::{pool_stats, PoolStats};
use crate::rt::LoopStats;

/// Prefix of the report line; everything after it is one JSON object.
pub const REPORT_PREFIX: &str = "rt-node-bench-report ";

/// Quantiles of one distribution, in the unit its name says (ns or KiB).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quantiles {
    /// Values recorded.
    pub count: u64,
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

impl Quantiles {
    /// Quantiles of an hdrhistogram; `None` when it is empty.
    pub fn from_histogram(histogram: &Histogram<u64>) -> Option<Self> {
        (!histogram.is_empty()).then(|| Self {
            count: histogram.len(),
            p50: histogram.value_at_quantile(0.5) as f64,
            p99: histogram.value_at_quantile(0.99) as f64,
            p999: histogram.value_at_quantile(0.999) as f64,
            max: histogram.max() as f64,
        })
    }

    /// Whether every figure is a finite number (the smoke test's check).
    pub fn is_finite(&self) -> bool {
        [self.p50, self.p99, self.p999, self.max]
            .iter()
            .all(|v| v.is_finite())
    }
}

/// A histogram for durations in ns from 1 ns to 10 s at 3 significant digits (0.1 %).
pub fn nanos_histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 10_000_000_000, 3).expect("static bounds are valid")
}

/// Ticks after which the node counts as warmed up: iceoryx2 maps its peers' segments and sets
/// up its per-port state on the first sends and receives, which allocates once.
pub const WARMUP_TICKS: u64 = 500;

/// Builds the node's report, with allocation counts split into start-up and steady state.
///
/// Use in the node's control thread: [`observe`](Self::observe) now and then while the loop
/// runs (it remembers the pool counters once [`WARMUP_TICKS`] ticks have run), then
/// [`ticks_ended`](Self::ticks_ended) right before stopping the loop (the loop's teardown
/// drops its iceoryx2 ports on the tick thread, which allocates, and is no tick's cost), and
/// [`report`](Self::report) after it.
#[derive(Debug, Default)]
pub struct NodeReporter {
    // Cells, so that `observe` fits the `Fn` closure a control loop offers (`supervise`).
    warm: Cell<Option<(u64, PoolStats)>>,
    last_tick: Cell<Option<(u64, PoolStats)>>,
}

impl NodeReporter {
    /// Notes the pool counters the first time the loop has run [`WARMUP_TICKS`] ticks.
    pub fn observe(&self, stats: &LoopStats) {
        let ticks = stats.ticks.load(Ordering::Relaxed);
        if self.warm.get().is_none() && ticks >= WARMUP_TICKS {
            self.warm.set(Some((ticks, pool_stats())));
        }
    }

    /// Notes the counters at the end of the ticking, before the loop is stopped.
    pub fn ticks_ended(&self, stats: &LoopStats) {
        self.last_tick
            .set(Some((stats.ticks.load(Ordering::Relaxed), pool_stats())));
    }

    /// [`ProcessReport::from_loop_stats`] plus `steady_ticks` and `rt_system_allocations_steady`
    /// / `rt_pool_allocations_steady`: what the tick thread allocated between warm-up and
    /// [`ticks_ended`](Self::ticks_ended).
    pub fn report(&self, stats: &LoopStats) -> ProcessReport {
        let mut report = ProcessReport::from_loop_stats(stats);
        if let (Some((warm_ticks, warm_pool)), Some((ticks, now))) =
            (self.warm.get(), self.last_tick.get())
        {
            report.add_counter("steady_ticks", ticks - warm_ticks);
            report.add_counter(
                "rt_system_allocations_steady",
                now.fallbacks - warm_pool.fallbacks,
            );
            report.add_counter("rt_pool_allocations_steady", now.served - warm_pool.served);
        }
        report
    }
}

/// One process's measurements: named distributions and named counters.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ProcessReport {
    /// Which role the process played (`node`, `baseline`, `subscriber`, ...).
    pub role: String,
    /// Distributions by name; the name ends in its unit (`_ns`, `_kib`).
    pub quantiles: BTreeMap<String, Quantiles>,
    /// Counters by name.
    pub counters: BTreeMap<String, u64>,
}

impl ProcessReport {
    /// An empty report for `role`.
    pub fn new(role: &str) -> Self {
        Self {
            role: role.to_owned(),
            ..Self::default()
        }
    }

    /// Adds a distribution (nothing if the histogram is empty: the harness then reports it missing).
    pub fn add_histogram(&mut self, name: &str, histogram: &Histogram<u64>) {
        if let Some(q) = Quantiles::from_histogram(histogram) {
            self.quantiles.insert(name.to_owned(), q);
        }
    }

    /// Adds a counter.
    pub fn add_counter(&mut self, name: &str, value: u64) {
        self.counters.insert(name.to_owned(), value);
    }

    /// The node's report from its loop statistics: `compute_ns` (wake-up to end of publish) and
    /// `lateness_ns` (wake-up minus scheduled time) with the loop's 1 µs bucket resolution
    /// (each quantile is its bucket's upper edge), the tick counters, and the allocations the
    /// real-time thread made from the system allocator after set-up (`rt_system_allocations`,
    /// the pool's fallbacks; 0 means no tick allocated).
    pub fn from_loop_stats(stats: &LoopStats) -> Self {
        let mut report = Self::new("node");
        let snapshot = stats.snapshot();
        for (name, histogram) in [
            ("compute_ns", &stats.compute_time),
            ("lateness_ns", &stats.wakeup_latency),
        ] {
            let quantile = |q: f64| histogram.quantile_upper_ns(q).map(|v| v as f64);
            if let (Some(p50), Some(p99), Some(p999)) =
                (quantile(0.5), quantile(0.99), quantile(0.999))
            {
                report.quantiles.insert(
                    name.to_owned(),
                    Quantiles {
                        count: histogram.count(),
                        p50,
                        p99,
                        p999,
                        max: histogram.max_ns() as f64,
                    },
                );
            }
        }
        report.add_counter("ticks", snapshot.ticks);
        report.add_counter("overruns", snapshot.overruns);
        report.add_counter("missed_ticks", snapshot.missed_ticks);
        report.add_counter("catch_up_ticks", snapshot.catch_up_ticks);
        report.add_counter("publish_errors", snapshot.publish_errors);
        report.add_counter("receive_errors", snapshot.receive_errors);
        report.add_counter("emg_frames", snapshot.emg_frames);
        report.add_counter("emg_over_budget_ticks", snapshot.emg_over_budget_ticks);
        let pool = pool_stats();
        report.add_counter("rt_pool_allocations", pool.served);
        report.add_counter("rt_system_allocations", pool.fallbacks);
        report
    }

    /// The report line (prefix + JSON).
    pub fn to_line(&self) -> String {
        let json = serde_json::to_string(self).expect("a report always serialises");
        format!("{REPORT_PREFIX}{json}")
    }

    /// Prints the report line on stdout (the harness reads it from the child's pipe).
    pub fn print(&self) {
        println!("{}", self.to_line());
    }

    /// Finds the report line in a process's stdout.
    pub fn find_in(stdout: &str) -> Option<Result<Self, serde_json::Error>> {
        stdout
            .lines()
            .rev()
            .find_map(|line| line.strip_prefix(REPORT_PREFIX))
            .map(serde_json::from_str)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_survives_its_line() {
        let mut histogram = nanos_histogram();
        for v in 1..=1000u64 {
            histogram.record(v * 1000).unwrap();
        }
        let mut report = ProcessReport::new("baseline");
        report.add_histogram("lateness_ns", &histogram);
        report.add_counter("ticks", 1000);
        let stdout = format!("some log\n{}\n", report.to_line());
        let parsed = ProcessReport::find_in(&stdout).unwrap().unwrap();
        assert_eq!(parsed, report);
        let q = parsed.quantiles["lateness_ns"];
        // hdrhistogram at 3 significant digits: within 0.1 % of 500 µs and 1 ms
        assert!((q.p50 - 500_000.0).abs() <= 500.0, "{q:?}");
        assert!((q.max - 1_000_000.0).abs() <= 1000.0, "{q:?}");
    }

    #[test]
    fn an_empty_histogram_is_left_out() {
        let mut report = ProcessReport::new("x");
        report.add_histogram("empty_ns", &nanos_histogram());
        assert!(report.quantiles.is_empty());
    }

    #[test]
    fn node_report_carries_the_loop_histograms() {
        let stats = LoopStats::default();
        (0..999).for_each(|_| stats.compute_time.record(1_500));
        stats.compute_time.record(40_000);
        stats.wakeup_latency.record(70_000);
        let report = ProcessReport::from_loop_stats(&stats);
        let compute = report.quantiles["compute_ns"];
        assert_eq!(compute.count, 1000);
        assert_eq!(compute.p50, 2_000.0, "upper edge of the 1-2 µs bucket");
        assert_eq!(compute.max, 40_000.0);
        assert_eq!(report.quantiles["lateness_ns"].p99, 71_000.0);
    }
}
