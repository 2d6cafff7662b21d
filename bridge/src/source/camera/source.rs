//! The camera pages as one [`Source`]: every connected camera's newest body in each frame, in
//! the cameras' shared space (all mounted alike, as the show says), with the floor their mount
//! gives. Frames are paced at the show's rate whatever the cameras send: six pages at 30
//! pictures a second, or one at 2 000, make 30 frames a second for the stream, the takes and
//! the outputs, each with the newest picture of every camera.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use crate::source::{Backend, Poll, RawBody, RawFrame, Source, SourceError};

use super::feed::{CameraFeeds, CameraSetup, Latest};
use super::landmarks::joints_around_hips;
use super::placement::{View, floor_plane, place};

/// A picture older than this is not used: that camera has stalled or lost its page.
pub const STALE: Duration = Duration::from_secs(1);
/// With nothing new for this long, the newest bodies go out again: a slow detector (a few
/// pictures a second) still holds its avatar steady.
const REPEAT_EVERY: Duration = Duration::from_millis(100);
/// At most one frame this often (the show's rate, 30 a second).
const FRAME_EVERY: Duration = Duration::from_nanos(1_000_000_000 / 30);
/// The tracking ids of bodies from cameras the operator put on slots: this plus the slot.
/// (Other cameras' bodies have `camera << 20 | episode`, far below.)
pub const ASSIGNED_ID_BASE: u64 = 1 << 62;

/// The tracking id a camera on `slot` gives its body, pinned to that slot.
pub fn assigned_id(slot: usize) -> u64 {
    ASSIGNED_ID_BASE + slot as u64
}

/// Opens the camera source on the bridge's camera feeds.
pub struct CameraBackend {
    /// Where the sessions of camera pages put their pictures.
    pub feeds: CameraFeeds,
}

impl Backend for CameraBackend {
    fn name(&self) -> String {
        "camera pages".to_owned()
    }

    fn open(&mut self) -> Result<Box<dyn Source>, SourceError> {
        Ok(Box::new(CameraSource {
            feeds: self.feeds.clone(),
            seen: 0,
            started: Instant::now(),
            bodies: BTreeMap::new(),
            due: None,
        }))
    }
}

/// A body seen by one camera: a new tracking id when a body comes back after nobody.
struct Seen {
    episode: u32,
    present: bool,
}

struct CameraSource {
    feeds: CameraFeeds,
    seen: u64,
    started: Instant,
    bodies: BTreeMap<u64, Seen>,
    /// When the next frame may go out at the earliest.
    due: Option<Instant>,
}

impl CameraSource {
    fn frame(&mut self, latest: &[Latest], setup: &CameraSetup) -> RawFrame {
        let mount = setup.mount;
        let now = Instant::now();
        let mut bodies = Vec::new();
        self.bodies
            .retain(|camera, _| latest.iter().any(|l| l.camera == *camera));
        for picture in latest {
            let seen = self.bodies.entry(picture.camera).or_insert(Seen {
                episode: 0,
                present: false,
            });
            let fresh = now.duration_since(picture.received) <= STALE;
            let joints = fresh.then(|| joints_around_hips(&picture.pose)).flatten();
            let Some((mut joints, face)) = joints else {
                seen.present = false;
                continue;
            };
            let view = View {
                mount,
                aspect: picture.pose.aspect,
            };
            // No foot on the visible floor: nowhere to stand this picture (the tracker holds
            // the performer through a short gap).
            if place(&mut joints, &picture.pose, &view).is_none() {
                continue;
            }
            if !seen.present {
                seen.present = true;
                seen.episode = seen.episode.wrapping_add(1);
            }
            // A camera on a slot keeps one id, pinned there; a second page of the same name
            // is the tracker's (the first connected has the slot, body or not).
            let owner = latest
                .iter()
                .find(|other| other.name == picture.name)
                .is_some_and(|first| first.camera == picture.camera);
            let assigned = setup
                .slots
                .iter()
                .position(|name| name.as_deref() == Some(&*picture.name))
                .map(assigned_id)
                .filter(|_| owner);
            let episode_id = picture.camera << 20 | u64::from(seen.episode);
            bodies.push(RawBody {
                face,
                ..RawBody::new(assigned.unwrap_or(episode_id), joints)
            });
        }
        RawFrame {
            sensor_time_micros: u64::try_from(self.started.elapsed().as_micros())
                .unwrap_or(u64::MAX),
            bodies,
            floor_plane: Some(floor_plane(&mount)),
        }
    }
}

impl CameraSource {
    /// Waits until the next frame is due: frames keep to a schedule of [`FRAME_EVERY`], so
    /// pictures that come faster are gathered into one frame (each camera's newest), and a
    /// source that was idle starts the schedule anew.
    fn pace(&mut self) {
        let now = Instant::now();
        let Some(due) = self.due.filter(|due| *due + FRAME_EVERY > now) else {
            self.due = Some(now + FRAME_EVERY);
            return;
        };
        if due > now {
            std::thread::sleep(due - now);
        }
        self.due = Some(due + FRAME_EVERY);
    }
}

impl Source for CameraSource {
    fn next_frame(&mut self) -> Result<Poll, SourceError> {
        let arrived = self.feeds.wait_after(self.seen, REPEAT_EVERY).is_some();
        let (latest, _, _) = self.feeds.snapshot();
        if !arrived && latest.is_empty() {
            return Ok(Poll::Idle);
        }
        self.pace();
        // The newest pictures now, after the wait: what came during it is in this frame.
        let (latest, setup, arrivals) = self.feeds.snapshot();
        self.seen = arrivals;
        Ok(Poll::Frame(self.frame(&latest, &setup)))
    }
}

#[cfg(test)]
mod tests {
    use shared::camera::{CameraMount, CameraPose};
    use shared::{JointId, TrackingState};

    use super::*;
    use crate::source::camera::landmarks::tests::t_pose;

    /// The T-pose with its picture positions as a camera 2.5 m in front of it would see them.
    fn seen_by(mount: CameraMount) -> CameraPose {
        let view = View {
            mount,
            aspect: 16.0 / 9.0,
        };
        let mut pose = t_pose(0.0);
        let tilt = glam::Quat::from_rotation_x(mount.tilt_down_deg.to_radians()).inverse();
        for mark in &mut pose.landmarks {
            let w = tilt * super::super::landmarks::kinect_axes(mark.world_m);
            mark.world_m = [-w.x, -w.y, w.z];
        }
        let hips = tilt * glam::Vec3::new(0.0, 0.94 - mount.height_m, 2.5);
        for mark in &mut pose.landmarks {
            let at = hips + super::super::landmarks::kinect_axes(mark.world_m);
            mark.image = view.project(at).unwrap_or([0.5, 0.5]);
        }
        pose
    }

    fn next(source: &mut Box<dyn Source>) -> RawFrame {
        match source.next_frame() {
            Ok(Poll::Frame(frame)) => frame,
            other => panic!("no frame: {other:?}"),
        }
    }

    #[test]
    fn each_camera_is_a_body_that_stands_where_its_feet_are() {
        let feeds = CameraFeeds::default();
        let mount = CameraMount::default();
        feeds.set_setup(CameraSetup {
            mount,
            slots: Default::default(),
        });
        let mut source = CameraBackend {
            feeds: feeds.clone(),
        }
        .open()
        .unwrap();
        assert!(
            matches!(source.next_frame(), Ok(Poll::Idle)),
            "no camera yet"
        );
        let (first, second) = (
            feeds.connect("left").unwrap(),
            feeds.connect("right").unwrap(),
        );
        feeds.publish(first, seen_by(mount));
        let frame = next(&mut source);
        assert_eq!(frame.bodies.len(), 1);
        assert_eq!(frame.check(), Ok(()));
        // On the stage the calibration makes of the camera's floor: the hips 0.94 m up, 2.5 m
        // out.
        let stage = crate::calibrate::StageFromSensor::new(
            frame.floor_plane,
            &crate::calibrate::Calibration::default(),
        );
        let hips =
            stage.transform_point(frame.bodies[0].joints[JointId::SpineBase.index()].position_m);
        assert!(
            (hips.y - 0.94).abs() < 0.02 && (hips.z.abs() - 2.5).abs() < 0.03,
            "{hips}"
        );
        assert_eq!(
            frame.bodies[0].joints[JointId::Head.index()].state,
            TrackingState::Tracked
        );
        // A second camera, then nobody in the first: a new id when the first comes back.
        feeds.publish(second, seen_by(mount));
        let both = next(&mut source);
        assert_eq!(both.bodies.len(), 2);
        let first_id = frame.bodies[0].tracking_id;
        feeds.publish(
            first,
            CameraPose {
                landmarks: Vec::new(),
                ..seen_by(mount)
            },
        );
        assert_eq!(next(&mut source).bodies.len(), 1);
        feeds.publish(first, seen_by(mount));
        let back = next(&mut source);
        let ids: Vec<u64> = back.bodies.iter().map(|b| b.tracking_id).collect();
        assert_eq!(ids.len(), 2);
        assert!(!ids.contains(&first_id), "{ids:?} has {first_id}");
        // Nothing new: the newest bodies again, so a slow camera's avatar holds.
        assert_eq!(next(&mut source).bodies.len(), 2);
        // A camera that leaves is gone from the next frame; six at most feed.
        feeds.disconnect(second);
        assert_eq!(next(&mut source).bodies.len(), 1);
        for _ in 0..5 {
            feeds.connect("more").unwrap();
        }
        assert!(feeds.connect("seventh").is_err(), "a seventh camera");
    }

    #[test]
    fn a_camera_on_a_slot_keeps_one_id_through_gaps_and_a_namesake_does_not_take_it() {
        let feeds = CameraFeeds::default();
        let mount = CameraMount::default();
        let mut slots: shared::camera::CameraSlots = Default::default();
        slots[3] = Some("left".to_owned());
        feeds.set_setup(CameraSetup { mount, slots });
        let mut source = CameraBackend {
            feeds: feeds.clone(),
        }
        .open()
        .unwrap();
        let (left, right, namesake) = (
            feeds.connect("left").unwrap(),
            feeds.connect("right").unwrap(),
            feeds.connect("left").unwrap(),
        );
        for camera in [left, right, namesake] {
            feeds.publish(camera, seen_by(mount));
        }
        let ids =
            |frame: &RawFrame| -> Vec<u64> { frame.bodies.iter().map(|b| b.tracking_id).collect() };
        let frame = next(&mut source);
        assert_eq!(frame.check(), Ok(()), "ids are unique");
        let first = ids(&frame);
        assert_eq!(first.len(), 3);
        assert_eq!(
            first.iter().filter(|&&id| id == assigned_id(3)).count(),
            1,
            "{first:?}"
        );
        // Nobody in front of the left camera for a while (its namesake does not take the
        // slot), then again: the same id.
        feeds.publish(
            left,
            CameraPose {
                landmarks: Vec::new(),
                ..seen_by(mount)
            },
        );
        let gap = next(&mut source);
        assert_eq!(gap.bodies.len(), 2);
        assert!(!ids(&gap).contains(&assigned_id(3)), "{:?}", ids(&gap));
        feeds.publish(left, seen_by(mount));
        assert!(ids(&next(&mut source)).contains(&assigned_id(3)));
    }
}
