//! Where raw body frames come from: the demo performers, replays, and the depth sensors.
//!
//! A [`Backend`] opens a [`Source`]; a source is blocking by nature (a sensor SDK waits for its
//! next frame), so each runs on its own named thread under a [`supervisor`] that hands frames to
//! the async pipeline through a bounded channel, reports the source's health, and opens it again
//! with backoff when it fails or its device is unplugged — the bridge never stops for a sensor.

pub mod camera;
pub mod choose;
pub mod clock;
pub mod demo;
pub mod face;
pub mod k4abt;
#[cfg(windows)]
pub mod kinect2;
pub mod kinect2_convert;
pub mod probe;
pub mod replay;
pub mod supervisor;

use std::path::PathBuf;
use std::time::Duration;

use glam::{Quat, Vec3, Vec4};
use shared::said::Said;
use shared::source::{SensorKind, SensorReport, Transport};
use shared::{Hand, JointId, TrackingState};

use self::k4abt::K4aOptions;
pub use self::supervisor::{SourceHandle, spawn};

/// One joint as the sensor reports it, in the sensor's own camera space.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RawJoint {
    /// Kinect v2 camera space, metres: +X the sensor's left, +Y up, +Z away from the sensor.
    pub position_m: Vec3,
    /// Absolute orientation in camera space, where the sensor gives one.
    pub orientation: Option<Quat>,
    /// How sure the sensor is.
    pub state: TrackingState,
}

/// One person as the sensor reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct RawBody {
    /// The sensor's id for this person; a person lost and found again gets a new one.
    pub tracking_id: u64,
    /// Every joint, in [`JointId`] order.
    pub joints: [RawJoint; JointId::COUNT],
    /// The left and right hand.
    pub hands: [Hand; 2],
    /// Where the face looks, in camera space: identity is a face looking straight at the
    /// sensor, upright (the Kinect face tracker's convention). `None` without a face tracker.
    pub face: Option<Quat>,
}

impl RawBody {
    /// A body with joints only: hands unknown, no face.
    pub fn new(tracking_id: u64, joints: [RawJoint; JointId::COUNT]) -> Self {
        Self {
            tracking_id,
            joints,
            hands: [Hand::default(); 2],
            face: None,
        }
    }
}

/// Everything the sensor saw at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct RawFrame {
    /// The sensor's clock, microseconds.
    pub sensor_time_micros: u64,
    /// The bodies seen, at most six.
    pub bodies: Vec<RawBody>,
    /// The floor in camera space, `(normal, distance)` in Hessian normal form, when the sensor
    /// found it: a point `p` is `normal·p + distance` above the floor.
    pub floor_plane: Option<Vec4>,
}

/// The most people a sensor reports at once (Kinect v2, Azure Kinect and Femto all track six).
pub const MAX_BODIES: usize = 6;

impl RawFrame {
    /// Checks what the pipeline relies on: at most [`MAX_BODIES`] bodies with distinct ids,
    /// every number finite. Readers of files call it on every frame, so a damaged or hostile
    /// recording is refused with a reason instead of reaching the stage as NaN.
    pub fn check(&self) -> Result<(), String> {
        if self.bodies.len() > MAX_BODIES {
            return Err(format!(
                "{} bodies, at most {MAX_BODIES} are tracked",
                self.bodies.len()
            ));
        }
        for (i, body) in self.bodies.iter().enumerate() {
            if self.bodies[..i]
                .iter()
                .any(|other| other.tracking_id == body.tracking_id)
            {
                return Err(format!(
                    "two bodies share the tracking id {}",
                    body.tracking_id
                ));
            }
            for (joint, id) in body.joints.iter().zip(JointId::ALL) {
                if !joint.position_m.is_finite() {
                    return Err(format!("the {id:?} position is not a finite number"));
                }
                if joint.orientation.is_some_and(|q| !q.is_finite()) {
                    return Err(format!("the {id:?} orientation is not a finite number"));
                }
            }
            if body.face.is_some_and(|q| !q.is_finite()) {
                return Err("a face rotation is not a finite number".to_owned());
            }
        }
        if self.floor_plane.is_some_and(|plane| !plane.is_finite()) {
            return Err("the floor plane is not a finite number".to_owned());
        }
        Ok(())
    }
}

/// What a source has after a wait.
#[derive(Debug)]
pub enum Poll {
    /// A new frame.
    Frame(RawFrame),
    /// Nothing yet (the sensor has no new frame, the replay is paused); ask again.
    Idle,
    /// A replay played to its end.
    Ended,
}

/// Why a source cannot give frames. The supervisor reports it and opens the source again.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SourceError {
    /// What it needs is not there (a library, a device, a file).
    #[error("{0}")]
    Unavailable(String),
    /// It was running and failed (the device was unplugged).
    #[error("{0}")]
    Failed(String),
}

/// A running source: blocking, on its own thread.
pub trait Source: Send {
    /// Waits up to about a frame period for the next frame.
    fn next_frame(&mut self) -> Result<Poll, SourceError>;

    /// Play, pause or seek (replays only; others ignore it).
    fn transport(&mut self, _transport: Transport) {}

    /// A replay's new speed and loop.
    fn set_playback(&mut self, _speed: f32, _looped: bool) {}

    /// Where a replay is.
    fn progress(&self) -> Option<shared::source::ReplayProgress> {
        None
    }
}

/// Opens a source; the supervisor calls it again after every failure.
pub trait Backend: Send + 'static {
    /// A short name for logs, the thread and the dashboard.
    fn name(&self) -> String;

    /// The rate frames come at, Hz (for clients to pace themselves).
    fn rate_hz(&self) -> f32 {
        30.0
    }

    /// Opens the device or file.
    fn open(&mut self) -> Result<Box<dyn Source>, SourceError>;
}

/// What the sensors need to be found: set on the command line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SensorOptions {
    /// Where the Azure Kinect / Femto libraries are.
    pub k4a: K4aOptions,
    /// Folders searched first for `Kinect20.dll` and `Kinect20.Face.dll` (the system's search
    /// path, where the SDK installs them, comes after).
    pub kinect2_dirs: Vec<PathBuf>,
}

impl Backend for Box<dyn Backend> {
    fn name(&self) -> String {
        self.as_ref().name()
    }

    fn rate_hz(&self) -> f32 {
        self.as_ref().rate_hz()
    }

    fn open(&mut self) -> Result<Box<dyn Source>, SourceError> {
        self.as_mut().open()
    }
}

/// One backend, in full.
#[derive(Clone, Debug, PartialEq)]
pub struct BackendProbe {
    /// The kind of sensor.
    pub kind: SensorKind,
    /// For each library: what was looked for and what came of it, one line each.
    pub lines: Vec<String>,
    /// The devices found.
    pub devices: Vec<String>,
    /// Whether its SDK loads on this machine (it may wait for a device).
    pub runnable: bool,
    /// Whether it can be chosen now.
    pub available: bool,
    /// The one-line summary for the dashboard.
    pub summary: Said,
}

impl BackendProbe {
    /// The dashboard's summary.
    pub fn report(&self) -> SensorReport {
        SensorReport {
            kind: self.kind,
            runnable: self.runnable,
            available: self.available,
            devices: self.devices.clone(),
            detail: self.summary.to_string(),
            said: Some(self.summary.clone()),
        }
    }
}

/// Sleeps the calling thread until `deadline`, measured from `start`.
pub(crate) fn sleep_until(start: std::time::Instant, deadline: Duration) {
    let elapsed = start.elapsed();
    if deadline > elapsed {
        std::thread::sleep(deadline - elapsed);
    }
}
