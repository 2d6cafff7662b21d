//! The Azure Kinect Body Tracking SDK's skeleton onto ours, pure: its 32 joints onto the Kinect
//! v2's 25, millimetres in the depth camera's frame (+X right, +Y down, +Z forward) onto metres in
//! Kinect v2 camera space (+X the sensor's left, +Y up, +Z forward: a half turn about Z), its
//! confidence levels onto tracking states, and the face's direction from the nose, eyes and ears
//! (joints the Kinect v2 has not), in the Kinect face tracker's convention.
//!
//! Orientations are not carried over: their per-joint axes are undocumented (sensor brief
//! §2.3); the pose is solved from positions.

use glam::{Quat, Vec3};
use shared::{JointId, TrackingState};

use crate::source::{RawBody, RawJoint, face};

/// Joints in a k4abt skeleton.
pub const K4ABT_JOINTS: usize = 32;

/// k4abt joint numbers the conversion reads beyond the 25.
mod extra {
    pub const NOSE: usize = 27;
    pub const EYE_LEFT: usize = 28;
    pub const EAR_LEFT: usize = 29;
    pub const EYE_RIGHT: usize = 30;
    pub const EAR_RIGHT: usize = 31;
}

/// For each Kinect v2 joint, the k4abt joint it is read from. SpineShoulder has no exact twin:
/// SPINE_CHEST is the nearest joint on the spine.
pub const FROM_K4ABT: [usize; JointId::COUNT] = [
    0,  // SpineBase ← PELVIS
    1,  // SpineMid ← SPINE_NAVEL
    3,  // Neck ← NECK
    26, // Head ← HEAD
    5,  // ShoulderLeft
    6,  // ElbowLeft
    7,  // WristLeft
    8,  // HandLeft
    12, // ShoulderRight
    13, // ElbowRight
    14, // WristRight
    15, // HandRight
    18, // HipLeft
    19, // KneeLeft
    20, // AnkleLeft
    21, // FootLeft
    22, // HipRight
    23, // KneeRight
    24, // AnkleRight
    25, // FootRight
    2,  // SpineShoulder ← SPINE_CHEST
    9,  // HandTipLeft
    10, // ThumbLeft
    16, // HandTipRight
    17, // ThumbRight
];

/// One k4abt joint as the SDK gives it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct K4abtJoint {
    /// Millimetres, depth camera frame.
    pub position_mm: Vec3,
    /// `k4abt_joint_confidence_level_t`: 0 none, 1 low, 2 medium, 3 high.
    pub confidence: i32,
}

/// A k4abt position in Kinect v2 camera space, metres.
pub fn kinect_from_k4a(position_mm: Vec3) -> Vec3 {
    Vec3::new(-position_mm.x, -position_mm.y, position_mm.z) * 0.001
}

/// NONE → not tracked, LOW (predicted, typically occluded) → inferred, MEDIUM and HIGH →
/// tracked (sensor brief §2.4).
pub fn tracking_state(confidence: i32) -> TrackingState {
    match confidence {
        i32::MIN..=0 => TrackingState::NotTracked,
        1 => TrackingState::Inferred,
        _ => TrackingState::Tracked,
    }
}

/// A k4abt body as a raw body. `tracking_id` is the body's id made unique across sensor
/// sessions by the caller (k4abt numbers bodies from 1 again after every restart).
pub fn body_from_k4abt(tracking_id: u64, joints: &[K4abtJoint; K4ABT_JOINTS]) -> RawBody {
    let mut out = [RawJoint::default(); JointId::COUNT];
    for (joint, &source) in out.iter_mut().zip(&FROM_K4ABT) {
        *joint = RawJoint {
            position_m: kinect_from_k4a(joints[source].position_mm),
            orientation: None,
            state: tracking_state(joints[source].confidence),
        };
    }
    RawBody {
        face: face_rotation(joints),
        ..RawBody::new(tracking_id, out)
    }
}

/// Where the face looks, from the ears, eyes and nose (see [`face::from_points`]). `None` when
/// those joints are not seen or make no face.
pub fn face_rotation(joints: &[K4abtJoint; K4ABT_JOINTS]) -> Option<Quat> {
    let seen =
        |i: usize| (joints[i].confidence >= 2).then(|| kinect_from_k4a(joints[i].position_mm));
    face::from_points(
        seen(extra::EAR_LEFT)?,
        seen(extra::EAR_RIGHT)?,
        seen(extra::NOSE)?,
        seen(extra::EYE_LEFT).zip(seen(extra::EYE_RIGHT)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A person 2 m in front of the sensor, facing it, head turned `yaw_deg` to their left.
    fn facing_head(yaw_deg: f32) -> [K4abtJoint; K4ABT_JOINTS] {
        let mut joints = [K4abtJoint {
            position_mm: Vec3::new(0.0, 0.0, 2000.0),
            confidence: 2,
        }; K4ABT_JOINTS];
        // k4a frame: +X right (the person's left, as they face the camera), +Y down.
        let head = Vec3::new(0.0, -600.0, 2000.0);
        let turn = Quat::from_rotation_y(-yaw_deg.to_radians());
        let at = |offset: Vec3| head + turn * offset;
        joints[26].position_mm = head;
        joints[extra::NOSE].position_mm = at(Vec3::new(0.0, 10.0, -100.0));
        joints[extra::EAR_LEFT].position_mm = at(Vec3::new(75.0, 0.0, 0.0));
        joints[extra::EAR_RIGHT].position_mm = at(Vec3::new(-75.0, 0.0, 0.0));
        joints[extra::EYE_LEFT].position_mm = at(Vec3::new(32.0, -10.0, -85.0));
        joints[extra::EYE_RIGHT].position_mm = at(Vec3::new(-32.0, -10.0, -85.0));
        joints
    }

    #[test]
    fn units_axes_and_confidences() {
        let mut joints = facing_head(0.0);
        joints[8].position_mm = Vec3::new(700.0, -300.0, 2100.0); // HAND_LEFT, at the image's right
        joints[8].confidence = 1;
        joints[15].confidence = 0;
        let body = body_from_k4abt(7, &joints);
        assert_eq!(body.tracking_id, 7);
        let hand = body.joints[JointId::HandLeft.index()];
        // The person's left is the Kinect's −X; up is +Y; metres.
        assert!(
            hand.position_m.distance(Vec3::new(-0.7, 0.3, 2.1)) < 1e-6,
            "{:?}",
            hand.position_m
        );
        assert_eq!(hand.state, TrackingState::Inferred);
        assert_eq!(
            body.joints[JointId::HandRight.index()].state,
            TrackingState::NotTracked
        );
        assert_eq!(
            body.joints[JointId::Head.index()].state,
            TrackingState::Tracked
        );
        assert!(body.joints.iter().all(|j| j.orientation.is_none()));
    }

    #[test]
    fn the_face_looks_where_the_nose_points() {
        let straight = face_rotation(&facing_head(0.0)).unwrap();
        assert!(
            straight.angle_between(Quat::IDENTITY).to_degrees() < 0.5,
            "{straight}"
        );
        // Turned 30° to the person's left: the face's forward (−Z at rest) swings toward the
        // person's left, the sensor's −X.
        let turned = face_rotation(&facing_head(30.0)).unwrap();
        let forward = turned * Vec3::NEG_Z;
        assert!(
            forward.x < -0.45 && (forward.x.atan2(-forward.z).to_degrees() + 30.0).abs() < 1.0,
            "{forward}"
        );
        let mut hidden = facing_head(0.0);
        hidden[extra::NOSE].confidence = 1;
        assert!(face_rotation(&hidden).is_none());
    }
}
