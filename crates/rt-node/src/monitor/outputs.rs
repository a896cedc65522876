//! Where the monitor's data goes: every torque sample to the UDP stream as it is, the page's
//! feed and the Foxglove channels as each asks. The sources (live or a file) call only this.

use crate::messages::{EmgFrame, TorqueSample};

use super::decimation::SAMPLES_PER_POINT;
use super::foxglove::FoxgloveChannels;
use super::page_feed::PageFeed;
use super::udp::UdpStream;

/// The outputs the command line asked for.
#[derive(Default)]
pub struct Outputs {
    pub udp: Option<UdpStream>,
    pub page: Option<PageFeed>,
    pub foxglove: Option<FoxgloveChannels>,
}

impl Outputs {
    /// One EMG frame from the source.
    pub fn emg(&mut self, frame: &EmgFrame) {
        if let Some(page) = &mut self.page {
            page.emg(frame);
        }
    }

    /// One torque sample from the source.
    pub fn torque(&mut self, sample: &TorqueSample) {
        if let Some(udp) = &mut self.udp {
            udp.send(sample);
        }
        if let Some(page) = &mut self.page {
            page.torque(sample);
        }
        if let Some(foxglove) = &mut self.foxglove {
            foxglove.torque(sample);
            // The envelopes at the page's rate: they change far slower than 1 kHz.
            if let (Some(page), true) = (
                &self.page,
                sample.seq.is_multiple_of(SAMPLES_PER_POINT as u64),
            ) {
                foxglove.envelopes(sample.seq, &page.envelopes());
            }
        }
    }
}
