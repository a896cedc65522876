//! What the page receives over its WebSocket, as JSON text made once for every client: a
//! `hello` on connecting (muscles, channels, the status bits' names), then a `point` per
//! 10 ms ([`Decimator`]) and a `quality` table every quarter second.

use nms_core::Muscle;
use serde::Serialize;
use tokio::sync::broadcast;
use tokio_tungstenite::tungstenite::Utf8Bytes;

use super::channel_watch::{ChannelRow, ChannelWatch};
use super::decimation::{Decimator, Point, SAMPLES_PER_POINT};
use crate::messages::{status_names, EmgFrame, TorqueSample, MAX_CHANNELS};

/// Points between two quality tables: 250 ms.
const POINTS_PER_QUALITY: usize = 25;

/// Messages queued for the clients: 2.5 s of points. A client further behind is slow and is
/// dropped (the broadcast reports it as lagged), so memory stays bounded whatever a client does.
pub const QUEUED_MESSAGES: usize = 256;

/// The decimator, the channels and the sender every client subscribes to.
pub struct PageFeed {
    decimator: Decimator,
    watch: ChannelWatch,
    /// Per channel, the MVC (volts) of the first muscle it drives, for the MVC ratio.
    channel_mvc: [Option<f64>; MAX_CHANNELS],
    points: usize,
    sender: broadcast::Sender<Utf8Bytes>,
    hello: Utf8Bytes,
}

#[derive(Serialize)]
struct Hello<'a> {
    r#type: &'static str,
    muscles: Vec<&'static str>,
    /// Muscles driven by each channel, by index.
    channel_muscles: Vec<Vec<&'static str>>,
    /// `[bit, name]` of every named status bit, from `elbow_msgs::status_names`.
    status_bits: Vec<(u32, String)>,
    window_s: f64,
    point_hz: f64,
    torque_service: &'a str,
}

#[derive(Serialize)]
struct PointJson {
    r#type: &'static str,
    seq: u64,
    t_s: f64,
    net_nm: f64,
    flexor_nm: f64,
    extensor_nm: f64,
    angle_deg: f64,
    status: u32,
    status_any: u32,
    activations: Vec<f32>,
    envelopes_v: Vec<f64>,
    faulted_channels: Vec<usize>,
}

#[derive(Serialize)]
struct QualityRowJson {
    #[serde(flatten)]
    row: ChannelRow,
    mvc_ratio: Option<f64>,
}

#[derive(Serialize)]
struct QualityJson {
    r#type: &'static str,
    channels: Vec<QualityRowJson>,
}

impl PageFeed {
    /// `channel_of_muscle` and `mvc_of_muscle` in the interface's muscle order (an MVC of 0:
    /// never measured).
    pub fn new(
        chain: emg_filter::ChainConfig,
        channel_of_muscle: [usize; nms_core::N_MUSCLES],
        mvc_of_muscle: [f64; nms_core::N_MUSCLES],
        torque_service: &str,
    ) -> Self {
        let mut channel_muscles = vec![Vec::new(); MAX_CHANNELS];
        let mut channel_mvc = [None; MAX_CHANNELS];
        for (m, muscle) in Muscle::ALL.iter().enumerate() {
            let c = channel_of_muscle[m].min(MAX_CHANNELS - 1);
            channel_muscles[c].push(muscle.name());
            if channel_mvc[c].is_none() && mvc_of_muscle[m] > 0.0 {
                channel_mvc[c] = Some(mvc_of_muscle[m]);
            }
        }
        let hello = Hello {
            r#type: "hello",
            muscles: Muscle::ALL.iter().map(|m| m.name()).collect(),
            channel_muscles,
            status_bits: (0..32)
                .map(|k| 1u32 << k)
                .map(|bit| (bit, status_names(bit)))
                .filter(|(_, name)| name != "-")
                .collect(),
            window_s: 10.0,
            point_hz: 1000.0 / SAMPLES_PER_POINT as f64,
            torque_service,
        };
        let (sender, _) = broadcast::channel(QUEUED_MESSAGES);
        Self {
            decimator: Decimator::default(),
            watch: ChannelWatch::new(chain),
            channel_mvc,
            points: 0,
            sender,
            hello: to_text(&hello),
        }
    }

    /// What a new client subscribes to, and the hello it is sent first.
    pub fn subscription(&self) -> (broadcast::Sender<Utf8Bytes>, Utf8Bytes) {
        (self.sender.clone(), self.hello.clone())
    }

    /// The newest envelope of every channel, volts.
    pub fn envelopes(&self) -> Vec<f64> {
        self.watch.envelopes()
    }

    pub fn emg(&mut self, frame: &EmgFrame) {
        self.watch.push(frame);
    }

    pub fn torque(&mut self, sample: &TorqueSample) {
        let Some(point) = self.decimator.push(sample) else {
            return;
        };
        // No client connected is no error: the message is simply not kept.
        let _ = self.sender.send(to_text(&self.point_json(&point)));
        self.points += 1;
        if self.points.is_multiple_of(POINTS_PER_QUALITY) {
            let _ = self.sender.send(to_text(&self.quality_json()));
        }
    }

    fn point_json(&self, point: &Point) -> PointJson {
        let s = &point.last;
        PointJson {
            r#type: "point",
            seq: s.seq,
            t_s: s.t_ns as f64 * 1e-9,
            net_nm: s.torque_nm,
            flexor_nm: s.flexor_nm,
            extensor_nm: s.extensor_nm,
            angle_deg: s.angle_rad.to_degrees(),
            status: s.status,
            status_any: point.status_any,
            activations: s.activation[..s.muscles_in_use()].to_vec(),
            envelopes_v: self.envelopes(),
            faulted_channels: self.watch.recently_faulted(),
        }
    }

    fn quality_json(&self) -> QualityJson {
        QualityJson {
            r#type: "quality",
            channels: self
                .watch
                .rows()
                .into_iter()
                .map(|row| QualityRowJson {
                    mvc_ratio: self.channel_mvc[row.channel].map(|mvc| row.envelope_v / mvc),
                    row,
                })
                .collect(),
        }
    }
}

fn to_text(message: &impl Serialize) -> Utf8Bytes {
    // Numbers, fixed names and service names only: serialising cannot fail.
    serde_json::to_string(message).unwrap_or_default().into()
}
