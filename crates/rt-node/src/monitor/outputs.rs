//! Where the monitor's data goes: every torque sample to the UDP stream as it is, the page's
//! feed and the Foxglove channels as each asks. The sources (live or a file) call only this.

use crate::messages::{EmgFrame, TorqueSample};

use super::page_feed::PageFeed;
use super::udp::UdpStream;

/// The outputs the command line asked for.
#[derive(Default)]
pub struct Outputs {
    pub udp: Option<UdpStream>,
    pub page: Option<PageFeed>,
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
    }
}
