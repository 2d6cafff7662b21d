//! The pipeline's newest frame, for every output.

use std::sync::Arc;

use shared::StageFrame;
use tokio::sync::watch;

/// A latest-value channel of stage frames: the pipeline publishes, each output subscribes and
/// sees only the newest frame when it looks. Cheap to clone.
#[derive(Clone, Debug)]
pub struct FrameBus {
    latest: Arc<watch::Sender<Option<Arc<StageFrame>>>>,
}

impl Default for FrameBus {
    fn default() -> Self {
        Self {
            latest: Arc::new(watch::Sender::new(None)),
        }
    }
}

impl FrameBus {
    /// Makes `frame` the newest.
    pub fn publish(&self, frame: StageFrame) {
        self.latest.send_replace(Some(Arc::new(frame)));
    }

    /// A receiver that sees the newest frame.
    pub fn subscribe(&self) -> watch::Receiver<Option<Arc<StageFrame>>> {
        self.latest.subscribe()
    }
}
