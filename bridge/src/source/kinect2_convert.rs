//! The Kinect for Windows SDK 2.0's body data onto ours, pure and on every platform (the
//! Windows source calls it; the Kinectron importer, whose files hold the SDK's own values, does
//! too, so the real recording tests it here).
//!
//! Conventions (sensor brief §1.2–1.5): joints carry their `JointType`, which is trusted over
//! their place in the array; camera space in metres is ours already; orientations are absolute
//! quaternions (x, y, z, w) with the bone's +Y from the parent, and the seven leaf joints give
//! (0, 0, 0, 0) for "none"; hand states and confidences keep the SDK's numbers; a floor plane of
//! all zeros means "no floor found"; `RelativeTime` counts 100 ns ticks.

use glam::{Quat, Vec3, Vec4};
use shared::{Hand, HandState, JointId, TrackingState};

use super::{RawBody, RawJoint};

/// `CameraSpacePoint`: metres.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraSpacePoint {
    /// +X the sensor's left.
    pub x: f32,
    /// +Y up.
    pub y: f32,
    /// +Z away from the sensor.
    pub z: f32,
}

/// `Joint`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SdkJoint {
    /// `JointType`, 0..25.
    pub joint_type: i32,
    /// Where it is.
    pub position: CameraSpacePoint,
    /// `TrackingState`: 0 not tracked, 1 inferred, 2 tracked.
    pub tracking_state: i32,
}

/// `Vector4`: a quaternion (x, y, z, w) or a plane.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vector4 {
    /// x
    pub x: f32,
    /// y
    pub y: f32,
    /// z
    pub z: f32,
    /// w
    pub w: f32,
}

/// `JointOrientation`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SdkJointOrientation {
    /// `JointType`, 0..25.
    pub joint_type: i32,
    /// Absolute orientation of the bone ending at this joint.
    pub orientation: Vector4,
}

// Kinect.h's sizes.
const _: () = assert!(size_of::<SdkJoint>() == 20);
const _: () = assert!(size_of::<SdkJointOrientation>() == 20);

/// Everything the SDK says about one tracked body.
#[derive(Clone, Debug, PartialEq)]
pub struct SdkBody {
    /// `IBody::get_TrackingId`.
    pub tracking_id: u64,
    /// `IBody::GetJoints`.
    pub joints: [SdkJoint; JointId::COUNT],
    /// `IBody::GetJointOrientations`.
    pub orientations: [SdkJointOrientation; JointId::COUNT],
    /// `get_HandLeftState`, `get_HandLeftConfidence` (0 low, 1 high).
    pub hand_left: (i32, i32),
    /// `get_HandRightState`, `get_HandRightConfidence`.
    pub hand_right: (i32, i32),
    /// `IFaceFrameResult::get_FaceRotationQuaternion`, when the face runtime is installed and
    /// found this body's face.
    pub face: Option<Vector4>,
}

/// The furthest a joint the SDK reports can be from the sensor along any axis, metres (a Kinect
/// v2 tracks to 4.5 m and sees depth to 8 m); a value beyond is garbage, not a place.
pub const MAX_CAMERA_SPACE_M: f32 = 20.0;

/// A body from the SDK's values.
pub fn body_from_sdk(body: &SdkBody) -> RawBody {
    let mut joints = [RawJoint::default(); JointId::COUNT];
    for joint in &body.joints {
        let Some(id) = joint_id(joint.joint_type) else {
            continue;
        };
        let position_m = Vec3::new(joint.position.x, joint.position.y, joint.position.z);
        // Not a number, or further than any Kinect sees: not a measurement.
        let measured =
            position_m.is_finite() && position_m.abs().max_element() <= MAX_CAMERA_SPACE_M;
        joints[id.index()].position_m = if measured { position_m } else { Vec3::ZERO };
        joints[id.index()].state = match joint.tracking_state {
            2 if measured => TrackingState::Tracked,
            1 if measured => TrackingState::Inferred,
            _ => TrackingState::NotTracked,
        };
    }
    for orientation in &body.orientations {
        if let Some(id) = joint_id(orientation.joint_type) {
            joints[id.index()].orientation = rotation(orientation.orientation);
        }
    }
    let hand = |(state, confidence): (i32, i32)| Hand {
        state: u8::try_from(state)
            .ok()
            .and_then(HandState::from_code)
            .unwrap_or_default(),
        confident: confidence == 1,
    };
    RawBody {
        hands: [hand(body.hand_left), hand(body.hand_right)],
        face: body.face.and_then(rotation),
        ..RawBody::new(body.tracking_id, joints)
    }
}

fn joint_id(joint_type: i32) -> Option<JointId> {
    usize::try_from(joint_type)
        .ok()
        .and_then(JointId::from_index)
}

/// A unit quaternion from the SDK's (x, y, z, w); `None` for the zero quaternion ("none") and
/// anything that is not a rotation.
pub fn rotation(v: Vector4) -> Option<Quat> {
    let q = Quat::from_xyzw(v.x, v.y, v.z, v.w);
    (q.is_finite() && q.length_squared() > 0.5).then(|| q.normalize())
}

/// `FloorClipPlane` as our floor plane; all zeros (no floor found) is `None`.
pub fn floor_from_sdk(plane: Vector4) -> Option<Vec4> {
    let plane = Vec4::new(plane.x, plane.y, plane.z, plane.w);
    (plane.is_finite() && plane.truncate().length_squared() > 0.25).then_some(plane)
}

/// `RelativeTime` (100 ns ticks) in microseconds.
pub fn micros_from_ticks(ticks: i64) -> u64 {
    u64::try_from(ticks / 10).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joints_go_by_their_type_and_leaves_have_no_orientation() {
        let mut body = SdkBody {
            tracking_id: 42,
            joints: [SdkJoint::default(); JointId::COUNT],
            orientations: [SdkJointOrientation::default(); JointId::COUNT],
            hand_left: (3, 1),
            hand_right: (4, 0),
            face: Some(Vector4 {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 2.0,
            }),
        };
        // Listed backwards: the type, not the place, says which joint it is.
        for (slot, joint) in JointId::ALL.iter().rev().enumerate() {
            body.joints[slot] = SdkJoint {
                joint_type: joint.index() as i32,
                position: CameraSpacePoint {
                    x: joint.index() as f32 / 8.0,
                    y: 1.0,
                    z: 2.0,
                },
                tracking_state: 2,
            };
            body.orientations[slot] = SdkJointOrientation {
                joint_type: joint.index() as i32,
                orientation: Vector4 {
                    x: 0.0,
                    y: 1.0,
                    z: 0.0,
                    w: 0.0,
                },
            };
        }
        body.joints[0].tracking_state = 1; // ThumbRight, inferred
        body.orientations[0].orientation = Vector4::default(); // ThumbRight: "none"
        let raw = body_from_sdk(&body);
        assert_eq!(
            raw.joints[JointId::Head.index()].position_m,
            Vec3::new(3.0 / 8.0, 1.0, 2.0)
        );
        assert_eq!(
            raw.joints[JointId::ThumbRight.index()].state,
            TrackingState::Inferred
        );
        assert_eq!(raw.joints[JointId::ThumbRight.index()].orientation, None);
        assert_eq!(
            raw.joints[JointId::SpineBase.index()].orientation,
            Some(Quat::from_xyzw(0.0, 1.0, 0.0, 0.0))
        );
        assert_eq!(
            raw.hands[0],
            Hand {
                state: HandState::Closed,
                confident: true
            }
        );
        assert_eq!(
            raw.hands[1],
            Hand {
                state: HandState::Lasso,
                confident: false
            }
        );
        assert_eq!(raw.face, Some(Quat::IDENTITY), "normalised");
        assert_eq!(floor_from_sdk(Vector4::default()), None);
        let floor = Vector4 {
            x: 0.0,
            y: 0.99,
            z: 0.1,
            w: 0.8,
        };
        assert_eq!(floor_from_sdk(floor), Some(Vec4::new(0.0, 0.99, 0.1, 0.8)));
        assert_eq!(micros_from_ticks(333_333), 33_333);
        assert_eq!(micros_from_ticks(-5), 0);
    }

    #[test]
    fn garbage_from_the_sdk_changes_nothing_it_should_not() {
        let mut body = SdkBody {
            tracking_id: 1,
            joints: [SdkJoint::default(); JointId::COUNT],
            orientations: [SdkJointOrientation::default(); JointId::COUNT],
            hand_left: (99, 7),
            hand_right: (-1, 0),
            face: Some(Vector4 {
                x: f32::NAN,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        };
        body.joints[0] = SdkJoint {
            joint_type: 99,
            position: CameraSpacePoint {
                x: 1.0,
                y: 1.0,
                z: 1.0,
            },
            tracking_state: 2,
        };
        body.joints[1] = SdkJoint {
            joint_type: 3,
            position: CameraSpacePoint {
                x: f32::INFINITY,
                y: 1.0,
                z: 1.0,
            },
            tracking_state: 2,
        };
        // 1e30 m away: finite, and found so under Wine (the Kinect20.dll double's "huge" mode
        // reached the stage before this).
        body.joints[2] = SdkJoint {
            joint_type: 2,
            position: CameraSpacePoint {
                x: 0.0,
                y: 1e30,
                z: 2.0,
            },
            tracking_state: 2,
        };
        let raw = body_from_sdk(&body);
        for joint in [JointId::Head, JointId::Neck] {
            assert_eq!(raw.joints[joint.index()].state, TrackingState::NotTracked);
        }
        assert!(raw.joints.iter().all(|j| j.position_m.is_finite()));
        assert!(raw.joints.iter().all(|j| j.position_m.length() <= 20.0));
        assert_eq!(raw.hands, [Hand::default(); 2]);
        assert_eq!(raw.face, None);
    }

    /// On the real Kinectron recording (the SDK's own values, read through [`body_from_sdk`]):
    /// every orientation's +Y runs along its bone from the parent joint, the leaves have none,
    /// and the hand states are the file's.
    #[test]
    fn the_real_recording_keeps_the_sdk_conventions() {
        let Some(path) =
            crate::take::import::shared_data("skeletons/kinectron/recorded_skeleton.json")
        else {
            return;
        };
        let text = std::fs::read_to_string(&path).unwrap();
        let elements: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
        let frames = crate::take::load_any(&path).unwrap();
        let mut angles = Vec::new();
        for body in frames.iter().flat_map(|f| &f.bodies) {
            for joint in JointId::ALL {
                let orientation = body.joints[joint.index()].orientation;
                let leaf = matches!(
                    joint,
                    JointId::Head
                        | JointId::FootLeft
                        | JointId::FootRight
                        | JointId::HandTipLeft
                        | JointId::HandTipRight
                        | JointId::ThumbLeft
                        | JointId::ThumbRight
                );
                assert_eq!(orientation.is_none(), leaf, "{joint:?}");
                let (Some(q), Some(parent)) = (orientation, joint.parent()) else {
                    continue;
                };
                let bone =
                    body.joints[joint.index()].position_m - body.joints[parent.index()].position_m;
                if let Some(bone) = bone.try_normalize() {
                    angles.push((q * Vec3::Y).angle_between(bone).to_degrees());
                }
            }
        }
        angles.sort_by(f32::total_cmp);
        let median = angles[angles.len() / 2];
        let p90 = angles[angles.len() * 9 / 10];
        assert!(
            angles.len() > 4000 && median < 5.0 && p90 < 15.0,
            "{} angles, median {median:.1}°, p90 {p90:.1}°",
            angles.len()
        );
        println!(
            "Kinectron: orientation +Y against the bone over {} joints: median {median:.2}°, p90 {p90:.2}°",
            angles.len()
        );
        let states: Vec<(i64, i64)> = elements
            .iter()
            .filter(|e| e["tracked"] == true)
            .map(|e| {
                (
                    e["leftHandState"].as_i64().unwrap_or(0),
                    e["rightHandState"].as_i64().unwrap_or(0),
                )
            })
            .collect();
        let first = frames[0].bodies[0].hands;
        assert_eq!((first[0].state as i64, first[1].state as i64), states[0]);
    }
}
