//! A slot's performer as one VMC bundle (the Virtual Motion Capture protocol, OSC over UDP, as
//! VSeeFace, Warudo, VNyan and VMagicMirror receive it): `/VMC/Ext/Root/Pos`, a
//! `/VMC/Ext/Bone/Pos` for every bone the pose has, `/VMC/Ext/OK` and `/VMC/Ext/T`. Pure.
//!
//! VMC values are Unity's: left-handed, y up, z forward, metres, quaternions x, y, z, w, each
//! bone's transform local to its parent. The stage's axes are right-handed with the performer
//! at rest facing +z and their left at +x, so a point turns into Unity's as (−x, y, z) and a
//! rotation as (x, −y, −z, w) (UniVRM's `ReverseX`). A bone's local rotation is its parent's
//! world rotation undone, then its own (`parent⁻¹ · bone`: the pose's rotations are from the
//! T-pose, which is the rest of a normalized humanoid); its local position is the performer's
//! own offset from the parent's joint in the parent's turned frame. The hips are placed
//! relative to the root, which stays at the origin.

use glam::{Quat, Vec3};
use rosc::{OscBundle, OscMessage, OscPacket, OscTime, OscType};
use shared::humanoid::{HumanoidBone, HumanoidPose};
use shared::{JointId, SlotFrame, SlotState, StageJoint};

/// A stage point in Unity's axes.
pub fn unity_point(p: Vec3) -> Vec3 {
    Vec3::new(-p.x, p.y, p.z)
}

/// A stage rotation in Unity's axes.
pub fn unity_rotation(q: Quat) -> Quat {
    Quat::from_xyzw(q.x, -q.y, -q.z, q.w)
}

/// Each bone's local transform (Unity axes): position, rotation.
pub fn local_transforms(
    pose: &HumanoidPose,
    joints: &[StageJoint; JointId::COUNT],
) -> [(Vec3, Quat); HumanoidBone::COUNT] {
    let mut local = [(Vec3::ZERO, Quat::IDENTITY); HumanoidBone::COUNT];
    for bone in HumanoidBone::ALL {
        let world = pose.bone_rotations[bone.index()];
        local[bone.index()] = match bone.parent() {
            None => (pose.hips_position_m, world),
            Some(parent) => {
                let parent_world = pose.bone_rotations[parent.index()];
                let offset = joints[bone.start_joint().index()].position_m
                    - joints[parent.start_joint().index()].position_m;
                (
                    parent_world.inverse() * offset,
                    (parent_world.inverse() * world).normalize(),
                )
            }
        };
    }
    local.map(|(p, q)| (unity_point(p), unity_rotation(q)))
}

fn transform_message(address: &str, name: &str, (p, q): (Vec3, Quat)) -> OscPacket {
    OscPacket::Message(OscMessage {
        addr: address.to_owned(),
        args: vec![
            OscType::String(name.to_owned()),
            OscType::Float(p.x),
            OscType::Float(p.y),
            OscType::Float(p.z),
            OscType::Float(q.x),
            OscType::Float(q.y),
            OscType::Float(q.z),
            OscType::Float(q.w),
        ],
    })
}

/// The bundle for `slot` at `time_s` (the bridge's clock, seconds): its performer's bones when
/// it has a pose, and whether they are tracked now (`/VMC/Ext/OK` loaded 1, calibrated 3,
/// normal mode 0, tracking 1 or 0).
pub fn bundle(slot: &SlotFrame, time_s: f32) -> OscPacket {
    let mut content = Vec::with_capacity(HumanoidBone::COUNT + 3);
    if let (Some(pose), Some(joints)) = (&slot.pose, &slot.joints) {
        content.push(transform_message(
            "/VMC/Ext/Root/Pos",
            "root",
            (Vec3::ZERO, Quat::IDENTITY),
        ));
        let local = local_transforms(pose, joints);
        for bone in HumanoidBone::ALL {
            content.push(transform_message(
                "/VMC/Ext/Bone/Pos",
                bone.unity_name(),
                local[bone.index()],
            ));
        }
    }
    let tracking = matches!(slot.state, SlotState::Tracked | SlotState::Entering);
    content.push(OscPacket::Message(OscMessage {
        addr: "/VMC/Ext/OK".to_owned(),
        args: vec![
            OscType::Int(1),
            OscType::Int(3),
            OscType::Int(0),
            OscType::Int(i32::from(tracking)),
        ],
    }));
    content.push(OscPacket::Message(OscMessage {
        addr: "/VMC/Ext/T".to_owned(),
        args: vec![OscType::Float(time_s)],
    }));
    OscPacket::Bundle(OscBundle {
        // "Immediately", as VMC senders stamp their bundles.
        timetag: OscTime {
            seconds: 0,
            fractional: 1,
        },
        content,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mirror_is_its_own_inverse_and_keeps_angles() {
        let q = Quat::from_euler(glam::EulerRot::YXZ, 0.3, -0.7, 1.1);
        assert!(unity_rotation(unity_rotation(q)).abs_diff_eq(q, 1e-6));
        // A turn about y to the performer's left (+x toward +z) is a turn the other way in a
        // left-handed frame seen the same way: the angle stays, the sense flips.
        let left = Quat::from_rotation_y(0.5);
        let unity = unity_rotation(left);
        assert!((unity.angle_between(Quat::IDENTITY) - 0.5).abs() < 1e-5);
        let p = Vec3::new(0.2, 1.0, 0.4);
        assert!(unity_point(left * p).abs_diff_eq(
            // Unity's rotation applied to Unity's point, by hand (glam's maths is the same
            // whichever handedness the numbers mean).
            unity * unity_point(p),
            1e-5
        ));
    }
}
