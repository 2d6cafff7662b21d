//! The VMC output's task: each newest frame, each slot with a receiver, one bundle, at most at
//! the show's rate. Sends never wait: a datagram the socket cannot take now is counted as an
//! error and the next frame goes out as usual.

use std::sync::Arc;
use std::time::{Duration, Instant};

use shared::SLOT_COUNT;
use shared::output::VmcSettings;
use shared::show::ShowState;
use tokio::sync::watch;
use tokio::task::JoinHandle;

use super::udp::Sockets;
use super::{FrameBus, OutputCounters, vmc};

/// The largest bundle we send is about 1.7 kB (19 bones); a buffer for one.
const BUNDLE_BYTES: usize = 4096;

/// Starts the VMC output: frames from `bus`, settings from `show`, health into `counters`.
pub fn spawn_vmc(
    bus: &FrameBus,
    mut show: watch::Receiver<Arc<ShowState>>,
    counters: Arc<OutputCounters>,
    mut shutdown: watch::Receiver<bool>,
) -> JoinHandle<()> {
    let mut frames = bus.subscribe();
    tokio::spawn(async move {
        let started = Instant::now();
        let mut settings = show.borrow_and_update().outputs.vmc.clone();
        counters.set_enabled(settings.enabled);
        let mut sockets = Sockets::default();
        let mut last_sent: [Option<Instant>; SLOT_COUNT] = [None; SLOT_COUNT];
        let mut second = tokio::time::interval(Duration::from_secs(1));
        let mut sent_this_second = 0u32;
        let mut buffer = Vec::with_capacity(BUNDLE_BYTES);
        loop {
            tokio::select! {
                _ = shutdown.changed() => return,
                changed = show.changed() => {
                    if changed.is_err() {
                        return;
                    }
                    settings = show.borrow_and_update().outputs.vmc.clone();
                    counters.set_enabled(settings.enabled);
                }
                _ = second.tick() => {
                    counters.set_packets_per_s(sent_this_second);
                    sent_this_second = 0;
                }
                changed = frames.changed() => {
                    if changed.is_err() {
                        return; // The pipeline is gone.
                    }
                    let Some(frame) = frames.borrow_and_update().clone() else { continue };
                    if !settings.enabled {
                        continue;
                    }
                    let now = Instant::now();
                    let time_s = started.elapsed().as_secs_f32();
                    for (slot, target) in settings.targets.iter().enumerate() {
                        let (Some(target), Some(slot_frame)) = (target, frame.slots.get(slot)) else {
                            continue;
                        };
                        if !due(last_sent[slot], now, &settings) {
                            continue;
                        }
                        last_sent[slot] = Some(now);
                        buffer.clear();
                        if let Err(err) =
                            rosc::encoder::encode_into(&vmc::bundle(slot_frame, time_s), &mut buffer)
                        {
                            counters.error(format!("slot {}: cannot encode: {err}", slot + 1));
                            continue;
                        }
                        match sockets.send(&buffer, *target).await {
                            Ok(()) => sent_this_second += 1,
                            Err(why) => counters.error(format!("slot {} to {target}: {why}", slot + 1)),
                        }
                    }
                }
            }
        }
    })
}

/// Whether a slot's next bundle may go out `now` at the settings' rate (a tenth of a period's
/// slack, so a 30 Hz pipeline is not halved by a 30 Hz limit).
fn due(last: Option<Instant>, now: Instant, settings: &VmcSettings) -> bool {
    let period = Duration::from_secs_f32(0.9 / f32::from(settings.max_rate_hz.max(1)));
    last.is_none_or(|last| now.duration_since(last) >= period)
}
