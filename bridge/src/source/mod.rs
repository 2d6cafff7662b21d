//! Where raw body frames come from: the demo performers now, replays and sensors later.
//!
//! A source is blocking by nature (a sensor SDK waits for its next frame), so each runs on its own
//! named thread and hands frames to the async pipeline through a bounded channel.

pub mod demo;
pub mod replay;

use std::time::Duration;

use glam::{Quat, Vec3, Vec4};
use shared::{JointId, TrackingState};
use tokio::sync::mpsc;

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

/// A blocking producer of raw frames.
pub trait Source: Send + 'static {
    /// A short name for logs and the dashboard.
    fn name(&self) -> String;

    /// Blocks until the next frame; `None` when the source has ended.
    fn next_frame(&mut self) -> Option<RawFrame>;
}

/// How many frames may wait between the source thread and the pipeline: enough to ride out a
/// hiccup, few enough that a stalled pipeline never builds seconds of latency.
const SOURCE_QUEUE: usize = 4;

/// Runs `source` on a named thread; frames arrive on the returned bounded channel.
pub fn spawn(mut source: impl Source) -> std::io::Result<mpsc::Receiver<RawFrame>> {
    let (tx, rx) = mpsc::channel(SOURCE_QUEUE);
    std::thread::Builder::new()
        .name(format!("source-{}", source.name()))
        .spawn(move || {
            while let Some(frame) = source.next_frame() {
                if tx.blocking_send(frame).is_err() {
                    break; // The pipeline is gone: the bridge is shutting down.
                }
            }
        })?;
    Ok(rx)
}

/// Sleeps the calling thread until `deadline`, measured from `start`.
pub(crate) fn sleep_until(start: std::time::Instant, deadline: Duration) {
    let elapsed = start.elapsed();
    if deadline > elapsed {
        std::thread::sleep(deadline - elapsed);
    }
}
