//! The OSC output's task: each newest frame, at most at the show's rate, as the chosen
//! profile's datagrams to one receiver (NI mate: a datagram per message, up to 91 a frame; flat:
//! a bundle per slot). Sends never wait: a datagram the socket cannot take now
//! is counted as an error and the next frame goes out as usual.

use std::sync::Arc;
use std::time::{Duration, Instant};

use shared::show::ShowState;
use tokio::sync::watch;
use tokio::task::JoinHandle;

use super::udp::Sockets;
use super::{FrameBus, OutputCounters, osc};

/// A flat bundle of a performer is about 2.3 kB (76 messages); a buffer for one.
const DATAGRAM_BYTES: usize = 4096;

/// Starts the OSC output: frames from `bus`, settings from `show`, health into `counters`.
pub fn spawn_osc(
    bus: &FrameBus,
    mut show: watch::Receiver<Arc<ShowState>>,
    counters: Arc<OutputCounters>,
    mut shutdown: watch::Receiver<bool>,
) -> JoinHandle<()> {
    let mut frames = bus.subscribe();
    tokio::spawn(async move {
        let mut settings = show.borrow_and_update().outputs.osc.clone();
        counters.set_enabled(settings.enabled);
        let mut sockets = Sockets::default();
        let mut last_sent: Option<Instant> = None;
        let mut second = tokio::time::interval(Duration::from_secs(1));
        let mut sent_this_second = 0u32;
        let mut buffer = Vec::with_capacity(DATAGRAM_BYTES);
        loop {
            tokio::select! {
                _ = shutdown.changed() => return,
                changed = show.changed() => {
                    if changed.is_err() {
                        return;
                    }
                    settings = show.borrow_and_update().outputs.osc.clone();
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
                    let (true, Some(target)) = (settings.enabled, settings.target) else {
                        continue;
                    };
                    let now = Instant::now();
                    // A tenth of a period's slack, so a 30 Hz pipeline is not halved by a
                    // 30 Hz limit.
                    let period = Duration::from_secs_f32(0.9 / f32::from(settings.max_rate_hz.max(1)));
                    if last_sent.is_some_and(|last| now.duration_since(last) < period) {
                        continue;
                    }
                    last_sent = Some(now);
                    for packet in osc::packets(settings.profile, &frame) {
                        buffer.clear();
                        if let Err(err) = rosc::encoder::encode_into(&packet, &mut buffer) {
                            counters.error(format!("cannot encode: {err}"));
                            continue;
                        }
                        match sockets.send(&buffer, target).await {
                            Ok(()) => sent_this_second += 1,
                            Err(why) => counters.error(format!("to {target}: {why}")),
                        }
                    }
                }
            }
        }
    })
}
