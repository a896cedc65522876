//! The 1 kHz real-time thread: an absolute-deadline clock, the thread's set-up (pinning,
//! SCHED_FIFO, mlockall), the tick loop that drains the inputs, runs a [`TickHandler`] and
//! publishes one `TorqueSample` per tick, lock-free statistics for the control plane, and the
//! preallocated block pool that keeps iceoryx2's per-loan allocation off the system allocator.
//!
//! The lead's pipeline plugs in through [`TickHandler`]; the loop is started with
//! [`spawn_rt_loop`] and stopped through the returned [`RtLoopHandle`].

pub mod clock;
pub mod pool;
pub mod schedule;
pub mod setup;
pub mod stats;
mod tick_loop;

pub use schedule::TickSchedule;
pub use setup::{RtSetup, RtSetupReport};
pub use stats::{LoopStats, LoopStatsSnapshot, NanosHistogram};
pub use tick_loop::{
    spawn_rt_loop, RtLoopConfig, RtLoopError, RtLoopHandle, TickHandler, TickInfo,
};
