//! The live service's tick: the [`Pipeline`] behind the real-time loop's [`TickHandler`]
//! interface. Everything here runs on the 1 kHz thread; each call says why it is fit for it.

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

use super::{Pipeline, PipelineSettings};
use crate::messages::{EmgFrame, JointState, TorqueSample};
use crate::rt::clock::monotonic_now_ns;
use crate::rt::{TickHandler, TickInfo};

/// The rate the filters are designed for until the first EMG frame says otherwise: the
/// interface's default amplifier rate. Any other rate redesigns them at the stream's start.
pub const ASSUMED_EMG_RATE_HZ: f64 = 2000.0;

/// The pipeline plus the one value the control plane reads: the last published status word.
pub struct LiveNode {
    pipeline: Pipeline,
    last_status: Arc<AtomicU32>,
}

impl LiveNode {
    /// The pipeline of `settings`, designed for [`ASSUMED_EMG_RATE_HZ`] until a stream starts.
    pub fn new(settings: &PipelineSettings) -> anyhow::Result<Self> {
        Ok(Self {
            pipeline: Pipeline::new(settings, ASSUMED_EMG_RATE_HZ)?,
            last_status: Arc::new(AtomicU32::new(0)),
        })
    }

    /// The status word of the newest published sample, for the once-a-second status line.
    pub fn last_status(&self) -> Arc<AtomicU32> {
        self.last_status.clone()
    }
}

impl TickHandler for LiveNode {
    fn on_emg_frame(&mut self, frame: &EmgFrame) {
        // vDSO clock read (no syscall); the pipeline filters in place into fixed arrays.
        let now = monotonic_now_ns();
        self.pipeline.push_frame(frame, now, |_| {});
    }

    fn on_joint_state(&mut self, state: &JointState) {
        // vDSO clock read; a copy into a fixed ring.
        self.pipeline.push_joint_state(state, monotonic_now_ns());
    }

    fn wants_emg(&self, scheduled_ns: u64) -> bool {
        // A comparison of the newest tick's time.
        !self.pipeline.has_computed_through(scheduled_ns)
    }

    fn on_tick(&mut self, tick: &TickInfo, _joint: Option<&JointState>, out: &mut TorqueSample) {
        // Arithmetic on the pipeline's own fields: staleness, clamping, the fail-safe policy.
        self.pipeline.note_emg_backlog(tick.emg_over_budget);
        self.pipeline
            .sample_at(self.pipeline.latest(), tick.scheduled_ns, out);
        // Relaxed atomic store: no lock.
        self.last_status.store(out.status, Ordering::Relaxed);
    }
}
