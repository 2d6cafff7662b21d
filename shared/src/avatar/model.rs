//! A loaded avatar: its rig, what the retarget knows of it, and its skinned meshes; per frame,
//! the joint palettes (`stage_from_bind` per skin joint) the GPU skins with.

use crate::humanoid::HumanoidPose;
use glam::{Mat4, Vec3};

use super::feet::{FeetVertices, FootLock};
use super::mesh::{MeshSet, SkinnedMesh, load_skinned_meshes};
use super::retarget::Retarget;
use super::rig::{ExternalLoader, Rig};
use super::texture::TextureData;
use super::{AvatarError, Stop};

/// A model ready to be posed.
#[derive(Clone, Debug)]
pub struct AvatarModel {
    /// The skeleton.
    pub rig: Rig,
    /// The retarget's view of it.
    pub retarget: Retarget,
    /// The skinned meshes.
    pub meshes: Vec<SkinnedMesh>,
    /// Their base colour textures.
    pub textures: Vec<TextureData>,
    /// What of the file could not be used without making the model unusable.
    pub warnings: Vec<String>,
    /// Its feet, to stand it on the floor.
    pub feet: FeetVertices,
}

impl AvatarModel {
    /// Loads a `.glb`, `.gltf` or `.vrm` file.
    pub fn load(bytes: &[u8], external: ExternalLoader<'_>) -> Result<Self, AvatarError> {
        Self::load_stoppable(bytes, external, super::NEVER_STOP)
    }

    /// Loads a model as [`AvatarModel::load`] does, giving up when `stop` says so.
    pub fn load_stoppable(
        bytes: &[u8],
        external: ExternalLoader<'_>,
        stop: Stop<'_>,
    ) -> Result<Self, AvatarError> {
        let rig = Rig::load(bytes, external)?;
        let bind_world: Vec<Mat4> = rig.nodes.iter().map(|n| n.bind_world).collect();
        let MeshSet {
            meshes,
            textures,
            warnings,
        } = load_skinned_meshes(bytes, external, &bind_world, stop)?;
        if meshes.is_empty() {
            return Err(AvatarError::NotHumanoid(
                "the model has no skinned mesh".to_owned(),
            ));
        }
        let retarget = Retarget::new(&rig);
        let feet = FeetVertices::find(&rig, &meshes);
        Ok(Self {
            rig,
            retarget,
            meshes,
            textures,
            warnings,
            feet,
        })
    }

    /// For each mesh, the matrix of each skin joint for `pose`: bind pose → stage.
    pub fn palettes(&self, pose: &HumanoidPose, performer_leg_m: f32) -> Vec<Vec<Mat4>> {
        let deltas = self.retarget.deltas(&self.rig, pose);
        let positions = self.retarget.posed_positions(&self.rig, &deltas);
        let skin = self.retarget.skin_matrices(&self.rig, &deltas, &positions);
        let stage_from_model = self
            .retarget
            .stage_from_model(&self.rig, pose, performer_leg_m);
        self.meshes
            .iter()
            .map(|mesh| {
                mesh.joint_nodes
                    .iter()
                    .map(|&node| {
                        stage_from_model * skin.get(node).copied().unwrap_or(Mat4::IDENTITY)
                    })
                    .collect()
            })
            .collect()
    }
}

impl AvatarModel {
    /// [`AvatarModel::palettes`] with the model raised or lowered so that its lowest foot is
    /// `sole_height_m` above the floor (see [`super::feet::sole_height_m`]); a model without
    /// feet stands by its hips alone.
    pub fn palettes_on_floor(
        &self,
        pose: &HumanoidPose,
        performer_leg_m: f32,
        sole_height_m: f32,
    ) -> Vec<Vec<Mat4>> {
        self.palettes_placed(pose, performer_leg_m, sole_height_m, None)
    }

    /// [`AvatarModel::palettes_on_floor`], and with `lock` (the slot's [`FootLock`], fed which
    /// of the performer's feet are `planted` at `t_micros`) keeping a planted foot in place.
    pub fn palettes_placed(
        &self,
        pose: &HumanoidPose,
        performer_leg_m: f32,
        sole_height_m: f32,
        lock: Option<(&mut FootLock, u64, [bool; 2])>,
    ) -> Vec<Vec<Mat4>> {
        let mut palettes = self.palettes(pose, performer_leg_m);
        let Some(lowest) = self
            .feet
            .lowest_y(&self.meshes, &palettes)
            .filter(|y| y.is_finite())
        else {
            return palettes;
        };
        let mut shift = Vec3::Y * (sole_height_m - lowest);
        if let Some((lock, t_micros, planted)) = lock {
            let feet = self.feet.centres(&self.meshes, &palettes);
            shift += lock.update(t_micros, planted, feet);
        }
        let placed = Mat4::from_translation(shift);
        for matrix in palettes.iter_mut().flatten() {
            *matrix = placed * *matrix;
        }
        palettes
    }
}

#[cfg(test)]
mod tests {
    use crate::humanoid::HumanoidBone;

    use super::*;
    use crate::avatar::mannequin::{SLOT_COLORS, mannequin_glb};

    #[test]
    fn the_skinned_mannequin_stands_where_the_performer_stands() {
        // A performer with hips 0.95 m up and 0.84 m legs, left arm hanging down.
        let model = AvatarModel::load(&mannequin_glb(SLOT_COLORS[0]), &|_| None).unwrap();
        let mut pose = HumanoidPose::rest(Vec3::new(1.0, 0.95, -2.5));
        let down = glam::Quat::from_rotation_arc(Vec3::X, Vec3::NEG_Y);
        for bone in [
            HumanoidBone::LeftUpperArm,
            HumanoidBone::LeftLowerArm,
            HumanoidBone::LeftHand,
        ] {
            pose.bone_rotations[bone.index()] = down;
        }
        let palettes = model.palettes(&pose, 0.84);
        let mesh = &model.meshes[0];
        let posed: Vec<Vec3> = mesh
            .vertices
            .iter()
            .map(|v| v.skinned_position(&palettes[0]))
            .collect();
        let lowest = posed.iter().map(|p| p.y).fold(f32::MAX, f32::min);
        let highest = posed.iter().map(|p| p.y).fold(f32::MIN, f32::max);
        assert!(lowest.abs() < 0.05, "feet at {lowest}");
        assert!((1.6..1.95).contains(&highest), "head top at {highest}");
        // The left hand's box hangs below the left shoulder, at the performer's left (+X).
        let hand_joint = mesh
            .joint_nodes
            .iter()
            .position(|&n| Some(n) == model.rig.humanoid[HumanoidBone::LeftHand.index()])
            .unwrap() as u32;
        let hand: Vec<&Vec3> = posed
            .iter()
            .zip(&mesh.vertices)
            .filter(|(_, v)| v.joints[0] == hand_joint)
            .map(|(p, _)| p)
            .collect();
        let centre = hand.iter().copied().sum::<Vec3>() / hand.len() as f32;
        assert!(
            centre.y < 0.9 && centre.x > 1.1 && (centre.z + 2.5).abs() < 0.1,
            "{centre}"
        );
    }
}
