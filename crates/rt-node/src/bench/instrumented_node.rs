//! The node as `rt-node run` builds it — the same [`Pipeline`] behind the same
//! [`LiveNode`], in the same RT loop with the same services and `[realtime]` set-up — started
//! by a bench role that adds what `run` does not print: the report line, with the allocation
//! counts split at warm-up ([`NodeReporter`]) and the time the pipeline itself takes per tick
//! ([`TimedTickHandler`]). What it leaves out of `run` is the once-a-second status line and the
//! dead-node cleanup of the control plane, neither of which runs on the tick thread.

use hdrhistogram::Histogram;

use super::report::{nanos_histogram, NodeReporter, ProcessReport};
use crate::cli::ConfigArgs;
use crate::config::{design, Config};
use crate::messages::{EmgFrame, JointState, TorqueSample};
use crate::rt::clock::monotonic_now_ns;
use crate::rt::{spawn_rt_loop, TickHandler, TickInfo};
use crate::shutdown;

/// Wraps a [`TickHandler`] and records, per tick, the time spent inside its three calls: the
/// pipeline alone, without the loop's receive, publish and notify.
pub struct TimedTickHandler<P> {
    /// Boxed: the pipeline holds ~100 KiB of filter state inline, and moving it by value into
    /// the tick thread overflows that thread's stack in unoptimised builds.
    inner: Box<P>,
    /// ns per tick; bounded, so recording never allocates.
    per_tick_ns: Histogram<u64>,
    /// Time spent in input callbacks since the last tick, ns.
    inputs_ns: u64,
}

impl<P: TickHandler> TimedTickHandler<P> {
    pub fn new(inner: Box<P>) -> Self {
        Self {
            inner,
            per_tick_ns: nanos_histogram(),
            inputs_ns: 0,
        }
    }

    /// The per-tick times recorded so far.
    pub fn per_tick_ns(&self) -> &Histogram<u64> {
        &self.per_tick_ns
    }
}

impl<P: TickHandler> TickHandler for TimedTickHandler<P> {
    fn on_emg_frame(&mut self, frame: &EmgFrame) {
        // vDSO clock reads around the wrapped call.
        let start_ns = monotonic_now_ns();
        self.inner.on_emg_frame(frame);
        self.inputs_ns += monotonic_now_ns().saturating_sub(start_ns);
    }

    fn on_joint_state(&mut self, state: &JointState) {
        let start_ns = monotonic_now_ns();
        self.inner.on_joint_state(state);
        self.inputs_ns += monotonic_now_ns().saturating_sub(start_ns);
    }

    fn wants_emg(&self, scheduled_ns: u64) -> bool {
        self.inner.wants_emg(scheduled_ns)
    }

    fn on_tick(&mut self, tick: &TickInfo, joint: Option<&JointState>, out: &mut TorqueSample) {
        let start_ns = monotonic_now_ns();
        self.inner.on_tick(tick, joint, out);
        let spent_ns = self.inputs_ns + monotonic_now_ns().saturating_sub(start_ns);
        // Bounded hdrhistogram: an index computation and an increment.
        self.per_tick_ns.saturating_record(spent_ns.max(1));
        self.inputs_ns = 0;
    }
}

/// Runs the node until SIGTERM and returns its report (`pipeline_ns` added to the loop's).
pub fn run(args: &ConfigArgs) -> anyhow::Result<ProcessReport> {
    let config = Config::load(&args.config)?;
    let (node, mut loop_config) = design::live_node(&config)?;
    let pipeline = TimedTickHandler::new(Box::new(node));
    loop_config.node_name = "rt-node-bench-node".to_owned();
    let handle = spawn_rt_loop(loop_config, pipeline)?;
    let stats = handle.stats().clone();
    let reporter = NodeReporter::default();
    while !shutdown::requested() && !handle.is_finished() {
        reporter.observe(&stats);
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    reporter.ticks_ended(&stats);
    let pipeline = handle.stop()?;
    let mut report = reporter.report(&stats);
    report.add_histogram("pipeline_ns", pipeline.per_tick_ns());
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counts its calls and writes them into the sample, to see that the wrapper forwards.
    #[derive(Default)]
    struct Counting {
        frames: u32,
        joints: u32,
    }

    impl TickHandler for Counting {
        fn on_emg_frame(&mut self, _frame: &EmgFrame) {
            self.frames += 1;
        }
        fn on_joint_state(&mut self, _state: &JointState) {
            self.joints += 1;
        }
        fn on_tick(
            &mut self,
            _tick: &TickInfo,
            _joint: Option<&JointState>,
            out: &mut TorqueSample,
        ) {
            out.n_muscles = self.frames;
            out.status = self.joints;
        }
    }

    #[test]
    fn forwards_every_call_and_records_one_time_per_tick() {
        let mut sut = TimedTickHandler::new(Box::new(Counting::default()));
        let tick = TickInfo {
            seq: 0,
            scheduled_ns: 0,
            woke_ns: 0,
            emg_frames: 2,
            joint_states: 1,
            missed_before: 0,
            emg_over_budget: false,
        };
        let mut out = TorqueSample::default();
        for _ in 0..3 {
            sut.on_emg_frame(&EmgFrame::zeroed());
            sut.on_emg_frame(&EmgFrame::zeroed());
            sut.on_joint_state(&JointState::default());
            sut.on_tick(&tick, None, &mut out);
        }
        assert_eq!(
            (out.n_muscles, out.status),
            (6, 3),
            "frames and joint states forwarded"
        );
        assert_eq!(
            sut.per_tick_ns().len(),
            3,
            "one time per tick, inputs folded in"
        );
    }
}
