//! One node of a model's skeleton as the rig reads it: its name, parent, children and bind and
//! rest transforms. What the humanoid map and the finger map look at; no glTF reading here.

use glam::{Mat4, Quat, Vec3};

/// One node of the model.
#[derive(Clone, Debug)]
pub struct RigNode {
    /// The node's name ("" if none).
    pub name: String,
    /// The parent node.
    pub parent: Option<usize>,
    /// The children.
    pub children: Vec<usize>,
    /// World transform in the bind pose (model file space).
    pub bind_world: Mat4,
    /// World transform of the node hierarchy as the file states it: the bind pose too, except
    /// for skin joints whose inverse bind matrices say another (the VRM spec's rest pose).
    pub rest_world: Mat4,
    /// Whether some skin uses this node as a joint.
    pub is_joint: bool,
}

impl RigNode {
    /// Bind-pose position, model space.
    pub fn bind_position(&self) -> Vec3 {
        self.bind_world.w_axis.truncate()
    }

    /// Bind-pose rotation (scale removed), model space.
    pub fn bind_rotation(&self) -> Quat {
        let (_, rotation, _) = self.bind_world.to_scale_rotation_translation();
        rotation.normalize()
    }

    /// Rest-pose rotation (scale removed), model space.
    pub fn rest_rotation(&self) -> Quat {
        let (_, rotation, _) = self.rest_world.to_scale_rotation_translation();
        rotation.normalize()
    }
}
