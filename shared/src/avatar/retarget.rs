//! The normalized humanoid pose onto a rig. For every node, a rotation change from its bind
//! pose (`delta`), in model space:
//!
//! - the model's facing `F` (canonical T-pose axes → model axes: left, up, forward): a VRM's
//!   from its spec (y up, facing +z in 1.0, -z in 0.x); any other's from its bind pose: up from
//!   the hips to the head, left from the right to the left arm (or leg);
//! - a VRM's rest pose is its nodes as the file states them (the spec's T-pose), so `Q` only
//!   turns each bone from its skin's bind pose to that rest: posed as three-vrm poses it;
//! - any other rig's bones: a bind direction `d` from the bind positions of the bone and its
//!   next bone (a foot's toes; a head or a hand along its parent's line, never toward unrelated
//!   children), and `Q` turns the T-pose direction `F·r` onto it (an A-pose's arms, a foot's
//!   tilt);
//! - a mapped bone turns by `delta = F·W·F⁻¹·Q⁻¹`, with `W` the pose's world rotation; so its
//!   direction becomes `delta·d = F·W·r`, the pose's bone, whatever the rig's own axes;
//! - unmapped nodes turn with their parent; bones the rig lacks are skipped.
//!
//! Posed positions follow: `P(n) = P(parent) + delta(parent)·(bind(n) − bind(parent))`, and a
//! skinning matrix is `T(P(n))·delta(n)·T(−bind(n))`. A mapped bone that does not hang off its
//! humanoid parent in the rig (an IK rig's feet hang off the root) is moved as if it did, so feet
//! stay on the ends of the shins. The placement scales the model so its legs
//! are the performer's and puts its hips on the performer's, facing the audience.

use crate::JointId;
use crate::humanoid::{HumanoidBone, HumanoidPose};
use glam::{Mat3, Mat4, Quat, Vec3};

use super::fingers::{self, Finger};
use super::humanoid_map::MappingSource;
use super::rig::Rig;

/// What the retarget knows of a rig, computed once per model.
#[derive(Clone, Debug)]
pub struct Retarget {
    /// Canonical axes → model axes.
    pub facing: Quat,
    corrections: [Quat; HumanoidBone::COUNT],
    has_direction: [bool; HumanoidBone::COUNT],
    /// Each node's parent for posing: the rig's, except for mapped bones hung elsewhere.
    parents: Vec<Option<usize>>,
    order: Vec<usize>,
    /// Upper plus lower leg in the bind pose, model units.
    pub leg_length: f32,
    /// For each finger joint node: its hand (0 left, 1 right), finger, joint from the hand, and
    /// the axis it bends about toward the palm, model space.
    finger_joints: Vec<Option<FingerJoint>>,
}

/// A finger joint of the rig, and how it bends.
#[derive(Clone, Copy, Debug)]
struct FingerJoint {
    hand: usize,
    finger: Finger,
    segment: usize,
    axis: Vec3,
}

fn child_bone(bone: HumanoidBone) -> Option<HumanoidBone> {
    use HumanoidBone::*;
    Some(match bone {
        Hips => Spine,
        Spine => Chest,
        Chest => Neck,
        Neck => Head,
        LeftShoulder => LeftUpperArm,
        LeftUpperArm => LeftLowerArm,
        LeftLowerArm => LeftHand,
        RightShoulder => RightUpperArm,
        RightUpperArm => RightLowerArm,
        RightLowerArm => RightHand,
        LeftUpperLeg => LeftLowerLeg,
        LeftLowerLeg => LeftFoot,
        RightUpperLeg => RightLowerLeg,
        RightLowerLeg => RightFoot,
        Head | LeftHand | RightHand | LeftFoot | RightFoot => return None,
    })
}

impl Retarget {
    /// Studies a rig's bind pose.
    pub fn new(rig: &Rig) -> Self {
        use HumanoidBone::*;
        let position = |bone: HumanoidBone| rig.node(bone).map(|n| n.bind_position());
        let hips = position(Hips).unwrap_or(Vec3::ZERO);
        let top = position(Head)
            .or(position(Neck))
            .or(position(Chest))
            .or(position(Spine));
        let up = top
            .and_then(|t| (t - hips).try_normalize())
            .unwrap_or(Vec3::Y);
        let (facing, corrections, has_direction) = match rig.mapping {
            // The VRM spec defines the rest pose: the nodes as the file states them are the
            // T-pose, y up, facing +z (1.0) or -z (0.x). Every bone turns from there as the
            // stream says, as in three-vrm and every other VRM application, whatever the shape
            // of its nodes; the correction only turns it from its skin's bind pose to the rest.
            MappingSource::Vrm1 | MappingSource::Vrm0 => {
                let facing = if rig.mapping == MappingSource::Vrm0 {
                    Quat::from_rotation_y(std::f32::consts::PI)
                } else {
                    Quat::IDENTITY
                };
                let mut corrections = [Quat::IDENTITY; HumanoidBone::COUNT];
                let mut has_direction = [false; HumanoidBone::COUNT];
                for bone in HumanoidBone::ALL {
                    if let Some(node) = rig.node(bone) {
                        corrections[bone.index()] =
                            (node.rest_rotation() * node.bind_rotation().inverse()).normalize();
                        has_direction[bone.index()] = true;
                    }
                }
                (facing, corrections, has_direction)
            }
            MappingSource::Names | MappingSource::Topology => {
                let facing = facing_from_bind(rig, up);
                let (corrections, has_direction) = corrections_from_bind(rig, facing);
                (facing, corrections, has_direction)
            }
        };

        let mut parents: Vec<Option<usize>> = rig.nodes.iter().map(|n| n.parent).collect();
        let is_ancestor = |ancestor: usize, mut n: usize| {
            for _ in 0..rig.nodes.len() {
                match rig.nodes[n].parent {
                    Some(p) if p == ancestor => return true,
                    Some(p) => n = p,
                    None => return false,
                }
            }
            false
        };
        for bone in HumanoidBone::ALL {
            let (Some(node), Some(parent_node)) = (
                rig.humanoid[bone.index()],
                bone.parent().and_then(|p| rig.humanoid[p.index()]),
            ) else {
                continue;
            };
            if !is_ancestor(parent_node, node) && !is_ancestor(node, parent_node) {
                parents[node] = Some(parent_node);
            }
        }
        // Parents before children.
        let depths = depths(&parents);
        let mut order: Vec<usize> = (0..rig.nodes.len()).collect();
        order.sort_by_key(|&n| depths[n]);

        let leg = |upper: HumanoidBone, lower: HumanoidBone, foot: HumanoidBone| -> Option<f32> {
            let (a, b) = (position(upper)?, position(lower)?);
            Some(a.distance(b) + position(foot).map_or(a.distance(b), |f| b.distance(f)))
        };
        let leg_length = leg(LeftUpperLeg, LeftLowerLeg, LeftFoot)
            .or_else(|| leg(RightUpperLeg, RightLowerLeg, RightFoot))
            .or_else(|| {
                // A rig with one bone per leg: the hips' height above the lowest node.
                let lowest = rig
                    .nodes
                    .iter()
                    .map(|n| n.bind_position().dot(up))
                    .fold(f32::MAX, f32::min);
                Some(hips.dot(up) - lowest)
            })
            .filter(|l| *l > 1e-6)
            .unwrap_or(1.0);

        let finger_joints = finger_joints(rig, facing, &corrections);
        Self {
            facing,
            corrections,
            has_direction,
            parents,
            order,
            leg_length,
            finger_joints,
        }
    }

    /// Whether a bone's posed direction is defined by the rig (it has a child to point at).
    pub fn has_direction(&self, bone: HumanoidBone) -> bool {
        self.has_direction[bone.index()]
    }

    /// The rotation change of every node for `pose`, model space.
    pub fn deltas(&self, rig: &Rig, pose: &HumanoidPose) -> Vec<Quat> {
        let mut bone_of = vec![None; rig.nodes.len()];
        for bone in HumanoidBone::ALL {
            if let Some(node) = rig.humanoid[bone.index()] {
                bone_of[node] = Some(bone);
            }
        }
        let inverse_facing = self.facing.inverse();
        let mut deltas = vec![Quat::IDENTITY; rig.nodes.len()];
        for &node in &self.order {
            deltas[node] = match bone_of[node] {
                Some(bone) => {
                    let world = pose.bone_rotations[bone.index()];
                    (self.facing * world * inverse_facing * self.corrections[bone.index()])
                        .normalize()
                }
                None => {
                    let carried = self.parents[node].map_or(Quat::IDENTITY, |p| deltas[p]);
                    match self.finger_joints.get(node).copied().flatten() {
                        // The bend, in the bind pose's frame, before the hand's own turn.
                        Some(joint) => {
                            let shape = pose.hands[joint.hand];
                            let angle = fingers::bend_rad(shape, joint.finger, joint.segment);
                            (carried * Quat::from_axis_angle(joint.axis, angle)).normalize()
                        }
                        None => carried,
                    }
                }
            };
        }
        deltas
    }

    /// Posed positions of every node, model space.
    pub fn posed_positions(&self, rig: &Rig, deltas: &[Quat]) -> Vec<Vec3> {
        let mut positions: Vec<Vec3> = rig.nodes.iter().map(|n| n.bind_position()).collect();
        for &node in &self.order {
            if let Some(parent) = self.parents[node] {
                let offset = rig.nodes[node].bind_position() - rig.nodes[parent].bind_position();
                positions[node] = positions[parent] + deltas[parent] * offset;
            }
        }
        positions
    }

    /// The transform from posed model space to the stage: the model scaled so its legs are
    /// `performer_leg_m` long, turned to face the audience, its hips on the performer's.
    pub fn stage_from_model(&self, rig: &Rig, pose: &HumanoidPose, performer_leg_m: f32) -> Mat4 {
        let hips = rig
            .node(HumanoidBone::Hips)
            .map_or(Vec3::ZERO, |n| n.bind_position());
        let scale = performer_leg_m / self.leg_length;
        Mat4::from_translation(pose.hips_position_m)
            * Mat4::from_scale(Vec3::splat(scale))
            * Mat4::from_quat(self.facing.inverse())
            * Mat4::from_translation(-hips)
    }

    /// Skinning matrices (`mesh_from_bind`) for every node: `T(P)·delta·T(−bind)`.
    pub fn skin_matrices(&self, rig: &Rig, deltas: &[Quat], positions: &[Vec3]) -> Vec<Mat4> {
        rig.nodes
            .iter()
            .enumerate()
            .map(|(n, node)| {
                Mat4::from_translation(positions[n])
                    * Mat4::from_quat(deltas[n])
                    * Mat4::from_translation(-node.bind_position())
            })
            .collect()
    }
}

/// A rig's facing from its bind pose: up from the hips to the head, left from the right to
/// the left arm (or leg).
fn facing_from_bind(rig: &Rig, up: Vec3) -> Quat {
    use HumanoidBone::*;
    let position = |bone: HumanoidBone| rig.node(bone).map(|n| n.bind_position());
    let across = match (position(LeftUpperArm), position(RightUpperArm)) {
        (Some(l), Some(r)) => Some(l - r),
        _ => match (position(LeftUpperLeg), position(RightUpperLeg)) {
            (Some(l), Some(r)) => Some(l - r),
            _ => None,
        },
    };
    let left = across
        .and_then(|a| (a - up * a.dot(up)).try_normalize())
        .unwrap_or_else(|| up.any_orthonormal_vector());
    let forward = left.cross(up);
    Quat::from_mat3(&Mat3::from_cols(left, up, forward)).normalize()
}

/// Each mapped bone's correction (its T-pose direction onto its bind direction, inverted) for
/// a rig without a declared rest pose, and whether its direction is known. A bone points at
/// its mapped child; an end bone, which has none, at what the rig says of it: a foot at its
/// toes (the one child, or the one named so), a head or a hand along the line from its parent
/// bone, as that bone does — never at the mean of unrelated children (a stray node beside
/// `Head_End` tilted heads by 20 degrees).
fn corrections_from_bind(
    rig: &Rig,
    facing: Quat,
) -> ([Quat; HumanoidBone::COUNT], [bool; HumanoidBone::COUNT]) {
    use HumanoidBone::*;
    let position = |bone: HumanoidBone| rig.node(bone).map(|n| n.bind_position());
    let mut corrections = [Quat::IDENTITY; HumanoidBone::COUNT];
    let mut has_direction = [false; HumanoidBone::COUNT];
    for bone in HumanoidBone::ALL {
        let Some(node) = rig.humanoid[bone.index()] else {
            continue;
        };
        let here = rig.nodes[node].bind_position();
        let direction = match (bone, child_bone(bone).and_then(position)) {
            (_, Some(child)) => child - here,
            (LeftFoot | RightFoot, None) => match rig.toes(node) {
                Some(toes) => rig.nodes[toes].bind_position() - here,
                None => continue,
            },
            (_, None) => {
                // The nearest mapped bone above (the neck, else the chest…).
                let parent =
                    std::iter::successors(bone.parent(), |b| b.parent()).find_map(position);
                match parent {
                    Some(parent) => here - parent,
                    None => continue,
                }
            }
        };
        if let Some(direction) = direction.try_normalize() {
            let rest = facing * bone.rest_direction();
            corrections[bone.index()] = Quat::from_rotation_arc(rest, direction).inverse();
            has_direction[bone.index()] = true;
        }
    }
    (corrections, has_direction)
}

/// Each node's depth below its root, in one pass however long the chains (a 30 000-node chain
/// walked to the root from every node took seconds); a loop, which no valid file has, ends at
/// the length of the list.
fn depths(parents: &[Option<usize>]) -> Vec<usize> {
    const UNKNOWN: usize = usize::MAX;
    let mut depth = vec![UNKNOWN; parents.len()];
    let mut chain = Vec::new();
    for start in 0..parents.len() {
        chain.clear();
        let mut at = start;
        let base = loop {
            if depth[at] != UNKNOWN {
                break depth[at];
            }
            chain.push(at);
            match parents[at] {
                Some(parent) if chain.len() <= parents.len() => at = parent,
                _ => break 0usize.wrapping_sub(1),
            }
        };
        for (i, &node) in chain.iter().rev().enumerate() {
            depth[node] = base.wrapping_add(1 + i).min(parents.len());
        }
    }
    depth
}

/// Each finger joint node and how it bends toward the palm: about the axis across its own
/// direction and the palm's normal (the T-pose's palms face down, turned as the rig's hand is).
fn finger_joints(
    rig: &Rig,
    facing: Quat,
    corrections: &[Quat; HumanoidBone::COUNT],
) -> Vec<Option<FingerJoint>> {
    let mut joints = vec![None; rig.nodes.len()];
    for (hand, bone) in [(0, HumanoidBone::LeftHand), (1, HumanoidBone::RightHand)] {
        // The palm's normal, from the rig where it can tell: across the knuckles (index to
        // little finger) and along the hand; else the T-pose's palm down, turned as the rig's
        // hand is (its correction undone).
        let base = |finger: usize| {
            rig.fingers[hand][finger]
                .iter()
                .flatten()
                .next()
                .map(|&n| rig.nodes[n].bind_position())
        };
        // A rig without a hand bone hangs its palms off the forearm: the hand runs along it.
        let wrist = rig
            .node(bone)
            .or_else(|| bone.parent().and_then(|arm| rig.node(arm)))
            .map(|n| n.bind_position());
        let knuckles = base(1).zip(base(4).or(base(3)));
        let from_rig = knuckles.zip(wrist).and_then(|((index, little), wrist)| {
            let along = ((index + little) * 0.5 - wrist).try_normalize()?;
            let across = little - index;
            let normal = across.cross(along);
            (if hand == 0 { normal } else { -normal }).try_normalize()
        });
        let palm = from_rig
            .unwrap_or_else(|| corrections[bone.index()].inverse() * (facing * Vec3::NEG_Y));
        for (finger_index, finger) in Finger::ALL.into_iter().enumerate() {
            let chain = rig.fingers[hand][finger_index];
            for segment in 0..3 {
                let Some(node) = chain[segment] else {
                    continue;
                };
                let here = rig.nodes[node].bind_position();
                let next = chain
                    .get(segment + 1)
                    .copied()
                    .flatten()
                    .or_else(|| rig.nodes[node].children.first().copied())
                    .map(|n| rig.nodes[n].bind_position());
                let from_parent = rig.nodes[node]
                    .parent
                    .map(|p| here - rig.nodes[p].bind_position());
                let direction = next
                    .map(|n| n - here)
                    .or(from_parent)
                    .and_then(Vec3::try_normalize);
                let Some(axis) = direction.and_then(|d| d.cross(palm).try_normalize()) else {
                    continue;
                };
                if let Some(slot) = joints.get_mut(node) {
                    *slot = Some(FingerJoint {
                        hand,
                        finger,
                        segment,
                        axis,
                    });
                }
            }
        }
    }
    joints
}

/// The performer's leg length (hip to knee to ankle, mean of both sides) from stage joints.
pub fn performer_leg_m(joints: &[crate::StageJoint; JointId::COUNT]) -> f32 {
    let p = |j: JointId| joints[j.index()].position_m;
    let left = p(JointId::HipLeft).distance(p(JointId::KneeLeft))
        + p(JointId::KneeLeft).distance(p(JointId::AnkleLeft));
    let right = p(JointId::HipRight).distance(p(JointId::KneeRight))
        + p(JointId::KneeRight).distance(p(JointId::AnkleRight));
    ((left + right) / 2.0).max(0.1)
}
