//! The hub: every client gets the latest frame. A frame is encoded once, in each form only when
//! some client asks for it; a slow client skips frames and never queues them.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Instant;

use axum::body::Bytes;
use axum::extract::ws::Utf8Bytes;
use shared::protocol::Message as _;
use shared::{ServerMsg, StageFrame};
use tokio::sync::watch;

/// A frame with its encodings, shared by every client.
#[derive(Debug)]
pub struct EncodedFrame {
    /// The frame's sequence number.
    pub seq: u64,
    /// When the hub received it.
    pub published_at: Instant,
    frame: ServerMsg,
    binary: OnceLock<Bytes>,
    json: OnceLock<Utf8Bytes>,
}

impl EncodedFrame {
    /// The binary encoding, made on first use.
    pub fn binary(&self) -> Bytes {
        self.binary
            .get_or_init(|| Bytes::from(self.frame.encode()))
            .clone()
    }

    /// The JSON encoding, made on first use.
    pub fn json(&self) -> Utf8Bytes {
        self.json
            .get_or_init(|| Utf8Bytes::from(self.frame.to_json()))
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

/// The fan-out point between the pipeline and the clients. Cheap to clone.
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
            frame: ServerMsg::Frame(frame),
            binary: OnceLock::new(),
            json: OnceLock::new(),
        };
        self.latest.send_replace(Some(Arc::new(encoded)));
        self.counters
            .frames_published
            .fetch_add(1, Ordering::Relaxed);
    }

    /// A receiver that always sees the newest frame.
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
            ServerMsg::from_json(frame.json().as_str()),
            Ok(ServerMsg::Frame(StageFrame::empty(7)))
        );
    }
}
