//! The hub, the pipeline's frame bus: the newest stage frame, for every output and every
//! client. A latest-value channel: the pipeline publishes, each output (the fan-out to the
//! WebSocket clients, VMC, OSC) reads only the newest frame when it is ready, so a slow one
//! skips frames and never slows the pipeline or the others. A frame is shared, not copied, and
//! encoded once, in each form only when some client asks for it.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Instant;

use bytes::Bytes;
use shared::StageFrame;
use shared::protocol::{encode_frame, frame_to_json};
use tokio::sync::watch;

/// A frame with its encodings, shared by every client.
#[derive(Debug)]
pub struct EncodedFrame {
    /// The frame's sequence number.
    pub seq: u64,
    /// When the hub received it.
    pub published_at: Instant,
    frame: StageFrame,
    binary: OnceLock<Bytes>,
    json: OnceLock<Bytes>,
}

impl EncodedFrame {
    /// The frame.
    pub fn frame(&self) -> &StageFrame {
        &self.frame
    }

    /// The binary encoding, made on first use.
    pub fn binary(&self) -> Bytes {
        self.binary
            .get_or_init(|| Bytes::from(encode_frame(&self.frame)))
            .clone()
    }

    /// The JSON encoding (UTF-8), made on first use.
    pub fn json(&self) -> Bytes {
        self.json
            .get_or_init(|| Bytes::from(frame_to_json(&self.frame)))
            .clone()
    }
}

/// Counters the hub keeps for health checks and metrics.
#[derive(Debug, Default)]
pub struct HubCounters {
    /// Clients connected now.
    pub clients: AtomicUsize,
    /// Frames published since start.
    pub frames_published: AtomicU64,
    /// Frames that some client skipped because it was slow, summed over clients.
    pub frames_skipped: AtomicU64,
}

/// The frame bus between the pipeline and the outputs. Cheap to clone.
#[derive(Clone, Debug)]
pub struct Hub {
    latest: Arc<watch::Sender<Option<Arc<EncodedFrame>>>>,
    counters: Arc<HubCounters>,
}

impl Default for Hub {
    fn default() -> Self {
        Self::new()
    }
}

impl Hub {
    /// A hub with no frame yet.
    pub fn new() -> Self {
        Self {
            latest: Arc::new(watch::Sender::new(None)),
            counters: Arc::default(),
        }
    }

    /// Makes `frame` the latest one; clients that have not sent the previous one skip it.
    pub fn publish(&self, frame: StageFrame) {
        let encoded = EncodedFrame {
            seq: frame.seq,
            published_at: Instant::now(),
            frame,
            binary: OnceLock::new(),
            json: OnceLock::new(),
        };
        self.latest.send_replace(Some(Arc::new(encoded)));
        self.counters
            .frames_published
            .fetch_add(1, Ordering::Relaxed);
    }

    /// A receiver that always sees the newest frame (each output holds one).
    pub fn subscribe(&self) -> watch::Receiver<Option<Arc<EncodedFrame>>> {
        self.latest.subscribe()
    }

    /// The newest frame, if any.
    pub fn latest(&self) -> Option<Arc<EncodedFrame>> {
        self.latest.borrow().clone()
    }

    /// The hub's counters.
    pub fn counters(&self) -> &HubCounters {
        &self.counters
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared::ServerMsg;
    use shared::protocol::Message as _;

    #[tokio::test]
    async fn a_late_reader_sees_only_the_newest_frame() {
        let hub = Hub::new();
        let mut rx = hub.subscribe();
        for seq in 0..100 {
            hub.publish(StageFrame::empty(seq));
        }
        rx.changed().await.ok();
        let latest = rx.borrow_and_update().clone();
        assert_eq!(latest.map(|f| f.seq), Some(99));
        assert!(!rx.has_changed().unwrap_or(true));
    }

    #[test]
    fn encodings_are_made_once_and_decode() {
        let hub = Hub::new();
        hub.publish(StageFrame::empty(7));
        let Some(frame) = hub.latest() else {
            panic!("no frame");
        };
        let a = frame.binary();
        let b = frame.binary();
        assert_eq!(a.as_ptr(), b.as_ptr(), "encoded twice");
        assert_eq!(
            ServerMsg::decode(&a),
            Ok(ServerMsg::Frame(StageFrame::empty(7)))
        );
        assert_eq!(
            ServerMsg::from_json(std::str::from_utf8(&frame.json()).unwrap()),
            Ok(ServerMsg::Frame(StageFrame::empty(7)))
        );
    }
}
