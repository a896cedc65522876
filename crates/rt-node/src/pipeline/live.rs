//! The live service's tick: the [`Pipeline`] behind the real-time loop's [`TickHandler`]
//! interface. Everything here runs on the 1 kHz thread; each call says why it is fit for it.
//! [`StreamRateWatch`] is its one counterpart off that thread.

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

use emg_filter::{ChainBank, ChainConfig, TickClock, MAX_SAMPLE_RATE_HZ};

use super::status_watch::{StatusCauses, StatusWatch};
use super::{Pipeline, PipelineSettings};
use crate::messages::{EmgFrame, JointState, TorqueSample};
use crate::rt::clock::monotonic_now_ns;
use crate::rt::{TickHandler, TickInfo};

/// The rate the filters are designed for before a stream starts; each stream designs them
/// again for its own rate (issue 15 #18: an assumed 2 kHz refused the band of a 4 kHz
/// amplifier at start-up). Every frequency within its range is below this rate's Nyquist
/// frequency, so this design refuses only what no rate can carry (band edges that do not
/// increase, say); a stream whose rate cannot carry the band is a stream fault instead.
pub const START_UP_DESIGN_RATE_HZ: f64 = MAX_SAMPLE_RATE_HZ;

/// The pipeline plus the values the control plane reads: the last published status word and
/// the rate of the newest EMG frame.
pub struct LiveNode {
    pipeline: Pipeline,
    chain: ChainConfig,
    last_status: Arc<AtomicU32>,
    /// `f32::to_bits` of the newest frame's `sample_rate_hz`; 0 before the first frame.
    stream_rate: Arc<AtomicU32>,
    /// What the control plane says, once, about why samples are not VALID.
    causes: Arc<StatusCauses>,
}

impl LiveNode {
    /// The pipeline of `settings`, designed for [`START_UP_DESIGN_RATE_HZ`] until a stream
    /// starts.
    pub fn new(settings: &PipelineSettings) -> anyhow::Result<Self> {
        Ok(Self {
            pipeline: Pipeline::new(settings, START_UP_DESIGN_RATE_HZ)?,
            chain: settings.chain,
            last_status: Arc::new(AtomicU32::new(0)),
            stream_rate: Arc::new(AtomicU32::new(0)),
            causes: Arc::default(),
        })
    }

    /// The control plane's view of why samples are not VALID.
    pub fn status_watch(&self) -> StatusWatch {
        StatusWatch::new(self.causes.clone())
    }

    /// The status word of the newest published sample, for the once-a-second status line.
    pub fn last_status(&self) -> Arc<AtomicU32> {
        self.last_status.clone()
    }

    /// What the control plane needs to say, once, why a stream's rate is refused.
    pub fn stream_rate_watch(&self) -> StreamRateWatch {
        StreamRateWatch {
            stream_rate: self.stream_rate.clone(),
            chain: self.chain,
            judged: 0,
        }
    }
}

impl TickHandler for LiveNode {
    fn on_emg_frame(&mut self, frame: &EmgFrame) {
        // vDSO clock read (no syscall); the pipeline filters in place into fixed arrays.
        let now = monotonic_now_ns();
        self.pipeline.push_frame(frame, now, |_| {});
        // Relaxed atomic store: no lock.
        self.stream_rate
            .store(frame.sample_rate_hz.to_bits(), Ordering::Relaxed);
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
        self.pipeline
            .note_emg_backlog(tick.emg_over_budget, tick.scheduled_ns);
        self.pipeline
            .sample_at(self.pipeline.latest(), tick.scheduled_ns, out);
        // Relaxed atomic stores and ORs: no lock.
        self.last_status.store(out.status, Ordering::Relaxed);
        self.causes.record(
            out.status,
            self.pipeline.latest().map_or(0, |t| t.fault_channels),
            self.pipeline.stream_starts(),
            self.pipeline.frames_lost(),
        );
    }
}

/// Off the 1 kHz thread: the rate of the newest EMG frame, judged as the pipeline judges a
/// stream's start (a tick clock and the filters must be made for it), so that a refused rate
/// is said once in the log rather than only as CHANNEL_FAULT in every sample.
pub struct StreamRateWatch {
    stream_rate: Arc<AtomicU32>,
    chain: ChainConfig,
    /// The bits of the rate last judged; 0 before the first frame.
    judged: u32,
}

impl StreamRateWatch {
    /// Why the newest frame's rate cannot be followed, when that rate is not the one judged
    /// last time; `None` when it can, or was already said.
    pub fn new_refusal(&mut self) -> Option<String> {
        let bits = self.stream_rate.load(Ordering::Relaxed);
        if bits == self.judged {
            return None;
        }
        self.judged = bits;
        let rate_hz = f64::from(f32::from_bits(bits));
        let problem = match TickClock::new(rate_hz) {
            Err(e) => e.to_string(),
            Ok(_) => ChainBank::<f64>::new(&self.chain, rate_hz, 1)
                .err()?
                .to_string(),
        };
        Some(format!(
            "a stream at {rate_hz} Hz cannot carry the [filter] settings ({problem}): its \
             samples are CHANNEL_FAULT until a stream at a rate that can starts"
        ))
    }
}
