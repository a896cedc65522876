//! The per-tick computation shared by `offline`, `replay`→`run` and the calibration check:
//! EMG frames in, one model step per millisecond of EMG stream time out.
//!
//! The model steps on the *stream's* clock, not on the wall clock: stream tick j (at
//! t0 + j ms, t0 being the stream's first sample) uses every sample with time ≤ t0 + j ms, and
//! runs as soon as its last sample has been filtered (the sample times follow from t0 and the
//! rate, so the pipeline knows which sample is the last one of a tick). However the samples are
//! cut into frames and whenever they arrive, the same samples meet the same filter, activation
//! and model states, so a live run gives bit for bit the torques of `offline` on the same
//! recording. The 1 kHz publisher samples the newest completed tick; staleness is judged at
//! publication time from when inputs last *arrived* (see [`Pipeline::sample_at`]), so it holds
//! whatever clock the source stamps its samples with.
//!
//! `Pipeline::new` designs every filter and allocates everything from [`PipelineSettings`]
//! (which `config::design` makes from the configuration); nothing after it allocates, locks or
//! fails: faults become status bits.
//!
//! Inside: the stream's time base ([`stream`]), the plausibility of joint states
//! ([`joint_check`]) and those kept ([`joint_history`]), the electromechanical delay ([`delay`]), the fail-safe policy ([`fail_safe`]) and the adapter to
//! the 1 kHz loop ([`live`]).

use emg_filter::{
    Activation, ActivationConfig, ChainBank, ChainConfig, FaultFlags, MvcNormalizer, TickClock,
};
use nms_core::{ElbowModel, ModelConfig, N_MUSCLES};

use crate::messages::{
    status, EmgFrame, JointState, TorqueSample, MAX_CHANNELS, MAX_SAMPLES_PER_FRAME,
};

mod delay;
pub mod fail_safe;
mod joint_check;
mod joint_history;
pub mod live;
pub mod status_watch;
mod stream;

use delay::ExcitationDelay;
pub use fail_safe::fail_safe_sample;
pub use joint_check::JointBounds;
use joint_check::JointCheck;
use joint_history::JointHistory;
pub use joint_history::JOINT_HISTORY;
use stream::{CompletedTick, Stream};

/// Everything the pipeline is built from, each value already checked against its range:
/// what `config::design::pipeline_settings` makes of a configuration.
#[derive(Debug, Clone)]
pub struct PipelineSettings {
    /// The per-channel filter chain (designed again for every stream rate).
    pub chain: ChainConfig,
    /// The activation model of every muscle.
    pub activation: ActivationConfig,
    /// The electromechanical delay, whole ticks, at most `MAX_DELAY_TICKS`.
    pub delay_ticks: usize,
    /// The musculoskeletal model, subject scales applied.
    pub model: ModelConfig,
    /// The channel that drives each muscle, each below `MAX_CHANNELS`.
    pub muscle_channel: [usize; N_MUSCLES],
    /// Per-muscle MVC; `None` = never measured (NOT_NORMALIZED).
    pub mvc: [Option<MvcNormalizer<f64>>; N_MUSCLES],
    pub limits: StreamLimits,
}

/// The fail-safe limits of the stream, in the units the pipeline compares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamLimits {
    /// Ticks from a stream's start that are WARMUP, as ns of stream time.
    pub warmup_ns: u64,
    /// EMG older than this at publication is EMG_STALE; a jump of the stamps by more restarts
    /// the stream.
    pub emg_timeout_ns: u64,
    /// A joint state older than this at publication is ANGLE_STALE.
    pub angle_timeout_ns: u64,
    /// The published torque is clamped to ± this (CLAMPED), N·m.
    pub torque_limit_nm: f64,
    /// A joint state outside these is ANGLE_FAULT.
    pub joint: JointBounds,
    /// A joint state whose delay from stamp to arrival differs from the EMG's by more than this
    /// is on another clock: CLOCK_SKEW.
    pub max_clock_skew_ns: u64,
}

/// The result of one stream tick, before the fail-safe policy of [`fail_safe_sample`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TickOutput {
    /// Index of the tick in the current stream (0 at the stream's first sample).
    pub stream_tick: u64,
    /// The tick's time on the EMG stream's clock, ns (t0 + j ms).
    pub t_ns: u64,
    /// Time of the newest EMG sample used, ns.
    pub emg_t_ns: u64,
    pub angle_rad: f64,
    pub net_torque_nm: f64,
    pub flexor_torque_nm: f64,
    pub extensor_torque_nm: f64,
    /// Status bits known at the tick: CHANNEL_FAULT, NOT_NORMALIZED, WARMUP, ANGLE_STALE (no
    /// joint state yet), ANGLE_FAULT, CLOCK_SKEW. Staleness at publication time is added by [`Pipeline::sample_at`].
    pub status: u32,
    /// The mapped channels with a fault in this tick, bit c for channel c.
    pub fault_channels: u32,
    /// Normalised envelope u per muscle, before the activation mapping.
    pub excitation: [f64; N_MUSCLES],
    pub activation: [f64; N_MUSCLES],
    pub force_n: [f64; N_MUSCLES],
}

/// Filters, activation and model for every muscle, plus the stream bookkeeping.
pub struct Pipeline {
    chain_config: ChainConfig,
    activation_config: ActivationConfig,
    /// The chain of every channel up to the highest one mapped to a muscle, run side by side
    /// (bit for bit one `ChannelChain` per channel).
    bank: ChainBank<f64>,
    /// The samples of the frame being filtered, as the bank's rows.
    frame_rows: [[f64; MAX_CHANNELS]; MAX_SAMPLES_PER_FRAME],
    /// Channel that drives each muscle.
    muscle_channel: [usize; N_MUSCLES],
    channel_used: [bool; MAX_CHANNELS],
    /// Per-muscle MVC; `None` = not normalised (NOT_NORMALIZED).
    mvc: [Option<MvcNormalizer<f64>>; N_MUSCLES],
    delay: [ExcitationDelay; N_MUSCLES],
    activation: [Activation<f64>; N_MUSCLES],
    model: ElbowModel,
    /// Newest envelope per channel and faults seen since the last completed tick.
    envelope: [f64; MAX_CHANNELS],
    faults: [FaultFlags; MAX_CHANNELS],
    /// The newest frame could neither start nor continue a stream: a rate the filters cannot
    /// be designed for, or a frame past the contract. Cleared when a frame starts a stream.
    stream_fault: bool,
    stream: Option<Stream>,
    joint_check: JointCheck,
    joints: JointHistory,
    /// Since when (the receiver's clock) the live loop has left EMG waiting at every tick, its
    /// budget used up: EMG_OVERFLOW once that lasts the EMG timeout.
    emg_backlog_since_ns: Option<u64>,
    /// EmgFrames lost (gaps in `seq`) so far, and when the latest gap was seen (EMG_OVERFLOW
    /// for the EMG timeout after it).
    frames_lost: u64,
    frame_loss_arrival_ns: Option<u64>,
    /// Streams started so far.
    stream_starts: u64,
    /// When EMG and joint states last arrived (the receiver's clock), ns.
    emg_arrival_ns: Option<u64>,
    joint_arrival_ns: Option<u64>,
    limits: StreamLimits,
    latest: Option<TickOutput>,
}

impl Pipeline {
    /// Designs the filters for `initial_rate_hz` (a stream at another rate redesigns them) and
    /// builds the model; fails, naming the section, if either cannot be made.
    pub fn new(settings: &PipelineSettings, initial_rate_hz: f64) -> anyhow::Result<Self> {
        let muscle_channel = settings.muscle_channel;
        // Channels above the highest mapped one are not filtered.
        let bank_channels = muscle_channel
            .iter()
            .max()
            .map_or(1, |&c| (c + 1).min(MAX_CHANNELS));
        let bank = ChainBank::new(&settings.chain, initial_rate_hz, bank_channels)
            .map_err(|e| anyhow::anyhow!("[filter] at {initial_rate_hz} Hz: {e}"))?;
        let activation = Activation::new(&settings.activation)
            .map_err(|e| anyhow::anyhow!("[activation]: {e}"))?;
        let mut channel_used = [false; MAX_CHANNELS];
        for &c in &muscle_channel {
            channel_used[c] = true;
        }
        let model =
            ElbowModel::new(&settings.model).map_err(|e| anyhow::anyhow!("[model]: {e}"))?;
        Ok(Self {
            chain_config: settings.chain,
            activation_config: settings.activation,
            bank,
            frame_rows: [[f64::NAN; MAX_CHANNELS]; MAX_SAMPLES_PER_FRAME],
            muscle_channel,
            channel_used,
            mvc: settings.mvc,
            delay: [ExcitationDelay::new(settings.delay_ticks); N_MUSCLES],
            activation: [activation; N_MUSCLES],
            model,
            envelope: [0.0; MAX_CHANNELS],
            faults: [FaultFlags::NONE; MAX_CHANNELS],
            stream_fault: false,
            emg_backlog_since_ns: None,
            frames_lost: 0,
            frame_loss_arrival_ns: None,
            stream_starts: 0,
            stream: None,
            joint_check: JointCheck::new(settings.limits.joint),
            joints: JointHistory::default(),
            emg_arrival_ns: None,
            joint_arrival_ns: None,
            limits: settings.limits,
            latest: None,
        })
    }

    /// Checks a joint state and keeps it for the stream ticks to come: each uses the newest one
    /// stamped at or before its newest EMG sample, so a joint state that arrives early is not
    /// used too soon. `arrival_ns` is when it was received, on the clock [`Pipeline::sample_at`] is
    /// asked with (and the EMG frames' arrivals are given in).
    pub fn push_joint_state(&mut self, joint: &JointState, arrival_ns: u64) {
        let checked = self.joint_check.check(joint, arrival_ns);
        self.joints.push(checked);
        self.joint_arrival_ns = Some(arrival_ns);
    }

    /// Filters every sample of `frame` and runs each stream tick as soon as its last sample is
    /// in, handing each completed tick to `on_tick` (0, 1 or several per frame). `arrival_ns`
    /// is when the frame was received, on the clock [`Pipeline::sample_at`] is asked with.
    pub fn push_frame(
        &mut self,
        frame: &EmgFrame,
        arrival_ns: u64,
        mut on_tick: impl FnMut(&TickOutput),
    ) {
        if frame.n_samples as usize > MAX_SAMPLES_PER_FRAME
            || frame.n_channels as usize > MAX_CHANNELS
        {
            // Past the contract (interfaces.md: at most 32 samples of 16 channels): its samples
            // cannot be placed in time, so the stream ends here, as a fault.
            self.emg_arrival_ns = Some(arrival_ns);
            self.stream = None;
            self.stream_fault = true;
            return;
        }
        let n_samples = frame.samples_in_use();
        if n_samples == 0 {
            return;
        }
        self.emg_arrival_ns = Some(arrival_ns);
        if let Some(missing) = self.stream.map(|s| s.frames_missing_before(frame)) {
            if missing > 0 {
                self.frames_lost += missing;
                self.frame_loss_arrival_ns = Some(arrival_ns);
            }
        }
        self.follow_stream(frame);
        let Some(first_sample) = self.stream.map(|s| s.samples()) else {
            // No stream (a rate the filters cannot be designed for): nothing to filter.
            return;
        };
        // Whole padded rows, so the bank loads its groups in one piece; a mapped channel the
        // frame does not carry is NaN: a fault.
        let carried = frame.channels_in_use().min(self.bank.channels());
        let rows = &mut self.frame_rows[..n_samples];
        for (row, samples) in rows
            .iter_mut()
            .zip(frame.samples.chunks_exact(MAX_CHANNELS))
        {
            *row = [f64::NAN; MAX_CHANNELS];
            for (x, &v) in row.iter_mut().zip(&samples[..carried]) {
                *x = f64::from(v);
            }
        }
        // The whole frame in one call, the bank's fastest use (`ChainBank::process_rows`), then
        // every sample's outputs in turn.
        self.bank.process_rows(rows);
        for s in 0..n_samples {
            let Some(row) = self.bank.row(s) else {
                break;
            };
            let outputs = row.envelopes.iter().zip(row.faults);
            for (c, (&envelope, &faults)) in outputs.enumerate() {
                if self.channel_used[c] {
                    self.envelope[c] = envelope;
                    self.faults[c] |= faults;
                }
            }
            let Some(stream) = self.stream.as_mut() else {
                return;
            };
            if let Some(completed) = stream.count_sample(frame, first_sample) {
                let tick = self.complete_tick(completed);
                on_tick(&tick);
            }
        }
    }

    /// Starts a new stream when this frame does not continue the current one (see
    /// [`Stream::continue_with`]; the stamps may jump by up to the EMG timeout). A new stream
    /// starts from zero filter, activation and model state, exactly like `offline`.
    fn follow_stream(&mut self, frame: &EmgFrame) {
        if let Some(stream) = &mut self.stream {
            if stream.continue_with(frame, self.limits.emg_timeout_ns) {
                return;
            }
        }
        let rate = f64::from(frame.sample_rate_hz);
        let clock = TickClock::new(rate);
        let bank = clock
            .ok()
            .and_then(|_| ChainBank::new(&self.chain_config, rate, self.bank.channels()).ok());
        match (clock, bank) {
            (Ok(clock), Some(bank)) => {
                self.bank = bank;
                self.stream_fault = false;
                self.stream = Some(Stream::start(frame, clock));
                self.stream_starts += 1;
            }
            _ => {
                // A rate the filters cannot be designed for: keep no stream, flag every tick.
                self.stream_fault = true;
                self.stream = None;
            }
        }
        // Both constructors succeeded in `new` with the same configuration.
        if let Ok(a) = Activation::new(&self.activation_config) {
            self.activation = [a; N_MUSCLES];
        }
        self.model.reset();
        self.delay.iter_mut().for_each(ExcitationDelay::reset);
        self.faults = [FaultFlags::NONE; MAX_CHANNELS];
        self.envelope = [0.0; MAX_CHANNELS];
    }

    /// Steps activation and model once for the stream tick whose samples are all filtered.
    fn complete_tick(&mut self, completed: CompletedTick) -> TickOutput {
        let mut bits = 0;
        if completed.since_start_ns < self.limits.warmup_ns {
            bits |= status::WARMUP;
        }
        // The joint state of the tick's newest EMG sample, by the source's own stamps: the
        // stream's time (t0 + j ms, from the sample count) drifts from them with the
        // amplifier's clock, and a lookup on it would take an older joint state.
        let angle_rad = match self.joints.at(completed.emg_t_ns) {
            Some(j) => {
                if j.fault {
                    bits |= status::ANGLE_FAULT;
                }
                if self.is_skewed(Some(j.delay_ns), completed.emg_t_ns) {
                    bits |= status::CLOCK_SKEW;
                }
                j.state.angle_rad
            }
            None => {
                bits |= status::ANGLE_STALE;
                if self.is_skewed(None, completed.emg_t_ns) {
                    bits |= status::CLOCK_SKEW;
                }
                0.0
            }
        };
        let mut excitation = [0.0; N_MUSCLES];
        let mut activation = [0.0; N_MUSCLES];
        let mut fault_channels = 0;
        for m in 0..N_MUSCLES {
            let c = self.muscle_channel[m];
            if !self.faults[c].is_empty() {
                bits |= status::CHANNEL_FAULT;
                fault_channels |= 1 << c;
            }
            excitation[m] = match &self.mvc[m] {
                Some(mvc) => mvc.normalize(self.envelope[c]),
                None => {
                    bits |= status::NOT_NORMALIZED;
                    0.0
                }
            };
            activation[m] = self.activation[m].step(self.delay[m].step(excitation[m]));
        }
        self.faults = [FaultFlags::NONE; MAX_CHANNELS];
        let model = self.model.tick(angle_rad, &activation);
        let out = TickOutput {
            stream_tick: completed.index,
            t_ns: completed.t_ns,
            emg_t_ns: completed.emg_t_ns,
            angle_rad,
            net_torque_nm: model.net_torque_nm,
            flexor_torque_nm: model.flexor_torque_nm,
            extensor_torque_nm: model.extensor_torque_nm,
            status: bits,
            fault_channels,
            excitation,
            activation,
            force_n: model.muscles.map(|m| m.force_n),
        };
        self.latest = Some(out);
        out
    }

    /// Whether the EMG sample stamped `emg_t_ns`, in the frame just received, is on another
    /// clock than the receiver's (stamped after its arrival by more than the bound), or than a
    /// joint state that arrived `joint_delay_ns` after its stamp: on one clock both travel
    /// through the same queues, so their delays agree.
    fn is_skewed(&self, joint_delay_ns: Option<i128>, emg_t_ns: u64) -> bool {
        let Some(arrival_ns) = self.emg_arrival_ns else {
            return false;
        };
        let bound = i128::from(self.limits.max_clock_skew_ns);
        let emg_delay_ns = i128::from(arrival_ns) - i128::from(emg_t_ns);
        emg_delay_ns < -bound
            || joint_delay_ns.is_some_and(|joint| (emg_delay_ns - joint).abs() > bound)
    }

    /// Whether the newest completed tick is at or after `t_ns` (the live loop's tick time): the
    /// EMG up to then is in.
    pub fn has_computed_through(&self, t_ns: u64) -> bool {
        self.latest.is_some_and(|tick| tick.t_ns >= t_ns)
    }

    /// Whether the live loop left EMG waiting in its tick at `now_ns` (its budget used up). A
    /// bursty source's chunk drains within a few ticks; EMG still waiting after the EMG
    /// timeout means the estimate lags its input by more than staleness allows: EMG_OVERFLOW.
    pub fn note_emg_backlog(&mut self, backlog: bool, now_ns: u64) {
        self.emg_backlog_since_ns = match (backlog, self.emg_backlog_since_ns) {
            (false, _) => None,
            (true, None) => Some(now_ns),
            (true, since) => since,
        };
    }

    /// EmgFrames lost so far (gaps in `seq`): dropped by a full queue, or by the source.
    pub fn frames_lost(&self) -> u64 {
        self.frames_lost
    }

    /// Streams started so far: more than one means the source restarted, lost frames or
    /// jumped in rate or stamps.
    pub fn stream_starts(&self) -> u64 {
        self.stream_starts
    }

    /// The newest completed tick, if any.
    pub fn latest(&self) -> Option<&TickOutput> {
        self.latest.as_ref()
    }

    /// The sample a controller receives at `now_ns` for `tick` (the live node passes
    /// [`Pipeline::latest`], `offline` each tick as it completes): staleness at `now_ns` added,
    /// then the one fail-safe rule, [`fail_safe_sample`].
    pub fn sample_at(&self, tick: Option<&TickOutput>, now_ns: u64, out: &mut TorqueSample) {
        fail_safe_sample(
            tick,
            self.staleness_at(now_ns),
            self.limits.torque_limit_nm,
            out,
        );
    }

    /// Staleness bits at `now_ns`, on the clock the arrivals were given in: EMG_STALE when no
    /// EMG frame arrived within the EMG timeout (or none ever, or no tick is complete yet, or the
    /// rate cannot be followed, or a frame broke the contract), ANGLE_STALE likewise for the
    /// joint state; CHANNEL_FAULT while the stream cannot be followed; EMG_OVERFLOW while the
    /// live loop has left EMG waiting for the EMG timeout, and for the EMG timeout after frames
    /// were lost.
    fn staleness_at(&self, now_ns: u64) -> u32 {
        let fresh = |arrival: Option<u64>, timeout_ns| {
            arrival.is_some_and(|t| now_ns.saturating_sub(t) <= timeout_ns)
        };
        let mut bits = 0;
        if !fresh(self.emg_arrival_ns, self.limits.emg_timeout_ns)
            || self.stream.is_none()
            || self.latest.is_none()
        {
            bits |= status::EMG_STALE;
        }
        if self.stream_fault {
            bits |= status::CHANNEL_FAULT;
        }
        let backlog_too_long = self
            .emg_backlog_since_ns
            .is_some_and(|since| now_ns.saturating_sub(since) >= self.limits.emg_timeout_ns);
        if backlog_too_long || fresh(self.frame_loss_arrival_ns, self.limits.emg_timeout_ns) {
            bits |= status::EMG_OVERFLOW;
        }
        if !fresh(self.joint_arrival_ns, self.limits.angle_timeout_ns) {
            bits |= status::ANGLE_STALE;
        }
        bits
    }
}
