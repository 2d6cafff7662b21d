//! A performer's skeleton for a file another tool reads: each bone's joint placed from its
//! parent's in the T-pose, measured from a take's filtered joints. Pure.
//!
//! A bone's offset is where the sensor saw its joint relative to the parent's, turned back into
//! the parent's T-pose frame (`parent⁻¹ · (joint − parent joint)`, as VMC's local positions), and
//! the median of that over every frame where both joints were seen: a jittering or briefly
//! misplaced joint changes no bone's length. So the shoulders start where the chest does (the
//! Kinect's spine-shoulder joint) and the legs at the hip joints beside and below the hips.

use glam::Vec3;
use shared::avatar::mannequin;
use shared::humanoid::{HumanoidBone, HumanoidPose};
use shared::{JointId, StageJoint, TrackingState};

/// How far the top of the head is above the Kinect's head joint (the head's centre), metres:
/// the head's end site, which no sensor joint gives.
pub const HEAD_TOP_M: f32 = 0.10;

/// The skeleton of one performer in the T-pose facing +Z.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    /// Each bone's joint from its parent's, in the parent's T-pose frame, metres; the hips' is
    /// zero (the hips are placed by the pose).
    pub offsets_m: [Vec3; HumanoidBone::COUNT],
    /// For a bone without children (head, hands, feet), where its tip is from its joint in its
    /// own frame, metres.
    pub end_sites_m: [Option<Vec3>; HumanoidBone::COUNT],
    /// Bones never seen in the take, placed as the default mannequin's instead.
    pub unseen: Vec<HumanoidBone>,
}

/// Whether a bone has no children in the humanoid hierarchy.
pub fn is_end(bone: HumanoidBone) -> bool {
    !HumanoidBone::ALL.iter().any(|b| b.parent() == Some(bone))
}

/// The median of each component (the lower middle value for an even count).
fn median(samples: &mut [Vec3]) -> Option<Vec3> {
    if samples.is_empty() {
        return None;
    }
    let middle = (samples.len() - 1) / 2;
    let component = |get: fn(&Vec3) -> f32| {
        let mut values: Vec<f32> = samples.iter().map(get).collect();
        values.sort_by(f32::total_cmp);
        values[middle]
    };
    Some(Vec3::new(
        component(|v| v.x),
        component(|v| v.y),
        component(|v| v.z),
    ))
}

impl Skeleton {
    /// The default mannequin's skeleton (1.75 m).
    pub fn mannequin() -> Self {
        let heads = mannequin::rest_heads_m();
        let mut offsets_m = [Vec3::ZERO; HumanoidBone::COUNT];
        let mut end_sites_m = [None; HumanoidBone::COUNT];
        for bone in HumanoidBone::ALL {
            if let Some(parent) = bone.parent() {
                offsets_m[bone.index()] = heads[bone.index()] - heads[parent.index()];
            }
            if is_end(bone) {
                end_sites_m[bone.index()] = Some(match bone {
                    HumanoidBone::Head => Vec3::Y * HEAD_TOP_M,
                    HumanoidBone::LeftHand | HumanoidBone::RightHand => {
                        bone.rest_direction() * 0.08
                    }
                    _ => bone.rest_direction() * 0.16,
                });
            }
        }
        Self {
            offsets_m,
            end_sites_m,
            unseen: Vec::new(),
        }
    }

    /// Measures a performer from their solved poses and the filtered joints they were solved
    /// from. Bones never seen keep the mannequin's placement and are listed in `unseen`.
    pub fn measure<'a>(
        frames: impl IntoIterator<Item = (&'a HumanoidPose, &'a [StageJoint; JointId::COUNT])>,
    ) -> Self {
        let mut offsets: Vec<Vec<Vec3>> = vec![Vec::new(); HumanoidBone::COUNT];
        let mut ends: Vec<Vec<Vec3>> = vec![Vec::new(); HumanoidBone::COUNT];
        for (pose, joints) in frames {
            let seen = |j: JointId| joints[j.index()].state != TrackingState::NotTracked;
            let p = |j: JointId| joints[j.index()].position_m;
            for bone in HumanoidBone::ALL {
                let world = pose.bone_rotations[bone.index()];
                if let Some(parent) = bone.parent() {
                    let (from, to) = (parent.start_joint(), bone.start_joint());
                    if seen(from) && seen(to) {
                        let parent_world = pose.bone_rotations[parent.index()];
                        offsets[bone.index()].push(parent_world.inverse() * (p(to) - p(from)));
                    }
                }
                let (start, tail) = (bone.start_joint(), bone.kinect_joints().1);
                if is_end(bone) && start != tail && seen(start) && seen(tail) {
                    ends[bone.index()].push(world.inverse() * (p(tail) - p(start)));
                }
            }
        }
        let mut skeleton = Self::mannequin();
        for bone in HumanoidBone::ALL {
            let i = bone.index();
            if bone.parent().is_some() {
                match median(&mut offsets[i]) {
                    Some(offset) => skeleton.offsets_m[i] = offset,
                    None => skeleton.unseen.push(bone),
                }
            }
            if let Some(end) = median(&mut ends[i]) {
                skeleton.end_sites_m[i] = Some(end);
            }
        }
        skeleton
    }

    /// Every bone's joint in stage space for a pose (forward kinematics: a joint is its
    /// parent's plus the parent's world rotation applied to the offset).
    pub fn joint_positions(&self, pose: &HumanoidPose) -> [Vec3; HumanoidBone::COUNT] {
        let mut positions = [pose.hips_position_m; HumanoidBone::COUNT];
        for bone in HumanoidBone::ALL {
            if let Some(parent) = bone.parent() {
                positions[bone.index()] = positions[parent.index()]
                    + pose.bone_rotations[parent.index()] * self.offsets_m[bone.index()];
            }
        }
        positions
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    /// The joints of `skeleton` posed by `pose`, as a sensor would report them.
    fn observed(skeleton: &Skeleton, pose: &HumanoidPose) -> [StageJoint; JointId::COUNT] {
        let positions = skeleton.joint_positions(pose);
        let mut joints = [StageJoint {
            position_m: Vec3::ZERO,
            state: TrackingState::NotTracked,
        }; JointId::COUNT];
        for bone in HumanoidBone::ALL {
            joints[bone.start_joint().index()] = StageJoint {
                position_m: positions[bone.index()],
                state: TrackingState::Tracked,
            };
            if let (true, Some(end)) = (is_end(bone), skeleton.end_sites_m[bone.index()]) {
                let tail = bone.kinect_joints().1;
                if tail != bone.start_joint() {
                    joints[tail.index()] = StageJoint {
                        position_m: positions[bone.index()]
                            + pose.bone_rotations[bone.index()] * end,
                        state: TrackingState::Tracked,
                    };
                }
            }
        }
        joints
    }

    #[test]
    fn a_measured_skeleton_is_the_one_that_made_the_joints() {
        let mut truth = Skeleton::mannequin();
        // The sensor's shoulders start where its chest does.
        truth.offsets_m[HumanoidBone::LeftShoulder.index()] = Vec3::ZERO;
        truth.offsets_m[HumanoidBone::RightShoulder.index()] = Vec3::ZERO;
        truth.offsets_m[HumanoidBone::LeftLowerArm.index()] = Vec3::new(0.31, 0.0, 0.0);
        truth.offsets_m[HumanoidBone::RightUpperLeg.index()] = Vec3::new(-0.08, -0.06, 0.01);
        let mut poses = Vec::new();
        for i in 0..9 {
            let mut pose = HumanoidPose::rest(Vec3::new(0.1 * i as f32, 0.9, 0.0));
            for (b, q) in pose.bone_rotations.iter_mut().enumerate() {
                *q = Quat::from_euler(
                    glam::EulerRot::YXZ,
                    0.1 * (b + i) as f32,
                    0.05 * i as f32,
                    0.2,
                );
            }
            poses.push(pose);
        }
        let joints: Vec<_> = poses.iter().map(|p| observed(&truth, p)).collect();
        let measured = Skeleton::measure(poses.iter().zip(&joints));
        assert!(measured.unseen.is_empty());
        for bone in HumanoidBone::ALL {
            let i = bone.index();
            assert!(
                measured.offsets_m[i].distance(truth.offsets_m[i]) < 1e-5,
                "{bone:?}: {} against {}",
                measured.offsets_m[i],
                truth.offsets_m[i]
            );
        }
        for bone in [HumanoidBone::LeftHand, HumanoidBone::RightFoot] {
            let (m, t) = (
                measured.end_sites_m[bone.index()],
                truth.end_sites_m[bone.index()],
            );
            assert!(
                m.zip(t).is_some_and(|(m, t)| m.distance(t) < 1e-5),
                "{bone:?}"
            );
        }
    }

    #[test]
    fn a_bone_never_seen_keeps_the_mannequins_place_and_is_named() {
        let mut truth = Skeleton::mannequin();
        truth.offsets_m[HumanoidBone::LeftShoulder.index()] = Vec3::ZERO;
        truth.offsets_m[HumanoidBone::RightShoulder.index()] = Vec3::ZERO;
        let pose = HumanoidPose::rest(Vec3::new(0.0, 0.95, 0.0));
        let mut joints = observed(&truth, &pose);
        joints[JointId::KneeLeft.index()].state = TrackingState::NotTracked;
        let measured = Skeleton::measure([(&pose, &joints)]);
        assert_eq!(
            measured.unseen,
            vec![HumanoidBone::LeftLowerLeg, HumanoidBone::LeftFoot]
        );
        for (m, t) in measured.offsets_m.iter().zip(truth.offsets_m) {
            assert!(m.distance(t) < 1e-5);
        }
    }

    #[test]
    fn the_mannequin_in_its_t_pose_stands_where_its_model_does() {
        let heads = mannequin::rest_heads_m();
        let skeleton = Skeleton::mannequin();
        let positions = skeleton.joint_positions(&HumanoidPose::rest(heads[0]));
        for bone in HumanoidBone::ALL {
            assert!(
                positions[bone.index()].distance(heads[bone.index()]) < 1e-6,
                "{bone:?}"
            );
        }
    }
}
