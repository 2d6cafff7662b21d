//! Feet on the floor. Which of a model's vertices are its feet (skinned mostly to a foot bone or
//! below it), where the lowest of them is once posed, and how high the performer's soles are:
//! the placement puts the model's lowest foot there, so that a rig whose legs, ankles or soles
//! are not the performer's neither floats nor sinks.

use glam::{Mat4, Vec3};

use super::mesh::SkinnedMesh;
use super::rig::Rig;
use crate::humanoid::HumanoidBone;
use crate::{JointId, StageJoint, TrackingState};

/// How high a Kinect's foot joint (the ball of the foot) is above the sole of a standing
/// performer, metres; the demo's performers alike.
pub const STANDING_FOOT_JOINT_M: f32 = 0.05;

/// The vertices of each foot (left, right) as (mesh, vertex) indices.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FeetVertices {
    feet: [Vec<(u32, u32)>; 2],
}

impl FeetVertices {
    /// Finds the vertices skinned more than half to each foot bone or any node below it.
    pub fn find(rig: &Rig, meshes: &[SkinnedMesh]) -> Self {
        let below = |bone: HumanoidBone| -> Vec<usize> {
            let Some(root) = rig.humanoid[bone.index()] else {
                return Vec::new();
            };
            let mut nodes = vec![root];
            let mut k = 0;
            while let Some(&node) = nodes.get(k) {
                if let Some(n) = rig.nodes.get(node) {
                    nodes.extend(n.children.iter().copied());
                }
                k += 1;
            }
            nodes
        };
        let feet = [HumanoidBone::LeftFoot, HumanoidBone::RightFoot].map(|foot| {
            let nodes = below(foot);
            let mut picked = Vec::new();
            if nodes.is_empty() {
                return picked;
            }
            for (m, mesh) in meshes.iter().enumerate() {
                for (v, vertex) in mesh.vertices.iter().enumerate() {
                    let weight: f32 = vertex
                        .joints
                        .iter()
                        .zip(vertex.weights)
                        .filter(|(j, _)| {
                            mesh.joint_nodes
                                .get(**j as usize)
                                .is_some_and(|n| nodes.contains(n))
                        })
                        .map(|(_, w)| w)
                        .sum();
                    if weight > 0.5 {
                        picked.push((m as u32, v as u32));
                    }
                }
            }
            picked
        });
        Self { feet }
    }

    /// Whether both feet were found.
    pub fn found(&self) -> bool {
        self.feet.iter().all(|f| !f.is_empty())
    }

    /// The skinned positions of one foot's vertices (0 left, 1 right) under `palettes`.
    pub fn posed(&self, foot: usize, meshes: &[SkinnedMesh], palettes: &[Vec<Mat4>]) -> Vec<Vec3> {
        self.feet
            .get(foot)
            .into_iter()
            .flatten()
            .filter_map(|&(m, v)| {
                let vertex = meshes.get(m as usize)?.vertices.get(v as usize)?;
                Some(vertex.skinned_position(palettes.get(m as usize)?))
            })
            .collect()
    }

    /// The middle of each foot's vertices under `palettes`.
    pub fn centres(&self, meshes: &[SkinnedMesh], palettes: &[Vec<Mat4>]) -> [Option<Vec3>; 2] {
        std::array::from_fn(|foot| {
            let points = self.posed(foot, meshes, palettes);
            (!points.is_empty()).then(|| points.iter().copied().sum::<Vec3>() / points.len() as f32)
        })
    }

    /// The height of the lowest foot vertex under `palettes`, if the model has feet.
    pub fn lowest_y(&self, meshes: &[SkinnedMesh], palettes: &[Vec<Mat4>]) -> Option<f32> {
        (0..2)
            .flat_map(|foot| self.posed(foot, meshes, palettes))
            .map(|p| p.y)
            .reduce(f32::min)
    }
}

/// Where the performer's soles are: on the floor (0) while their lower foot joint is at or below
/// a standing foot's height, else as far above it as that joint rose (a jump, a foot lifted).
pub fn sole_height_m(joints: &[StageJoint; JointId::COUNT]) -> f32 {
    [
        JointId::FootLeft,
        JointId::FootRight,
        JointId::AnkleLeft,
        JointId::AnkleRight,
    ]
    .iter()
    .map(|j| joints[j.index()])
    .filter(|j| j.state != TrackingState::NotTracked)
    .take(2)
    .map(|j| j.position_m.y)
    .reduce(f32::min)
    .map_or(0.0, |lowest| (lowest - STANDING_FOOT_JOINT_M).max(0.0))
}

/// A performer's foot is planted while the sensor's foot joint is below this height...
pub const PLANTED_BELOW_M: f32 = 0.08;
/// ...and moves slower than this on the floor, m/s.
pub const PLANTED_SLOWER_M_S: f32 = 0.2;
/// The lock's offset fades with this time constant once no foot is planted, seconds.
const UNLOCK_S: f32 = 0.25;
/// The lock never takes an avatar farther than this from where its hips put it, metres.
const MAX_LOCK_M: f32 = 0.3;
/// The lock's offset moves at most this fast (a hand-over from one foot to the other glides),
/// m/s.
const LOCK_GLIDE_M_S: f32 = 1.0;

/// Which of a performer's feet are planted, from their foot joints frame to frame.
#[derive(Clone, Debug, Default)]
pub struct PlantDetector {
    last: Option<(u64, [Vec3; 2])>,
}

impl PlantDetector {
    /// The feet (left, right) planted at `t_micros`.
    pub fn update(&mut self, t_micros: u64, joints: &[StageJoint; JointId::COUNT]) -> [bool; 2] {
        let feet = [JointId::FootLeft, JointId::FootRight].map(|j| joints[j.index()].position_m);
        let planted = match self.last {
            Some((t0, before)) if t_micros > t0 => {
                let dt = (t_micros - t0) as f32 * 1e-6;
                std::array::from_fn(|k| {
                    let speed = before[k].with_y(0.0).distance(feet[k].with_y(0.0)) / dt;
                    feet[k].y < PLANTED_BELOW_M && speed < PLANTED_SLOWER_M_S
                })
            }
            _ => [false; 2],
        };
        self.last = Some((t_micros, feet));
        planted
    }
}

/// Keeps a planted foot of an avatar where it was planted, whatever the model's legs: a
/// horizontal offset of the whole avatar, following the foot planted first, gliding over when
/// it lifts and another holds, fading once none does; never more than 30 cm.
#[derive(Clone, Debug, Default)]
pub struct FootLock {
    /// Per foot, where it was shown when planted (stage space, y = 0).
    anchors: [Option<Vec3>; 2],
    /// The foot the lock follows.
    lead: Option<usize>,
    offset: Vec3,
    last_micros: Option<u64>,
}

impl FootLock {
    /// The horizontal offset to add to the avatar at `t_micros`, given which feet are planted
    /// and where the avatar's feet are without it (stage space).
    pub fn update(&mut self, t_micros: u64, planted: [bool; 2], feet: [Option<Vec3>; 2]) -> Vec3 {
        let dt = self
            .last_micros
            .map_or(0.0, |t0| t_micros.saturating_sub(t0) as f32 * 1e-6)
            .min(0.5);
        self.last_micros = Some(t_micros);
        for k in 0..2 {
            match (planted[k], feet[k]) {
                (true, Some(foot)) => {
                    if self.anchors[k].is_none() {
                        self.anchors[k] = Some((foot + self.offset).with_y(0.0));
                    }
                }
                _ => self.anchors[k] = None,
            }
        }
        if self.lead.is_none_or(|k| self.anchors[k].is_none()) {
            self.lead = (0..2).find(|&k| self.anchors[k].is_some());
        }
        let target = match self.lead.zip(self.lead.and_then(|k| feet[k])) {
            Some((k, foot)) => self.anchors[k].map_or(Vec3::ZERO, |a| (a - foot).with_y(0.0)),
            None => self.offset * (-dt / UNLOCK_S).exp(),
        };
        let step = (target - self.offset).clamp_length_max(LOCK_GLIDE_M_S * dt.max(1e-3));
        self.offset = (self.offset + step).clamp_length_max(MAX_LOCK_M);
        self.offset
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn standing(foot_y: f32) -> [StageJoint; JointId::COUNT] {
        let mut joints = [StageJoint {
            position_m: Vec3::new(0.0, 1.0, 0.0),
            state: TrackingState::Tracked,
        }; JointId::COUNT];
        joints[JointId::FootLeft.index()].position_m.y = foot_y;
        joints[JointId::FootRight.index()].position_m.y = foot_y + 0.3;
        joints
    }

    #[test]
    fn soles_are_on_the_floor_until_the_lower_foot_rises() {
        assert_eq!(sole_height_m(&standing(0.04)), 0.0);
        assert_eq!(
            sole_height_m(&standing(-0.08)),
            0.0,
            "a floor set a little high"
        );
        assert!(
            (sole_height_m(&standing(0.35)) - 0.30).abs() < 1e-5,
            "a jump"
        );
    }

    #[test]
    fn the_mannequins_feet_are_found_and_stand_on_its_floor() {
        let model = crate::avatar::model::AvatarModel::load(
            &crate::avatar::mannequin::mannequin_glb([0.5; 3]),
            &|_| None,
        )
        .expect("the mannequin loads");
        assert!(model.feet.found());
        let pose = crate::humanoid::HumanoidPose::rest(Vec3::new(0.0, 0.95, 0.0));
        let palettes = model.palettes_on_floor(&pose, 0.84, 0.0);
        let lowest = model.feet.lowest_y(&model.meshes, &palettes).expect("feet");
        assert!(lowest.abs() < 1e-4, "{lowest}");
        let raised = model.palettes_on_floor(&pose, 0.84, 0.25);
        let lowest = model.feet.lowest_y(&model.meshes, &raised).expect("feet");
        assert!((lowest - 0.25).abs() < 1e-4, "{lowest}");
    }

    #[test]
    fn a_planted_foot_stays_put_while_the_model_slides_and_lets_go_when_lifted() {
        let mut lock = FootLock::default();
        let mut t = 0u64;
        // The avatar's left foot slides 1 cm a frame under a planted performer's foot.
        for i in 0..20 {
            let foot = Vec3::new(0.01 * i as f32, 0.0, 0.0);
            let offset = lock.update(t, [true, false], [Some(foot), Some(Vec3::X)]);
            assert!(
                (foot + offset).length() < 0.035,
                "frame {i}: {}",
                foot + offset
            );
            t += 33_333;
        }
        // Lifted: the offset fades away.
        let mut offset = Vec3::ONE;
        for _ in 0..30 {
            offset = lock.update(t, [false, false], [Some(Vec3::ZERO), Some(Vec3::X)]);
            t += 33_333;
        }
        assert!(offset.length() < 0.01, "{offset}");
    }

    #[test]
    fn a_foot_is_planted_when_low_and_still() {
        let mut detector = PlantDetector::default();
        let mut joints = standing(0.04);
        assert_eq!(detector.update(0, &joints), [false, false], "no speed yet");
        assert_eq!(
            detector.update(33_333, &joints),
            [true, false],
            "the right foot is up"
        );
        joints[JointId::FootLeft.index()].position_m.x += 0.05;
        assert_eq!(detector.update(66_666, &joints), [false, false], "1.5 m/s");
    }
}
