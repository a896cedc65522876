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
//! publication time from when inputs last *arrived* (see [`Pipeline::status_at`]), so it holds
//! whatever clock the source stamps its samples with.
//!
//! `Pipeline::new` designs every filter and allocates everything; nothing after it allocates,
//! locks or fails: faults become status bits.

use emg_filter::activation::{MAX_DELAY_TICKS, TICK_S};
use emg_filter::{
    Activation, ActivationConfig, ChainBank, ChainConfig, FaultFlags, FirstOrderParams,
    LloydBesierParams, MvcNormalizer, TickClock,
};
use nms_core::{ElbowModel, ModelConfig, Muscle, N_MUSCLES};

use crate::calibrate::envelope::chain_config;
use crate::calibrate::params::scaled_muscles;
use crate::config::{ActivationModelKind, Config, PresetName};
use crate::ipc::ServiceSettings;
use crate::messages::{
    status, EmgFrame, JointState, TorqueSample, MAX_CHANNELS, MAX_SAMPLES_PER_FRAME,
};
use crate::presets::model_config;

const NS_PER_MS: u64 = 1_000_000;

/// The result of one stream tick, before the fail-safe policy of [`TickOutput::to_sample`].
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
    /// joint state yet). Staleness at publication time is added by [`Pipeline::status_at`].
    pub status: u32,
    /// Normalised envelope u per muscle, before the activation mapping.
    pub excitation: [f64; N_MUSCLES],
    pub activation: [f64; N_MUSCLES],
    pub force_n: [f64; N_MUSCLES],
}

impl TickOutput {
    /// The published sample under the fail-safe policy of `interfaces.md`: torque clamped to
    /// ±`torque_limit_nm` (CLAMPED); VALID unless a stale, fault, normalisation or warm-up bit is
    /// set; torques 0.0 when VALID is clear. Activations and forces always carry the estimate.
    pub fn to_sample(&self, extra_status: u32, torque_limit_nm: f64, out: &mut TorqueSample) {
        let mut bits = self.status | extra_status;
        let mut torque = self.net_torque_nm;
        if torque.abs() > torque_limit_nm {
            torque = torque_limit_nm.copysign(torque);
            bits |= status::CLAMPED;
        }
        const INVALIDATING: u32 = status::EMG_STALE
            | status::ANGLE_STALE
            | status::CHANNEL_FAULT
            | status::NOT_NORMALIZED
            | status::WARMUP;
        let valid = bits & INVALIDATING == 0;
        if valid {
            bits |= status::VALID;
            out.torque_nm = torque;
            out.flexor_nm = self.flexor_torque_nm;
            out.extensor_nm = self.extensor_torque_nm;
        } else {
            out.torque_nm = 0.0;
            out.flexor_nm = 0.0;
            out.extensor_nm = 0.0;
        }
        out.status = bits;
        out.emg_t_ns = self.emg_t_ns;
        out.angle_rad = self.angle_rad;
        out.n_muscles = N_MUSCLES as u32;
        for m in 0..N_MUSCLES {
            out.activation[m] = self.activation[m] as f32;
            out.force_n[m] = self.force_n[m] as f32;
        }
    }
}

/// The EMG stream being followed: its time base and where in it we are.
#[derive(Debug, Clone, Copy)]
struct Stream {
    t0_ns: u64,
    clock: TickClock,
    /// Samples filtered so far.
    samples: u64,
    /// The next tick to complete.
    next_tick: u64,
    /// The source's stamp of the newest sample filtered, ns.
    newest_sample_ns: u64,
    /// `seq` of the newest frame: a gap means frames were lost, and the stream restarts.
    last_frame_seq: u64,
}

/// The last joint states, oldest first, in a fixed ring.
#[derive(Debug, Clone, Copy)]
struct JointHistory {
    ring: [JointState; JOINT_HISTORY],
    len: usize,
    /// Index of the oldest entry.
    start: usize,
}

/// Joint states kept: every one the node's input queue can hold, plus 16 for a source running
/// 16 ms ahead of the EMG. After a stall the loop drains all waiting joint states before the
/// EMG frames that waited with them, so the EMG ticks from the start of the stall must still
/// find the joint states stamped at their own time, not the oldest of the newest few.
const JOINT_HISTORY: usize = ServiceSettings::JOINT_STATE.subscriber_max_buffer_size + 16;

impl Default for JointHistory {
    fn default() -> Self {
        Self {
            ring: [JointState::default(); JOINT_HISTORY],
            len: 0,
            start: 0,
        }
    }
}

impl JointHistory {
    fn push(&mut self, joint: JointState) {
        if self.len == JOINT_HISTORY {
            self.ring[self.start] = joint;
            self.start = (self.start + 1) % JOINT_HISTORY;
        } else {
            self.ring[(self.start + self.len) % JOINT_HISTORY] = joint;
            self.len += 1;
        }
    }

    fn iter(&self) -> impl DoubleEndedIterator<Item = &JointState> {
        (0..self.len).map(move |k| &self.ring[(self.start + k) % JOINT_HISTORY])
    }

    /// The newest state stamped at or before `t_ns`, else the oldest one kept.
    fn at(&self, t_ns: u64) -> Option<&JointState> {
        self.iter()
            .rev()
            .find(|j| j.t_ns <= t_ns)
            .or_else(|| self.iter().next())
    }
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
    /// Faults raised at a sample-rate change that the design cannot follow.
    design_failed: bool,
    stream: Option<Stream>,
    joints: JointHistory,
    /// When EMG and joint states last arrived (the receiver's clock), ns.
    emg_arrival_ns: Option<u64>,
    joint_arrival_ns: Option<u64>,
    warmup_ns: u64,
    emg_timeout_ns: u64,
    angle_timeout_ns: u64,
    torque_limit_nm: f64,
    latest: Option<TickOutput>,
}

impl Pipeline {
    /// Designs the filters for `initial_rate_hz` (a stream at another rate redesigns them) and
    /// builds the model. Every configuration error surfaces here, with the key at fault.
    pub fn new(config: &Config, initial_rate_hz: f64) -> anyhow::Result<Self> {
        let chain_config = chain_config(&config.filter)?;
        let muscle_channel = config.channels.to_array().map(|c| c as usize);
        // Channels above the highest mapped one are not filtered (checked below).
        let bank_channels = muscle_channel
            .iter()
            .max()
            .map_or(1, |&c| (c + 1).min(MAX_CHANNELS));
        let bank = ChainBank::new(&chain_config, initial_rate_hz, bank_channels)
            .map_err(|e| anyhow::anyhow!("[filter] at {initial_rate_hz} Hz: {e}"))?;
        let activation_config = activation_config(config);
        let activation = Activation::new(&activation_config)
            .map_err(|e| anyhow::anyhow!("[activation]: {e}"))?;
        let mut channel_used = [false; MAX_CHANNELS];
        for (m, &c) in muscle_channel.iter().enumerate() {
            anyhow::ensure!(
                c < MAX_CHANNELS,
                "[channels] {} = {c}: channels are 0..{}",
                Muscle::ALL[m].name(),
                MAX_CHANNELS - 1
            );
            channel_used[c] = true;
        }
        let mvc_values = config.mvc.to_array();
        let mut mvc = [None; N_MUSCLES];
        for m in 0..N_MUSCLES {
            // 0 (or less) marks a muscle whose MVC was never measured.
            if mvc_values[m] > 0.0 {
                mvc[m] = Some(
                    MvcNormalizer::new(mvc_values[m])
                        .map_err(|e| anyhow::anyhow!("[mvc] {}: {e}", Muscle::ALL[m].name()))?,
                );
            }
        }
        let model = ElbowModel::new(&subject_model_config(config)?)
            .map_err(|e| anyhow::anyhow!("[model]: {e}"))?;
        let ms = |v: f64| (v * NS_PER_MS as f64).round() as u64;
        anyhow::ensure!(
            config.limits.torque_limit_nm > 0.0,
            "[limits] torque_limit_nm = {}: must be positive",
            config.limits.torque_limit_nm
        );
        Ok(Self {
            chain_config,
            activation_config,
            bank,
            frame_rows: [[f64::NAN; MAX_CHANNELS]; MAX_SAMPLES_PER_FRAME],
            muscle_channel,
            channel_used,
            mvc,
            delay: [ExcitationDelay::new(config.activation.delay_ms)?; N_MUSCLES],
            activation: [activation; N_MUSCLES],
            model,
            envelope: [0.0; MAX_CHANNELS],
            faults: [FaultFlags::NONE; MAX_CHANNELS],
            design_failed: false,
            stream: None,
            joints: JointHistory::default(),
            emg_arrival_ns: None,
            joint_arrival_ns: None,
            warmup_ns: ms(config.limits.warmup_ms),
            emg_timeout_ns: ms(config.limits.emg_timeout_ms),
            angle_timeout_ns: ms(config.limits.angle_timeout_ms),
            torque_limit_nm: config.limits.torque_limit_nm,
            latest: None,
        })
    }

    /// The bound the published torque is clamped to, N·m.
    pub fn torque_limit_nm(&self) -> f64 {
        self.torque_limit_nm
    }

    /// Keeps a joint state for the stream ticks to come: each uses the newest one stamped at or
    /// before its own time, so a joint state that arrives early is not used too soon.
    /// `arrival_ns` is when it was received, on the clock [`Pipeline::status_at`] is asked with.
    pub fn push_joint_state(&mut self, joint: &JointState, arrival_ns: u64) {
        self.joints.push(*joint);
        self.joint_arrival_ns = Some(arrival_ns);
    }

    /// Filters every sample of `frame` and runs each stream tick as soon as its last sample is
    /// in, handing each completed tick to `on_tick` (0, 1 or several per frame). `arrival_ns`
    /// is when the frame was received, on the clock [`Pipeline::status_at`] is asked with.
    pub fn push_frame(
        &mut self,
        frame: &EmgFrame,
        arrival_ns: u64,
        mut on_tick: impl FnMut(&TickOutput),
    ) {
        let n_samples = frame.samples_in_use();
        if n_samples == 0 {
            return;
        }
        self.emg_arrival_ns = Some(arrival_ns);
        self.follow_stream(frame);
        let Some(first_sample) = self.stream.map(|s| s.samples) else {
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
            // The source's own stamp: the frame's time plus the sample's offset in the frame.
            stream.newest_sample_ns = frame.t_ns
                + (stream.clock.sample_time_ns(stream.samples)
                    - stream.clock.sample_time_ns(first_sample));
            stream.samples += 1;
            if stream.samples == stream.clock.samples_through_tick(stream.next_tick) {
                let tick = self.complete_tick();
                on_tick(&tick);
            }
        }
    }

    /// Starts a new stream when this frame does not continue the current one: the first frame,
    /// a new rate, a gap in `seq` (frames lost: the sample count no longer tells the time), or a
    /// jump of its stamp by more than the EMG timeout from the newest sample (a restarted source). A new stream starts from zero filter, activation and model state,
    /// exactly like `offline`. Within a stream, sample times follow from t0 and the rate, so
    /// jitter in the stamps changes nothing.
    fn follow_stream(&mut self, frame: &EmgFrame) {
        let rate = f64::from(frame.sample_rate_hz);
        if let Some(stream) = &mut self.stream {
            let continues = stream.clock.sample_rate_hz() == rate
                && frame.seq == stream.last_frame_seq.wrapping_add(1)
                && frame.t_ns.abs_diff(stream.newest_sample_ns) <= self.emg_timeout_ns;
            if continues {
                stream.last_frame_seq = frame.seq;
                return;
            }
        }
        let clock = TickClock::new(rate);
        let bank = clock
            .ok()
            .and_then(|_| ChainBank::new(&self.chain_config, rate, self.bank.channels()).ok());
        match (clock, bank) {
            (Ok(clock), Some(bank)) => {
                self.bank = bank;
                self.design_failed = false;
                self.stream = Some(Stream {
                    t0_ns: frame.t_ns,
                    clock,
                    samples: 0,
                    next_tick: 0,
                    newest_sample_ns: frame.t_ns,
                    last_frame_seq: frame.seq,
                });
            }
            _ => {
                // A rate the filters cannot be designed for: keep no stream, flag every tick.
                self.design_failed = true;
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
    fn complete_tick(&mut self) -> TickOutput {
        let stream = self.stream.as_mut().expect("called only with a stream");
        let tick_t_ns = stream.t0_ns + stream.next_tick * NS_PER_MS;
        let emg_t_ns = stream.newest_sample_ns;
        let stream_tick = stream.next_tick;
        stream.next_tick += 1;

        let mut bits = 0;
        if tick_t_ns - stream.t0_ns < self.warmup_ns {
            bits |= status::WARMUP;
        }
        let angle_rad = match self.joints.at(tick_t_ns) {
            Some(j) => j.angle_rad,
            None => {
                bits |= status::ANGLE_STALE;
                0.0
            }
        };
        let mut excitation = [0.0; N_MUSCLES];
        let mut activation = [0.0; N_MUSCLES];
        for m in 0..N_MUSCLES {
            let c = self.muscle_channel[m];
            if !self.faults[c].is_empty() {
                bits |= status::CHANNEL_FAULT;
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
            stream_tick,
            t_ns: tick_t_ns,
            emg_t_ns,
            angle_rad,
            net_torque_nm: model.net_torque_nm,
            flexor_torque_nm: model.flexor_torque_nm,
            extensor_torque_nm: model.extensor_torque_nm,
            status: bits,
            excitation,
            activation,
            force_n: model.muscles.map(|m| m.force_n),
        };
        self.latest = Some(out);
        out
    }

    /// The newest completed tick, if any.
    pub fn latest(&self) -> Option<&TickOutput> {
        self.latest.as_ref()
    }

    /// Staleness bits at `now_ns`, on the clock the arrivals were given in: EMG_STALE when no
    /// EMG frame arrived within the EMG timeout (or none ever, or no tick is complete yet, or the
    /// rate cannot be followed), ANGLE_STALE likewise for the joint state.
    pub fn status_at(&self, now_ns: u64) -> u32 {
        let fresh = |arrival: Option<u64>, timeout_ns| {
            arrival.is_some_and(|t| now_ns.saturating_sub(t) <= timeout_ns)
        };
        let mut bits = 0;
        if !fresh(self.emg_arrival_ns, self.emg_timeout_ns)
            || self.stream.is_none()
            || self.latest.is_none()
        {
            bits |= status::EMG_STALE;
        }
        if self.design_failed {
            bits |= status::CHANNEL_FAULT;
        }
        if !fresh(self.joint_arrival_ns, self.angle_timeout_ns) {
            bits |= status::ANGLE_STALE;
        }
        bits
    }
}

/// The model configuration of `[model]` with the `[subject]` scale factors applied (the
/// `tendon` key applies to arm26 only; paper and double keep the paper's rigid tendon).
pub fn subject_model_config(config: &Config) -> anyhow::Result<ModelConfig> {
    let tendon = (config.model.preset == PresetName::Arm26).then_some(config.model.tendon);
    let mut model = model_config(config.model.preset, tendon)?;
    model.muscles = scaled_muscles(&model.muscles, config);
    Ok(model)
}

/// The electromechanical delay `[activation] delay_ms`: a transport delay of whole ticks on the
/// excitation u, before every activation model, starting from zeros (as the calibration fits it).
#[derive(Debug, Clone, Copy)]
struct ExcitationDelay {
    ring: [f64; MAX_DELAY_TICKS + 1],
    delay_ticks: usize,
    head: usize,
}

impl ExcitationDelay {
    fn new(delay_ms: f64) -> anyhow::Result<Self> {
        let ticks = (delay_ms / 1000.0 / TICK_S).round();
        anyhow::ensure!(
            (0.0..=MAX_DELAY_TICKS as f64).contains(&ticks),
            "[activation] delay_ms = {delay_ms}: must be within 0..={MAX_DELAY_TICKS} ms"
        );
        Ok(Self {
            ring: [0.0; MAX_DELAY_TICKS + 1],
            delay_ticks: ticks as usize,
            head: 0,
        })
    }

    /// Pushes this tick's u and returns the one from `delay_ticks` ticks ago.
    fn step(&mut self, u: f64) -> f64 {
        self.ring[self.head] = u;
        let len = self.ring.len();
        let out = self.ring[(self.head + len - self.delay_ticks) % len];
        self.head = (self.head + 1) % len;
        out
    }

    fn reset(&mut self) {
        self.ring = [0.0; MAX_DELAY_TICKS + 1];
        self.head = 0;
    }
}

fn activation_config(config: &Config) -> ActivationConfig {
    let a = &config.activation;
    match a.model {
        ActivationModelKind::Paper => ActivationConfig::Paper { shape_a: a.shape_a },
        ActivationModelKind::FirstOrder => ActivationConfig::FirstOrder(FirstOrderParams {
            activation_time_constant: a.tau_act_s,
            deactivation_time_constant: a.tau_deact_s,
            ..FirstOrderParams::default()
        }),
        // The delay is applied before every model alike (see `ExcitationDelay`).
        ActivationModelKind::LloydBesier => ActivationConfig::LloydBesier(LloydBesierParams {
            gamma1: a.gamma1,
            gamma2: a.gamma2,
            delay_s: 0.0,
            shape_a: a.shape_a,
        }),
    }
}
