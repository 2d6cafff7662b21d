//! From camera pages' sessions to the camera source's thread: the newest pose of each connected
//! camera (a latest-value slot each: a slow source skips pictures, it never queues them), the
//! cameras' mount, and a wake-up when something new arrives.

use std::collections::BTreeMap;
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::{Duration, Instant};

use shared::camera::{CameraMount, CameraPose, CameraSlots};

/// Cameras that may feed at once: one performer each, six slots.
pub const MAX_CAMERAS: usize = 6;
/// The most pictures [`CameraFeeds::collect`] keeps: six cameras at 60 pictures/s for 5 s.
pub const MAX_COLLECTED: usize = MAX_CAMERAS * 60 * 5;

/// One camera's newest picture.
#[derive(Clone, Debug)]
pub struct Latest {
    /// The camera's client number on this bridge.
    pub camera: u64,
    /// The camera page's name (`?name=`).
    pub name: Arc<str>,
    /// What its newest picture showed.
    pub pose: CameraPose,
    /// When that arrived, on the bridge's clock.
    pub received: Instant,
}

/// How the show wants the cameras: their mount, and which camera feeds which slot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CameraSetup {
    /// How the cameras are mounted.
    pub mount: CameraMount,
    /// The cameras the operator put on slots, by name.
    pub slots: CameraSlots,
}

#[derive(Default)]
struct Cameras {
    /// Each connected camera's name and newest picture.
    newest: BTreeMap<u64, (Arc<str>, Option<Latest>)>,
    setup: CameraSetup,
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

impl Cameras {
    fn pictures(&self) -> Vec<Latest> {
        self.newest
            .values()
            .filter_map(|(_, latest)| latest.clone())
            .collect()
    }
}

impl CameraFeeds {
    fn lock(&self) -> std::sync::MutexGuard<'_, Cameras> {
        self.inner.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// A camera named `name` connects: its number, or (beyond [`MAX_CAMERAS`]) why it cannot
    /// feed.
    pub fn connect(&self, name: &str) -> Result<u64, String> {
        let mut cameras = self.lock();
        if cameras.newest.len() >= MAX_CAMERAS {
            return Err(format!(
                "{MAX_CAMERAS} cameras already feed the show, one performer each"
            ));
        }
        cameras.next_camera += 1;
        let camera = cameras.next_camera;
        cameras.newest.insert(camera, (Arc::from(name), None));
        Ok(camera)
    }

    /// A connected camera's newest picture (one not connected is ignored).
    pub fn publish(&self, camera: u64, pose: CameraPose) {
        let mut cameras = self.lock();
        if let Some((name, slot)) = cameras.newest.get_mut(&camera) {
            *slot = Some(Latest {
                camera,
                name: name.clone(),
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

    /// How the cameras are mounted and put on slots (the show's choice).
    pub fn set_setup(&self, setup: CameraSetup) {
        self.lock().setup = setup;
    }

    /// How many cameras are connected.
    pub fn connected(&self) -> usize {
        self.lock().newest.len()
    }

    /// Every connected camera's newest picture, the setup, and the arrival count to wait
    /// after next, now.
    pub fn snapshot(&self) -> (Vec<Latest>, CameraSetup, u64) {
        let cameras = self.lock();
        (cameras.pictures(), cameras.setup.clone(), cameras.arrivals)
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
    /// picture (those that sent one), the setup, and the arrival count to wait after next.
    /// `None` if nothing arrived in time.
    pub fn wait_after(
        &self,
        seen: u64,
        timeout: Duration,
    ) -> Option<(Vec<Latest>, CameraSetup, u64)> {
        let cameras = self.lock();
        let (cameras, _) = self
            .inner
            .1
            .wait_timeout_while(cameras, timeout, |c| c.arrivals == seen)
            .unwrap_or_else(PoisonError::into_inner);
        (cameras.arrivals != seen)
            .then(|| (cameras.pictures(), cameras.setup.clone(), cameras.arrivals))
    }
}
