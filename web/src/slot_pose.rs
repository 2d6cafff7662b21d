//! A slot's model posed for one picture, the same for the stage page and the film: scaled to
//! the performer's legs, its lowest foot on the performer's soles, a planted foot held where it
//! was planted, then moved by the slot's own look, each mesh in the slot's colour (the default
//! mannequin) or its own, under the slot's tint. Pure: the GPU's part is
//! `render::PosedMesh::of_parts`.

use glam::Mat4;
use shared::avatar::feet::{FootLock, PlantDetector};
use shared::avatar::mannequin::SLOT_COLORS;
use shared::avatar::model::AvatarModel;
use shared::humanoid::HumanoidPose;
use shared::{JointId, StageJoint};

use crate::draw_plan::SlotDraw;

/// Whose colours a model is drawn in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colours {
    /// The model's own (a library model).
    Own,
    /// The slot's (the default mannequin).
    Slot,
}

/// Where the performer stands this picture, for the model's feet.
pub struct Footing<'a> {
    /// The performer's leg length, metres (the model is scaled to it).
    pub leg_m: f32,
    /// How high the performer's soles are, metres (0 on the floor).
    pub sole_m: f32,
    /// The lock holding a planted foot, the time and which feet are planted; `None` for a
    /// model that goes without (one leaving a crossfade).
    pub lock: Option<(&'a mut FootLock, u64, [bool; 2])>,
}

/// One mesh of the model as posed: in the order of the model's meshes.
#[derive(Clone, Debug, PartialEq)]
pub struct PosedPart {
    /// `stage_from_bind` per skin joint.
    pub palette: Vec<Mat4>,
    /// Base colour, linear RGB, tinted.
    pub color: [f32; 3],
}

/// `model` posed as `drawn` shows slot `drawn.index`'s performer in `pose`.
pub fn pose_slot_model(
    model: &AvatarModel,
    drawn: &SlotDraw,
    pose: &HumanoidPose,
    footing: Footing<'_>,
    colours: Colours,
) -> Vec<PosedPart> {
    let stage_from_performer = drawn.stage_from_performer(pose.hips_position_m);
    let per_mesh = model.palettes_placed(pose, footing.leg_m, footing.sole_m, footing.lock);
    per_mesh
        .into_iter()
        .zip(&model.meshes)
        .map(|(palette, mesh)| {
            let color = match colours {
                Colours::Own => [mesh.base_color[0], mesh.base_color[1], mesh.base_color[2]],
                Colours::Slot => SLOT_COLORS[drawn.index % SLOT_COLORS.len()],
            };
            PosedPart {
                palette: palette.iter().map(|m| stage_from_performer * *m).collect(),
                color: drawn.tinted(color),
            }
        })
        .collect()
}

/// A stage slot's feet: which of its performer's feet are planted (from the stream's joints),
/// and the lock that holds the model's planted foot; for one performer on one loaded model,
/// started afresh when either changes. (A film knows its planted feet from the whole take
/// and keeps only a lock.)
#[derive(Debug, Default)]
pub struct SlotFeet {
    /// Whose feet: (tracking id, the model's load, whether the slot's own model).
    key: Option<(u64, u64, bool)>,
    detector: PlantDetector,
    lock: FootLock,
}

impl SlotFeet {
    /// The lock and the planted feet of `joints` at `t_micros`, for the performer and model
    /// `key` names.
    pub fn update(
        &mut self,
        key: (u64, u64, bool),
        t_micros: u64,
        joints: &[StageJoint; JointId::COUNT],
    ) -> (&mut FootLock, u64, [bool; 2]) {
        if self.key != Some(key) {
            *self = Self {
                key: Some(key),
                ..Self::default()
            };
        }
        let planted = self.detector.update(t_micros, joints);
        (&mut self.lock, t_micros, planted)
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;
    use shared::TrackingState;
    use shared::avatar::feet::sole_height_m;
    use shared::avatar::mannequin::mannequin_glb;
    use shared::avatar::retarget::performer_leg_m;

    use super::*;
    use crate::stage_look::SlotShown;

    /// A performer standing in a T-pose at `x` on the floor, 1.8 m tall.
    fn standing(x: f32) -> ([StageJoint; JointId::COUNT], HumanoidPose) {
        let mut joints = [StageJoint {
            position_m: Vec3::ZERO,
            state: TrackingState::Tracked,
        }; JointId::COUNT];
        for (joint, y) in [
            (JointId::SpineBase, 0.95),
            (JointId::HipLeft, 0.92),
            (JointId::HipRight, 0.92),
            (JointId::KneeLeft, 0.5),
            (JointId::KneeRight, 0.5),
            (JointId::AnkleLeft, 0.08),
            (JointId::AnkleRight, 0.08),
            (JointId::FootLeft, 0.03),
            (JointId::FootRight, 0.03),
        ] {
            let side = if format!("{joint:?}").contains("Left") {
                0.1
            } else if format!("{joint:?}").contains("Right") {
                -0.1
            } else {
                0.0
            };
            joints[joint.index()].position_m = Vec3::new(x + side, y, 0.0);
        }
        let pose = HumanoidPose::rest(Vec3::new(x, 0.95, 0.0));
        (joints, pose)
    }

    fn lowest_y(model: &AvatarModel, parts: &[PosedPart]) -> f32 {
        model
            .meshes
            .iter()
            .zip(parts)
            .flat_map(|(mesh, part)| {
                mesh.vertices
                    .iter()
                    .map(|v| v.skinned_position(&part.palette).y)
            })
            .fold(f32::INFINITY, f32::min)
    }

    #[test]
    fn a_slot_stands_on_the_floor_in_its_colour_scaled_by_its_look() {
        let model = AvatarModel::load(&mannequin_glb([0.5; 3]), &|_| None).unwrap();
        let (joints, pose) = standing(1.0);
        let footing = || Footing {
            leg_m: performer_leg_m(&joints),
            sole_m: sole_height_m(&joints),
            lock: None,
        };
        let shown = |scale: f32| SlotShown {
            scale,
            offset_m: Vec3::ZERO,
            tint: [1.0; 3],
            label: false,
            on_output: true,
            weight: 1.0,
        };
        let plain = SlotDraw::avatar(2, shown(1.0), 1.0);
        let parts = pose_slot_model(&model, &plain, &pose, footing(), Colours::Slot);
        assert_eq!(parts.len(), model.meshes.len());
        assert!(parts.iter().all(|p| p.color == SLOT_COLORS[2]));
        assert!(lowest_y(&model, &parts).abs() < 0.01, "not on the floor");
        // A child's look: half the size, its feet still on the floor.
        let small = SlotDraw::avatar(2, shown(0.5), 1.0);
        let halved = pose_slot_model(&model, &small, &pose, footing(), Colours::Own);
        assert!(lowest_y(&model, &halved).abs() < 0.01);
        let top = |parts: &[PosedPart]| {
            model
                .meshes
                .iter()
                .zip(parts)
                .flat_map(|(m, p)| m.vertices.iter().map(|v| v.skinned_position(&p.palette).y))
                .fold(f32::MIN, f32::max)
        };
        assert!((top(&halved) / top(&parts) - 0.5).abs() < 0.02);
        assert_eq!(halved[0].color, [0.5; 3], "its own colour");
    }

    #[test]
    fn a_slots_feet_start_afresh_for_a_new_performer_or_model() {
        let (joints, _) = standing(0.0);
        let mut feet = SlotFeet::default();
        let mut planted = [false; 2];
        for k in 0..20 {
            planted = feet.update((7, 1, true), k * 33_333, &joints).2;
        }
        assert_eq!(planted, [true, true], "standing still on the floor");
        // Another performer on the slot: nothing is known of their feet yet.
        let (_, _, fresh) = feet.update((8, 1, true), 20 * 33_333, &joints);
        assert_eq!(fresh, [false, false]);
    }
}
