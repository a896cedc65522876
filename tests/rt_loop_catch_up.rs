//! After a stall the loop runs the overdue ticks at once (catch-up) and counts them apart:
//! they have no wake-up, so the wake-up latency histogram holds exactly the ticks it slept for,
//! and one stall is one late wake-up — the rule `bench-latency`'s bare loop follows too.

mod ipc_support;

use std::sync::atomic::Ordering;
use std::time::Duration;

use rt_node::messages::{EmgFrame, JointState, TorqueSample};
use rt_node::rt::{spawn_rt_loop, RtLoopConfig, TickHandler, TickInfo};

const STALL_AT_SEQ: u64 = 10;
const STALL: Duration = Duration::from_millis(20);
const TICKS: u64 = 100;

/// Blocks once, on purpose, for [`STALL`] (a test pipeline: the real one never blocks).
struct StallingHandler;

impl TickHandler for StallingHandler {
    fn on_emg_frame(&mut self, _frame: &EmgFrame) {}

    fn on_tick(&mut self, tick: &TickInfo, _joint: Option<&JointState>, _out: &mut TorqueSample) {
        if tick.seq == STALL_AT_SEQ {
            std::thread::sleep(STALL);
        }
    }
}

#[test]
fn overdue_ticks_after_a_stall_are_catch_up_ticks_not_wake_ups() {
    let config = RtLoopConfig {
        max_ticks: Some(TICKS),
        ..ipc_support::loop_config("catch_up")
    };
    let handle = spawn_rt_loop(config, StallingHandler).unwrap();
    let stats = handle.stats().clone();
    handle.join().unwrap();

    let ticks = stats.ticks.load(Ordering::Relaxed);
    let catch_up = stats.catch_up_ticks.load(Ordering::Relaxed);
    assert_eq!(ticks, TICKS);
    assert_eq!(
        stats.missed_ticks.load(Ordering::Relaxed),
        0,
        "a 20 ms stall is caught up, not skipped"
    );
    // Tick 10 starts at ≥ 10 ms and ends at ≥ 30 ms, so ticks 11..=29 (due 11..29 ms) are
    // overdue whatever the machine does; its own stalls can only add catch-up ticks.
    assert!(catch_up >= 19, "{catch_up} catch-up ticks");
    assert_eq!(
        stats.wakeup_latency.count() + catch_up,
        ticks,
        "every tick is either a wake-up or a catch-up"
    );
}
