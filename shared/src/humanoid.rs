//! The normalized humanoid pose on the wire: the hips' position and a world rotation per VRM
//! humanoid bone, where identity means the VRM 1.0 T-pose facing +Z (the model's left arm along
//! +X). A renderer maps it onto any rig without knowing the sensor.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::body::JointId;

/// The humanoid bones the pose carries (the VRM humanoid names, without fingers, eyes and toes).
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[expect(missing_docs, reason = "The names are VRM's own.")]
pub enum HumanoidBone {
    Hips,
    Spine,
    Chest,
    Neck,
    Head,
    LeftShoulder,
    LeftUpperArm,
    LeftLowerArm,
    LeftHand,
    RightShoulder,
    RightUpperArm,
    RightLowerArm,
    RightHand,
    LeftUpperLeg,
    LeftLowerLeg,
    LeftFoot,
    RightUpperLeg,
    RightLowerLeg,
    RightFoot,
}

impl HumanoidBone {
    /// Number of bones.
    pub const COUNT: usize = 19;

    /// Every bone, parents before children.
    pub const ALL: [Self; Self::COUNT] = [
        Self::Hips,
        Self::Spine,
        Self::Chest,
        Self::Neck,
        Self::Head,
        Self::LeftShoulder,
        Self::LeftUpperArm,
        Self::LeftLowerArm,
        Self::LeftHand,
        Self::RightShoulder,
        Self::RightUpperArm,
        Self::RightLowerArm,
        Self::RightHand,
        Self::LeftUpperLeg,
        Self::LeftLowerLeg,
        Self::LeftFoot,
        Self::RightUpperLeg,
        Self::RightLowerLeg,
        Self::RightFoot,
    ];

    /// The bone's index, `0..COUNT`.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The VRM humanoid bone name (`leftUpperArm`).
    pub fn vrm_name(self) -> &'static str {
        use HumanoidBone::*;
        match self {
            Hips => "hips",
            Spine => "spine",
            Chest => "chest",
            Neck => "neck",
            Head => "head",
            LeftShoulder => "leftShoulder",
            LeftUpperArm => "leftUpperArm",
            LeftLowerArm => "leftLowerArm",
            LeftHand => "leftHand",
            RightShoulder => "rightShoulder",
            RightUpperArm => "rightUpperArm",
            RightLowerArm => "rightLowerArm",
            RightHand => "rightHand",
            LeftUpperLeg => "leftUpperLeg",
            LeftLowerLeg => "leftLowerLeg",
            LeftFoot => "leftFoot",
            RightUpperLeg => "rightUpperLeg",
            RightLowerLeg => "rightLowerLeg",
            RightFoot => "rightFoot",
        }
    }

    /// The Unity `HumanBodyBones` name (`LeftUpperArm`): the bone names of VMC and of our BVH.
    pub fn unity_name(self) -> &'static str {
        use HumanoidBone::*;
        match self {
            Hips => "Hips",
            Spine => "Spine",
            Chest => "Chest",
            Neck => "Neck",
            Head => "Head",
            LeftShoulder => "LeftShoulder",
            LeftUpperArm => "LeftUpperArm",
            LeftLowerArm => "LeftLowerArm",
            LeftHand => "LeftHand",
            RightShoulder => "RightShoulder",
            RightUpperArm => "RightUpperArm",
            RightLowerArm => "RightLowerArm",
            RightHand => "RightHand",
            LeftUpperLeg => "LeftUpperLeg",
            LeftLowerLeg => "LeftLowerLeg",
            LeftFoot => "LeftFoot",
            RightUpperLeg => "RightUpperLeg",
            RightLowerLeg => "RightLowerLeg",
            RightFoot => "RightFoot",
        }
    }

    /// The parent bone; `None` for the hips.
    pub const fn parent(self) -> Option<Self> {
        use HumanoidBone::*;
        Some(match self {
            Hips => return None,
            Spine | LeftUpperLeg | RightUpperLeg => Hips,
            Chest => Spine,
            Neck | LeftShoulder | RightShoulder => Chest,
            Head => Neck,
            LeftUpperArm => LeftShoulder,
            LeftLowerArm => LeftUpperArm,
            LeftHand => LeftLowerArm,
            RightUpperArm => RightShoulder,
            RightLowerArm => RightUpperArm,
            RightHand => RightLowerArm,
            LeftLowerLeg => LeftUpperLeg,
            LeftFoot => LeftLowerLeg,
            RightLowerLeg => RightUpperLeg,
            RightFoot => RightLowerLeg,
        })
    }

    /// The Kinect joints at the bone's head and tail: the bone points from one to the other.
    pub const fn kinect_joints(self) -> (JointId, JointId) {
        use HumanoidBone::*;
        use JointId as J;
        match self {
            Hips => (J::SpineBase, J::SpineMid),
            Spine => (J::SpineMid, J::SpineShoulder),
            Chest => (J::SpineShoulder, J::Neck),
            Neck => (J::Neck, J::Head),
            // The head has no joint above it: it points on from the neck.
            Head => (J::Neck, J::Head),
            LeftShoulder => (J::SpineShoulder, J::ShoulderLeft),
            LeftUpperArm => (J::ShoulderLeft, J::ElbowLeft),
            LeftLowerArm => (J::ElbowLeft, J::WristLeft),
            LeftHand => (J::WristLeft, J::HandLeft),
            RightShoulder => (J::SpineShoulder, J::ShoulderRight),
            RightUpperArm => (J::ShoulderRight, J::ElbowRight),
            RightLowerArm => (J::ElbowRight, J::WristRight),
            RightHand => (J::WristRight, J::HandRight),
            LeftUpperLeg => (J::HipLeft, J::KneeLeft),
            LeftLowerLeg => (J::KneeLeft, J::AnkleLeft),
            LeftFoot => (J::AnkleLeft, J::FootLeft),
            RightUpperLeg => (J::HipRight, J::KneeRight),
            RightLowerLeg => (J::KneeRight, J::AnkleRight),
            RightFoot => (J::AnkleRight, J::FootRight),
        }
    }

    /// The Kinect joint at the bone's root, where it turns: the first of
    /// [`Self::kinect_joints`], except the head's, which is the Kinect's head joint (the head's
    /// direction runs on from the neck, but it turns where the neck ends).
    pub const fn start_joint(self) -> JointId {
        match self {
            Self::Head => JointId::Head,
            other => other.kinect_joints().0,
        }
    }

    /// The bone's direction in the T-pose facing +Z (the model's left is +X). A foot points
    /// from the ankle to the ball of the foot, [`FOOT_PITCH_DEG`] below the horizontal: so a
    /// performer standing as usual has feet at rest, which is how a VRM or Unity rig's feet
    /// stand in their rest pose (flat, not toes into the floor).
    pub fn rest_direction(self) -> Vec3 {
        use HumanoidBone::*;
        match self {
            Hips | Spine | Chest | Neck | Head => Vec3::Y,
            LeftShoulder | LeftUpperArm | LeftLowerArm | LeftHand => Vec3::X,
            RightShoulder | RightUpperArm | RightLowerArm | RightHand => Vec3::NEG_X,
            LeftUpperLeg | LeftLowerLeg | RightUpperLeg | RightLowerLeg => Vec3::NEG_Y,
            LeftFoot | RightFoot => {
                let (sin, cos) = FOOT_PITCH_DEG.to_radians().sin_cos();
                Vec3::new(0.0, -sin, cos)
            }
        }
    }
}

/// How far below the hips' horizontal a performer's ankle-to-foot line points as they stand,
/// degrees: the median over the four real Kinect v2 recordings in ../shared/data/skeletons
/// (1 628 foot-frames; each recording's own median lies between 14 and 43). The feet's rest.
pub const FOOT_PITCH_DEG: f32 = 31.0;

/// What a hand's fingers do, smoothed: 0..1 each.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HandShape {
    /// 0 an open hand, 1 a fist.
    pub grip: f32,
    /// How far the index and middle fingers stay out of the fist (the Kinect's "lasso").
    pub point: f32,
}

impl HandShape {
    /// An open hand.
    pub const OPEN: Self = Self {
        grip: 0.0,
        point: 0.0,
    };
    /// A fist.
    pub const FIST: Self = Self {
        grip: 1.0,
        point: 0.0,
    };
    /// Index and middle finger out, the rest closed.
    pub const LASSO: Self = Self {
        grip: 1.0,
        point: 1.0,
    };

    /// Whether both values are in 0..1.
    pub fn is_valid(self) -> bool {
        (0.0..=1.0).contains(&self.grip) && (0.0..=1.0).contains(&self.point)
    }
}

/// A performer's pose, independent of any model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HumanoidPose {
    /// The hips (Kinect SpineBase) in stage space, metres.
    pub hips_position_m: Vec3,
    /// World rotation of each normalized bone, in [`HumanoidBone`] order; identity = T-pose
    /// facing +Z. Consecutive frames stay in one hemisphere (no sign flips).
    pub bone_rotations: [Quat; HumanoidBone::COUNT],
    /// The left and right hand's fingers (rigs with finger bones curl them).
    pub hands: [HandShape; 2],
}

impl HumanoidPose {
    /// The T-pose at `hips_position_m`, hands open.
    pub fn rest(hips_position_m: Vec3) -> Self {
        Self {
            hips_position_m,
            bone_rotations: [Quat::IDENTITY; HumanoidBone::COUNT],
            hands: [HandShape::OPEN; 2],
        }
    }

    /// Whether every number is finite and in range, and every rotation a unit quaternion.
    pub fn is_valid(&self) -> bool {
        self.hips_position_m.is_finite()
            && self
                .bone_rotations
                .iter()
                .all(|q| q.is_finite() && (q.length() - 1.0).abs() < 1e-3)
            && self.hands.iter().all(|h| h.is_valid())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parents_come_first_and_the_hierarchy_is_vrms() {
        for (i, bone) in HumanoidBone::ALL.iter().enumerate() {
            assert_eq!(bone.index(), i);
            if let Some(parent) = bone.parent() {
                assert!(parent.index() < i, "{}", bone.vrm_name());
            }
        }
        assert_eq!(
            HumanoidBone::LeftHand.parent(),
            Some(HumanoidBone::LeftLowerArm)
        );
        assert!(HumanoidPose::rest(Vec3::ZERO).is_valid());
    }
}
