//! BlazePose's 33 landmarks onto the Kinect v2's 25 joints, pure. Positions stay around the
//! middle of the hips (placement puts the body on the floor); MediaPipe's world axes (+X the
//! picture's right, +Y down, +Z away) become Kinect v2 camera axes (+X the sensor's left, +Y up,
//! +Z away: a half turn about Z, as for the Azure Kinect).
//!
//! BlazePose has no spine, neck or palm: SpineBase and SpineShoulder are the middles of the
//! hips and the shoulders, SpineMid halfway between, Head the middle of the ears, Neck a third
//! of the way from the shoulders to it, Hand the middle of the wrist and the knuckles. A joint
//! made from several landmarks is as sure as the least visible of them.

use glam::Vec3;
use shared::camera::{CameraPose, landmark as lm};
use shared::{JointId, TrackingState};

use crate::source::{RawJoint, face};

/// At least this visible: seen.
pub const TRACKED_VISIBILITY: f32 = 0.65;
/// At least this visible: guessed (BlazePose places hidden limbs plausibly, but noisily).
pub const INFERRED_VISIBILITY: f32 = 0.3;

/// A world landmark in Kinect v2 camera axes, metres around the hips.
pub fn kinect_axes(world_m: [f32; 3]) -> Vec3 {
    Vec3::new(-world_m[0], -world_m[1], world_m[2])
}

/// MediaPipe's visibility as a tracking state.
pub fn tracking_state(visibility: f32) -> TrackingState {
    if visibility >= TRACKED_VISIBILITY {
        TrackingState::Tracked
    } else if visibility >= INFERRED_VISIBILITY {
        TrackingState::Inferred
    } else {
        TrackingState::NotTracked
    }
}

/// How a joint is made from landmarks (a few are then made again from other joints).
enum Recipe {
    /// One landmark.
    Landmark(usize),
    /// The middle of two landmarks.
    Middle(usize, usize),
    /// `a + (b − a)·t` of two landmarks.
    Between(usize, usize, f32),
}

/// The recipe for each joint, in [`JointId`] order.
const RECIPE: [Recipe; JointId::COUNT] = [
    Recipe::Middle(lm::LEFT_HIP, lm::RIGHT_HIP), // SpineBase
    // SpineMid: halfway from the hips to the shoulders, made below from the two.
    Recipe::Middle(lm::LEFT_HIP, lm::RIGHT_HIP),
    // Neck: made below.
    Recipe::Middle(lm::LEFT_SHOULDER, lm::RIGHT_SHOULDER),
    Recipe::Middle(lm::LEFT_EAR, lm::RIGHT_EAR), // Head
    Recipe::Landmark(lm::LEFT_SHOULDER),
    Recipe::Landmark(lm::LEFT_ELBOW),
    Recipe::Landmark(lm::LEFT_WRIST),
    // HandLeft: the wrist and the knuckles' middle, made below.
    Recipe::Between(lm::LEFT_WRIST, lm::LEFT_INDEX, 0.5),
    Recipe::Landmark(lm::RIGHT_SHOULDER),
    Recipe::Landmark(lm::RIGHT_ELBOW),
    Recipe::Landmark(lm::RIGHT_WRIST),
    Recipe::Between(lm::RIGHT_WRIST, lm::RIGHT_INDEX, 0.5),
    Recipe::Landmark(lm::LEFT_HIP),
    Recipe::Landmark(lm::LEFT_KNEE),
    Recipe::Landmark(lm::LEFT_ANKLE),
    Recipe::Landmark(lm::LEFT_FOOT_INDEX),
    Recipe::Landmark(lm::RIGHT_HIP),
    Recipe::Landmark(lm::RIGHT_KNEE),
    Recipe::Landmark(lm::RIGHT_ANKLE),
    Recipe::Landmark(lm::RIGHT_FOOT_INDEX),
    Recipe::Middle(lm::LEFT_SHOULDER, lm::RIGHT_SHOULDER), // SpineShoulder
    Recipe::Landmark(lm::LEFT_INDEX),                      // HandTipLeft
    Recipe::Landmark(lm::LEFT_THUMB),
    Recipe::Landmark(lm::RIGHT_INDEX),
    Recipe::Landmark(lm::RIGHT_THUMB),
];

/// The 25 joints of a pose [`CameraPose::validate`] passed, around the middle of the hips in
/// Kinect v2 camera axes, and the face's rotation when the head is seen. `None` if the pose
/// has not 33 landmarks.
pub fn joints_around_hips(
    pose: &CameraPose,
) -> Option<([RawJoint; JointId::COUNT], Option<glam::Quat>)> {
    let marks: &[shared::camera::Landmark; shared::camera::BLAZEPOSE_LANDMARKS] =
        pose.landmarks.as_slice().try_into().ok()?;
    let at = |i: usize| kinect_axes(marks[i].world_m);
    let seen = |i: usize| marks[i].visibility;
    let mut joints = [RawJoint::default(); JointId::COUNT];
    for (joint, recipe) in joints.iter_mut().zip(&RECIPE) {
        let (position_m, visibility) = match *recipe {
            Recipe::Landmark(a) => (at(a), seen(a)),
            Recipe::Middle(a, b) => (at(a).lerp(at(b), 0.5), seen(a).min(seen(b))),
            Recipe::Between(a, b, t) => (at(a).lerp(at(b), t), seen(a).min(seen(b))),
        };
        *joint = RawJoint {
            position_m,
            orientation: None,
            state: tracking_state(visibility),
        };
    }
    // The joints made from joints.
    let (base, shoulders, head) = (
        joints[JointId::SpineBase.index()],
        joints[JointId::SpineShoulder.index()],
        joints[JointId::Head.index()],
    );
    let made = |a: RawJoint, b: RawJoint, t: f32| RawJoint {
        position_m: a.position_m.lerp(b.position_m, t),
        orientation: None,
        state: a.state.min(b.state),
    };
    joints[JointId::SpineMid.index()] = made(base, shoulders, 0.5);
    joints[JointId::Neck.index()] = made(shoulders, head, 1.0 / 3.0);
    for (hand, wrist, index, pinky) in [
        (
            JointId::HandLeft,
            lm::LEFT_WRIST,
            lm::LEFT_INDEX,
            lm::LEFT_PINKY,
        ),
        (
            JointId::HandRight,
            lm::RIGHT_WRIST,
            lm::RIGHT_INDEX,
            lm::RIGHT_PINKY,
        ),
    ] {
        let knuckles = at(index).lerp(at(pinky), 0.5);
        joints[hand.index()] = RawJoint {
            position_m: at(wrist).lerp(knuckles, 0.5),
            orientation: None,
            state: tracking_state(seen(wrist).min(seen(index)).min(seen(pinky))),
        };
    }
    let sure = |i: usize| (seen(i) >= TRACKED_VISIBILITY).then(|| at(i));
    let face = (|| {
        face::from_points(
            sure(lm::LEFT_EAR)?,
            sure(lm::RIGHT_EAR)?,
            sure(lm::NOSE)?,
            sure(lm::LEFT_EYE).zip(sure(lm::RIGHT_EYE)),
        )
    })();
    Some((joints, face))
}

#[cfg(test)]
pub(crate) mod tests {
    use glam::Quat;
    use shared::camera::{BLAZEPOSE_LANDMARKS, Landmark};

    use super::*;

    /// A person in a T-pose facing the camera, turned `yaw_deg` to their left, as BlazePose's
    /// world landmarks (MediaPipe axes: +X the picture's right = the person's left, +Y down).
    pub(crate) fn t_pose(yaw_deg: f32) -> CameraPose {
        // Person-centred: +X their left, +Y up, +Z toward the camera (they face it).
        let points: [(usize, [f32; 3]); 27] = [
            (lm::NOSE, [0.0, 0.62, 0.10]),
            (lm::LEFT_EYE, [0.03, 0.66, 0.08]),
            (lm::RIGHT_EYE, [-0.03, 0.66, 0.08]),
            (lm::LEFT_EAR, [0.075, 0.64, 0.0]),
            (lm::RIGHT_EAR, [-0.075, 0.64, 0.0]),
            (lm::LEFT_SHOULDER, [0.19, 0.45, 0.0]),
            (lm::RIGHT_SHOULDER, [-0.19, 0.45, 0.0]),
            (lm::LEFT_ELBOW, [0.47, 0.45, 0.0]),
            (lm::RIGHT_ELBOW, [-0.47, 0.45, 0.0]),
            (lm::LEFT_WRIST, [0.72, 0.45, 0.0]),
            (lm::RIGHT_WRIST, [-0.72, 0.45, 0.0]),
            (lm::LEFT_PINKY, [0.80, 0.44, -0.01]),
            (lm::RIGHT_PINKY, [-0.80, 0.44, -0.01]),
            (lm::LEFT_INDEX, [0.81, 0.45, 0.02]),
            (lm::RIGHT_INDEX, [-0.81, 0.45, 0.02]),
            (lm::LEFT_THUMB, [0.77, 0.46, 0.04]),
            (lm::RIGHT_THUMB, [-0.77, 0.46, 0.04]),
            (lm::LEFT_HIP, [0.10, 0.0, 0.0]),
            (lm::RIGHT_HIP, [-0.10, 0.0, 0.0]),
            (lm::LEFT_KNEE, [0.10, -0.45, 0.0]),
            (lm::RIGHT_KNEE, [-0.10, -0.45, 0.0]),
            (lm::LEFT_ANKLE, [0.10, -0.88, 0.0]),
            (lm::RIGHT_ANKLE, [-0.10, -0.88, 0.0]),
            (lm::LEFT_HEEL, [0.10, -0.93, -0.05]),
            (lm::RIGHT_HEEL, [-0.10, -0.93, -0.05]),
            (lm::LEFT_FOOT_INDEX, [0.10, -0.95, 0.15]),
            (lm::RIGHT_FOOT_INDEX, [-0.10, -0.95, 0.15]),
        ];
        let turn = Quat::from_rotation_y(yaw_deg.to_radians());
        let mut landmarks = vec![
            Landmark {
                image: [0.5, 0.5],
                world_m: [0.0; 3],
                visibility: 0.99,
            };
            BLAZEPOSE_LANDMARKS
        ];
        for (i, p) in points {
            let person = turn * Vec3::from(p);
            // Person axes onto MediaPipe's: their left is the picture's right (+X), up is −Y,
            // toward the camera is −Z.
            landmarks[i].world_m = [person.x, -person.y, -person.z];
        }
        // The landmarks BlazePose has and we do not read (inner and outer eyes, mouth) sit on
        // the head.
        for i in [1, 3, 4, 6, 9, 10] {
            landmarks[i].world_m = landmarks[lm::NOSE].world_m;
        }
        CameraPose {
            t_micros: 0,
            aspect: 16.0 / 9.0,
            landmarks,
        }
    }

    #[test]
    fn a_t_pose_of_landmarks_is_a_t_pose_of_joints() {
        let pose = t_pose(0.0);
        assert_eq!(pose.validate(), Ok(()));
        let (joints, face) = joints_around_hips(&pose).unwrap();
        let p = |j: JointId| joints[j.index()].position_m;
        // The person's left is the Kinect's −X (they face the sensor); up is +Y.
        assert!(p(JointId::HandLeft).x < -0.7 && p(JointId::HandRight).x > 0.7);
        for (shoulder, hand) in [
            (JointId::ShoulderLeft, JointId::HandLeft),
            (JointId::ShoulderRight, JointId::HandRight),
        ] {
            let arm = p(hand) - p(shoulder);
            let from_level = arm.y.abs().atan2(arm.x.abs()).to_degrees();
            assert!(from_level < 2.0, "{hand:?} is {from_level:.1}° from level");
        }
        assert!(p(JointId::Head).y > p(JointId::Neck).y);
        assert!(p(JointId::Neck).y > p(JointId::SpineShoulder).y);
        assert!(p(JointId::SpineShoulder).y > p(JointId::SpineMid).y);
        assert!(p(JointId::SpineMid).y > p(JointId::SpineBase).y);
        assert!(p(JointId::SpineBase).length() < 1e-6, "around the hips");
        assert!(p(JointId::FootLeft).y < -0.9 && p(JointId::KneeRight).y < -0.4);
        assert!(joints.iter().all(|j| j.state == TrackingState::Tracked));
        // Facing the camera: the face tracker's identity.
        let face = face.unwrap();
        assert!(
            face.angle_between(Quat::IDENTITY).to_degrees() < 3.0,
            "{face}"
        );
    }

    #[test]
    fn visibility_makes_tracking_states_and_a_turned_head_turns_the_face() {
        let mut pose = t_pose(30.0);
        pose.landmarks[lm::LEFT_WRIST].visibility = 0.5;
        pose.landmarks[lm::RIGHT_KNEE].visibility = 0.1;
        let (joints, face) = joints_around_hips(&pose).unwrap();
        let state = |j: JointId| joints[j.index()].state;
        assert_eq!(state(JointId::WristLeft), TrackingState::Inferred);
        assert_eq!(
            state(JointId::HandLeft),
            TrackingState::Inferred,
            "made with the wrist"
        );
        assert_eq!(state(JointId::KneeRight), TrackingState::NotTracked);
        assert_eq!(state(JointId::ElbowLeft), TrackingState::Tracked);
        // Turned 30° to their left: the face looks toward the sensor's −X.
        let forward = face.unwrap() * Vec3::NEG_Z;
        let yaw = forward.x.atan2(-forward.z).to_degrees();
        assert!((yaw + 30.0).abs() < 3.0, "{yaw:.1}°");
        // A hidden nose: no face.
        pose.landmarks[lm::NOSE].visibility = 0.2;
        assert!(joints_around_hips(&pose).unwrap().1.is_none());
        // Not 33 landmarks: nothing.
        pose.landmarks.pop();
        assert!(joints_around_hips(&pose).is_none());
    }
}
