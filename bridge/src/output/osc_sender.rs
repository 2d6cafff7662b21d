//! The OSC output: each newest frame, at most at the show's rate, as the chosen profile's
//! datagrams to one receiver (NI mate: a datagram per message, up to 91 a frame; flat: a bundle
//! per slot). Sends never wait: a datagram the socket cannot take now is counted as an error
//! and the next frame goes out as usual.

use std::time::{Duration, Instant};

use shared::StageFrame;
use shared::output::OscOutSettings;
use shared::show::ShowState;

use super::task::Output;
use super::udp::OscSender;
use super::{OutputCounters, osc};

/// A flat bundle of a performer is about 2.3 kB (76 messages); a buffer for one.
const DATAGRAM_BYTES: usize = 4096;

/// The OSC output's own state.
#[derive(Debug)]
pub struct OscOut {
    settings: OscOutSettings,
    sender: OscSender,
    last_sent: Option<Instant>,
}

impl Default for OscOut {
    fn default() -> Self {
        Self {
            settings: OscOutSettings::default(),
            sender: OscSender::with_capacity(DATAGRAM_BYTES),
            last_sent: None,
        }
    }
}

impl Output for OscOut {
    type Event = std::convert::Infallible;
    const NAME: &'static str = "OSC";

    async fn configure(&mut self, show: &ShowState, _counters: &OutputCounters) -> bool {
        self.settings = show.outputs.osc.clone();
        self.settings.enabled
    }

    async fn frame(&mut self, frame: &StageFrame, counters: &OutputCounters) -> u32 {
        let Some(target) = self.settings.target else {
            return 0;
        };
        let now = Instant::now();
        // A tenth of a period's slack, so a 30 Hz pipeline is not halved by a 30 Hz limit.
        let period = Duration::from_secs_f32(0.9 / f32::from(self.settings.max_rate_hz.max(1)));
        if self
            .last_sent
            .is_some_and(|last| now.duration_since(last) < period)
        {
            return 0;
        }
        self.last_sent = Some(now);
        let mut sent = 0;
        for packet in osc::packets(self.settings.profile, frame) {
            match self.sender.send(&packet, target).await {
                Ok(()) => sent += 1,
                Err(why) => counters.error(format!("to {target}: {why}")),
            }
        }
        sent
    }
}
