//! Why the samples are not VALID, said once per cause in the log (issue 15 #20: a stream held
//! in WARMUP or CHANNEL_FAULT by a hostile publisher logged nothing about why).
//!
//! The 1 kHz thread only ORs what it sees into a few atomics ([`StatusCauses`]); the control
//! plane reads them once a second ([`StatusWatch`]) and turns each cause that appeared into one
//! line, and each that went away into another.

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::Arc;

use super::fail_safe::INVALIDATING;
use crate::messages::{status, status_names};

/// What the 1 kHz thread records for the control plane: lock-free, allocation-free.
#[derive(Debug, Default)]
pub struct StatusCauses {
    /// Every status bit published since the control plane last looked.
    bits_seen: AtomicU32,
    /// Channels with a fault in a tick since the control plane last looked, one bit each.
    fault_channels: AtomicU32,
    /// Streams started so far (a restart after lost frames, a rate or stamp jump).
    stream_starts: AtomicU64,
    /// EmgFrames lost so far (gaps in `seq`).
    frames_lost: AtomicU64,
}

impl StatusCauses {
    /// Records one published sample (1 kHz thread: relaxed atomic ORs and stores).
    pub fn record(&self, status_bits: u32, fault_channels: u32, stream_starts: u64, lost: u64) {
        self.bits_seen.fetch_or(status_bits, Ordering::Relaxed);
        self.fault_channels
            .fetch_or(fault_channels, Ordering::Relaxed);
        self.stream_starts.store(stream_starts, Ordering::Relaxed);
        self.frames_lost.store(lost, Ordering::Relaxed);
    }
}

/// The control plane's side: which causes it has said.
pub struct StatusWatch {
    causes: Arc<StatusCauses>,
    /// The invalidating bits of the previous second.
    said: u32,
    said_channels: u32,
    stream_starts: u64,
    frames_lost: u64,
}

impl StatusWatch {
    pub fn new(causes: Arc<StatusCauses>) -> Self {
        Self {
            causes,
            said: 0,
            said_channels: 0,
            stream_starts: 0,
            frames_lost: 0,
        }
    }

    /// The lines for the causes that appeared or went away since the last call (call once a
    /// second); empty while nothing changed.
    pub fn changes(&mut self) -> Vec<String> {
        let seen =
            self.causes.bits_seen.swap(0, Ordering::Relaxed) & (INVALIDATING | status::VALID);
        let channels = self.causes.fault_channels.swap(0, Ordering::Relaxed);
        let starts = self.causes.stream_starts.load(Ordering::Relaxed);
        let lost = self.causes.frames_lost.load(Ordering::Relaxed);
        let (new_starts, new_lost) = (starts - self.stream_starts, lost - self.frames_lost);
        (self.stream_starts, self.frames_lost) = (starts, lost);

        let mut lines = Vec::new();
        let causes = seen & INVALIDATING;
        for bit in (0..32).map(|k| 1u32 << k).filter(|b| causes & b != 0) {
            let new_channels = bit == status::CHANNEL_FAULT && channels & !self.said_channels != 0;
            if self.said & bit == 0 || new_channels {
                lines.push(format!("VALID clear: {}", explain(bit, channels)));
            }
        }
        // A stream that keeps restarting holds WARMUP for good: say why, each second it happens.
        if new_starts > 1 {
            lines.push(format!(
                "the EMG stream restarted {new_starts} times in a second ({new_lost} frames \
                 lost to gaps in seq; the rest were jumps of rate or stamps): each restart \
                 is WARMUP again"
            ));
        }
        let gone = self.said & !causes;
        if gone != 0 {
            lines.push(format!("no longer set: {}", status_names(gone)));
        }
        self.said = causes;
        self.said_channels = if causes & status::CHANNEL_FAULT != 0 {
            channels
        } else {
            0
        };
        lines
    }
}

/// One cause in words, with the channels for CHANNEL_FAULT.
fn explain(bit: u32, channels: u32) -> String {
    let why = match bit {
        status::EMG_STALE => "no EMG frame within [limits] emg_timeout_ms",
        status::ANGLE_STALE => "no joint state within [limits] angle_timeout_ms",
        status::CHANNEL_FAULT => {
            let list: Vec<String> = (0..32)
                .filter(|c| channels & (1 << c) != 0)
                .map(|c| c.to_string())
                .collect();
            return if list.is_empty() {
                "CHANNEL_FAULT: a frame past the contract, or a rate the filters cannot follow"
                    .to_owned()
            } else {
                format!(
                    "CHANNEL_FAULT on channel {}: NaN/Inf, at the rail or flat",
                    list.join(", ")
                )
            };
        }
        status::NOT_NORMALIZED => "a mapped muscle has no [mvc] value",
        status::WARMUP => "the filters are settling after a stream started",
        status::ANGLE_FAULT => {
            "the joint angle or velocity is non-finite, out of range or too fast"
        }
        status::CLOCK_SKEW => "the joint state or EMG is stamped on another clock",
        status::EMG_OVERFLOW => "EMG arrives faster than it is processed, or frames were lost",
        _ => "",
    };
    format!("{} ({why})", status_names(bit))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn watch() -> (Arc<StatusCauses>, StatusWatch) {
        let causes = Arc::new(StatusCauses::default());
        (causes.clone(), StatusWatch::new(causes))
    }

    #[test]
    fn a_cause_is_said_once_while_it_lasts_and_once_when_it_goes() {
        let (causes, mut watch) = watch();
        causes.record(status::CHANNEL_FAULT, 0b100, 1, 0);
        assert_eq!(
            watch.changes(),
            ["VALID clear: CHANNEL_FAULT on channel 2: NaN/Inf, at the rail or flat"]
        );
        causes.record(status::CHANNEL_FAULT, 0b100, 1, 0);
        assert!(watch.changes().is_empty());
        causes.record(status::CHANNEL_FAULT, 0b1100, 1, 0);
        assert_eq!(watch.changes().len(), 1, "a new channel is said");
        causes.record(status::VALID, 0, 1, 0);
        assert_eq!(watch.changes(), ["no longer set: CHANNEL_FAULT"]);
    }

    #[test]
    fn a_restarting_stream_is_said_with_its_lost_frames() {
        let (causes, mut watch) = watch();
        causes.record(status::WARMUP, 0, 40, 39);
        let lines = watch.changes();
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(lines[1].contains("restarted 40 times") && lines[1].contains("39 frames"));
    }
}
