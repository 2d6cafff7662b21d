//! The VMC output: each newest frame, each slot with a receiver, one bundle, at most at the
//! show's rate. Sends never wait: a datagram the socket cannot take now is counted as an error
//! and the next frame goes out as usual.

use std::time::{Duration, Instant};

use shared::output::VmcSettings;
use shared::show::ShowState;
use shared::{SLOT_COUNT, StageFrame};

use super::task::Output;
use super::udp::OscSender;
use super::{OutputCounters, vmc};

/// The largest bundle we send is about 1.7 kB (19 bones); a buffer for one.
const BUNDLE_BYTES: usize = 4096;

/// The VMC output's own state.
#[derive(Debug)]
pub struct VmcOut {
    started: Instant,
    settings: VmcSettings,
    sender: OscSender,
    last_sent: [Option<Instant>; SLOT_COUNT],
}

impl Default for VmcOut {
    fn default() -> Self {
        Self {
            started: Instant::now(),
            settings: VmcSettings::default(),
            sender: OscSender::with_capacity(BUNDLE_BYTES),
            last_sent: [None; SLOT_COUNT],
        }
    }
}

impl Output for VmcOut {
    type Event = std::convert::Infallible;
    const NAME: &'static str = "VMC";

    async fn configure(&mut self, show: &ShowState, _counters: &OutputCounters) -> bool {
        self.settings = show.outputs.vmc.clone();
        self.settings.enabled
    }

    async fn frame(&mut self, frame: &StageFrame, counters: &OutputCounters) -> u32 {
        let now = Instant::now();
        let time_s = self.started.elapsed().as_secs_f32();
        let mut sent = 0;
        for (slot, target) in self.settings.targets.iter().enumerate() {
            let (Some(target), Some(slot_frame)) = (target, frame.slots.get(slot)) else {
                continue;
            };
            if !due(self.last_sent[slot], now, &self.settings) {
                continue;
            }
            self.last_sent[slot] = Some(now);
            let bundle = vmc::bundle(slot_frame, time_s);
            match self.sender.send(&bundle, *target).await {
                Ok(()) => sent += 1,
                Err(why) => counters.error(format!("slot {} to {target}: {why}", slot + 1)),
            }
        }
        sent
    }
}

/// Whether a slot's next bundle may go out `now` at the settings' rate (a tenth of a period's
/// slack, so a 30 Hz pipeline is not halved by a 30 Hz limit).
fn due(last: Option<Instant>, now: Instant, settings: &VmcSettings) -> bool {
    let period = Duration::from_secs_f32(0.9 / f32::from(settings.max_rate_hz.max(1)));
    last.is_none_or(|last| now.duration_since(last) >= period)
}
