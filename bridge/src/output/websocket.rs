//! The stage's WebSocket stream as an output: each newest frame into the hub, which encodes it
//! once per format for the fan-out and the sessions.

use tokio::sync::watch;
use tokio::task::JoinHandle;

use super::FrameBus;
use crate::hub::Hub;

/// Feeds `hub` from `bus` until `shutdown`.
pub fn spawn(bus: &FrameBus, hub: Hub, mut shutdown: watch::Receiver<bool>) -> JoinHandle<()> {
    let mut frames = bus.subscribe();
    tokio::spawn(async move {
        loop {
            tokio::select! {
                _ = shutdown.changed() => return,
                changed = frames.changed() => {
                    if changed.is_err() {
                        return; // The pipeline is gone.
                    }
                    let frame = frames.borrow_and_update().clone();
                    if let Some(frame) = frame {
                        hub.publish(shared::StageFrame::clone(&frame));
                    }
                }
            }
        }
    })
}
