//! From camera pages' sessions to the camera source's thread: the newest pose of each connected
//! camera (a latest-value slot each: a slow source skips pictures, it never queues them), the
//! cameras' mount, and a wake-up when something new arrives.

use std::collections::BTreeMap;
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::{Duration, Instant};

use shared::camera::{CameraMount, CameraPose};

/// Cameras that may feed at once: one performer each, six slots.
pub const MAX_CAMERAS: usize = 6;
/// The most pictures [`CameraFeeds::collect`] keeps: six cameras at 60 pictures/s for 5 s.
pub const MAX_COLLECTED: usize = MAX_CAMERAS * 60 * 5;

/// One camera's newest picture.
#[derive(Clone, Debug)]
pub struct Latest {
    /// The camera's client number on this bridge.
    pub camera: u64,
    /// What its newest picture showed.
    pub pose: CameraPose,
    /// When that arrived, on the bridge's clock.
    pub received: Instant,
}

#[derive(Default)]
struct Cameras {
    newest: BTreeMap<u64, Option<Latest>>,
    mount: CameraMount,
    /// The number the next camera to connect gets.
    next_camera: u64,
    /// Counts every arrival, so a waiting source knows whether anything is new.
    arrivals: u64,
}

/// The cameras' shared slot. Cheap to clone.
#[derive(Clone, Default)]
pub struct CameraFeeds {
    inner: Arc<(Mutex<Cameras>, Condvar)>,
}

impl std::fmt::Debug for CameraFeeds {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraFeeds").finish_non_exhaustive()
    }
}

impl CameraFeeds {
    fn lock(&self) -> std::sync::MutexGuard<'_, Cameras> {
        self.inner.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// A camera connects: its number, or (beyond [`MAX_CAMERAS`]) why it cannot feed.
    pub fn connect(&self) -> Result<u64, String> {
        let mut cameras = self.lock();
        if cameras.newest.len() >= MAX_CAMERAS {
            return Err(format!(
                "{MAX_CAMERAS} cameras already feed the show, one performer each"
            ));
        }
        cameras.next_camera += 1;
        let camera = cameras.next_camera;
        cameras.newest.insert(camera, None);
        Ok(camera)
    }

    /// A connected camera's newest picture (one not connected is ignored).
    pub fn publish(&self, camera: u64, pose: CameraPose) {
        let mut cameras = self.lock();
        if let Some(slot) = cameras.newest.get_mut(&camera) {
            *slot = Some(Latest {
                camera,
                pose,
                received: Instant::now(),
            });
            cameras.arrivals = cameras.arrivals.wrapping_add(1);
            self.inner.1.notify_all();
        }
    }

    /// A camera leaves: its performer is gone from the next frame.
    pub fn disconnect(&self, camera: u64) {
        let mut cameras = self.lock();
        if cameras.newest.remove(&camera).is_some() {
            cameras.arrivals = cameras.arrivals.wrapping_add(1);
            self.inner.1.notify_all();
        }
    }

    /// How the cameras are mounted (the show's choice).
    pub fn set_mount(&self, mount: CameraMount) {
        self.lock().mount = mount;
    }

    /// How many cameras are connected.
    pub fn connected(&self) -> usize {
        self.lock().newest.len()
    }

    /// Every connected camera's newest picture and the mount, now.
    pub fn snapshot(&self) -> (Vec<Latest>, CameraMount) {
        let cameras = self.lock();
        (
            cameras.newest.values().flatten().cloned().collect(),
            cameras.mount,
        )
    }

    /// Every new picture of every camera for `duration`, with the camera's number, in order
    /// (blocks; at most [`MAX_COLLECTED`]).
    pub fn collect(&self, duration: Duration) -> Vec<(u64, CameraPose)> {
        let until = Instant::now() + duration;
        let mut seen = self.lock().arrivals;
        let mut taken: BTreeMap<u64, Instant> = BTreeMap::new();
        let mut pictures = Vec::new();
        loop {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() || pictures.len() >= MAX_COLLECTED {
                return pictures;
            }
            let Some((latest, _, arrivals)) = self.wait_after(seen, left) else {
                return pictures;
            };
            seen = arrivals;
            for picture in latest {
                if taken.insert(picture.camera, picture.received) != Some(picture.received) {
                    pictures.push((picture.camera, picture.pose));
                }
            }
        }
    }

    /// Waits up to `timeout` for an arrival after `seen`; then every connected camera's newest
    /// picture (those that sent one), the mount, and the arrival count to wait after next.
    /// `None` if nothing arrived in time.
    pub fn wait_after(
        &self,
        seen: u64,
        timeout: Duration,
    ) -> Option<(Vec<Latest>, CameraMount, u64)> {
        let cameras = self.lock();
        let (cameras, _) = self
            .inner
            .1
            .wait_timeout_while(cameras, timeout, |c| c.arrivals == seen)
            .unwrap_or_else(PoisonError::into_inner);
        (cameras.arrivals != seen).then(|| {
            (
                cameras.newest.values().flatten().cloned().collect(),
                cameras.mount,
                cameras.arrivals,
            )
        })
    }
}
