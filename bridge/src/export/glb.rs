//! A library model carrying a performer's motion as a glTF animation: the model's own file
//! (meshes, materials, VRM extensions untouched) with one animation added, written as a `.glb`
//! that Blender, three.js or any glTF viewer plays. Pure.
//!
//! Each frame is posed exactly as the stage poses it ([`Retarget`]): every node's world
//! transform `G(n) = T(P(n)) · delta(n) · R_bind(n) · S_bind(n)` (its posed position, its
//! rotation change applied to its bind rotation, its bind scale), so a skin joint's `G · IBM` is
//! the stage's skinning matrix. Nodes get their local `G(parent)⁻¹ · G(n)` as TRS; the root of
//! the skeleton also the stage placement (the model scaled to the performer's legs, facing the
//! audience, its hips on the performer's). A property that never changes is written into the
//! node; one that does becomes a channel, sampled once per frame, LINEAR, quaternions kept in
//! one hemisphere. A skinned mesh's own node is left alone (glTF ignores its transform).

use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};
use shared::avatar::retarget::Retarget;
use shared::avatar::rig::Rig;
use shared::humanoid::HumanoidPose;

/// Why a model could not carry an animation.
#[derive(Debug, thiserror::Error)]
pub enum GlbError {
    /// The model's file is not a glTF the stage can pose.
    #[error("the model cannot be posed: {0}")]
    Model(#[from] shared::avatar::AvatarError),
    /// The file's container is broken.
    #[error("the model's file is not a readable glTF: {0}")]
    Container(String),
    /// Nothing to animate.
    #[error("no frames to animate")]
    NoFrames,
}

/// Differences below these are no change (model units, radians as quaternion components).
const EPSILON: f32 = 1e-6;

/// A node's local transform.
#[derive(Clone, Copy, Debug)]
struct Trs {
    translation: Vec3,
    rotation: Quat,
    scale: Vec3,
}

impl Trs {
    fn from_matrix(m: Mat4) -> Self {
        let (scale, rotation, translation) = m.to_scale_rotation_translation();
        Self {
            translation,
            rotation: rotation.normalize(),
            scale,
        }
    }
}

/// The file's JSON and its binary chunk (empty for a `.gltf`).
fn split(bytes: &[u8]) -> Result<(Value, Vec<u8>, bool), GlbError> {
    if bytes.starts_with(b"glTF") {
        let glb = gltf::Glb::from_slice(bytes).map_err(|e| GlbError::Container(e.to_string()))?;
        let json: Value =
            serde_json::from_slice(&glb.json).map_err(|e| GlbError::Container(e.to_string()))?;
        let bin = glb.bin.map(|b| b.into_owned());
        let has_bin = bin.is_some();
        Ok((json, bin.unwrap_or_default(), has_bin))
    } else {
        let json: Value =
            serde_json::from_slice(bytes).map_err(|e| GlbError::Container(e.to_string()))?;
        Ok((json, Vec::new(), false))
    }
}

fn pad_to_four(bytes: &mut Vec<u8>) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(0);
    }
}

/// Every node's world transform for `pose`, the skeleton's (`placed`) on the stage: what a glTF
/// player's hierarchy must give.
fn posed_worlds(
    rig: &Rig,
    retarget: &Retarget,
    pose: &HumanoidPose,
    leg_m: f32,
    placed: &[bool],
) -> Vec<Mat4> {
    let deltas = retarget.deltas(rig, pose);
    let positions = retarget.posed_positions(rig, &deltas);
    let stage_from_model = retarget.stage_from_model(rig, pose, leg_m);
    rig.nodes
        .iter()
        .enumerate()
        .map(|(n, node)| {
            let (scale, rotation, _) = node.bind_world.to_scale_rotation_translation();
            let model = Mat4::from_translation(positions[n])
                * Mat4::from_quat((deltas[n] * rotation).normalize())
                * Mat4::from_scale(scale);
            if placed[n] {
                stage_from_model * model
            } else {
                model
            }
        })
        .collect()
}

/// Whether each node is in the skeleton's subtree: a root that is, or holds, a skin joint or a
/// humanoid bone, and everything below it.
fn skeleton_nodes(rig: &Rig) -> Vec<bool> {
    let mut root_of: Vec<usize> = (0..rig.nodes.len()).collect();
    for (n, root) in root_of.iter_mut().enumerate() {
        let mut at = n;
        let mut steps = 0;
        while let Some(parent) = rig.nodes[at].parent {
            at = parent;
            steps += 1;
            if steps > rig.nodes.len() {
                break; // A cycle; the loader refuses those, but never loop.
            }
        }
        *root = at;
    }
    // The skeleton: skin joints, and the humanoid bones (a model of rigid parts has no skin).
    let mut skeleton_root = vec![false; rig.nodes.len()];
    let humanoid: Vec<usize> = rig.humanoid.iter().flatten().copied().collect();
    for (n, node) in rig.nodes.iter().enumerate() {
        if node.is_joint || humanoid.contains(&n) {
            skeleton_root[root_of[n]] = true;
        }
    }
    root_of.iter().map(|r| skeleton_root[*r]).collect()
}

/// Whether `model` can carry an animation: posable, its container readable.
pub fn check(model: &[u8]) -> Result<(), GlbError> {
    Rig::load(model, &|_| None)?;
    split(model).map(|_| ())
}

/// `model` (a `.glb`, `.gltf` with embedded buffers, or `.vrm`) with `poses`, `frame_time_s`
/// apart, as an animation called `name`; the model scaled to legs of `leg_m`.
pub fn animate(
    model: &[u8],
    poses: &[HumanoidPose],
    frame_time_s: f64,
    leg_m: f32,
    name: &str,
) -> Result<Vec<u8>, GlbError> {
    if poses.is_empty() {
        return Err(GlbError::NoFrames);
    }
    let rig = Rig::load(model, &|_| None)?;
    let retarget = Retarget::new(&rig);
    let (mut document, mut bin, has_bin) = split(model)?;
    // The skeleton's nodes stand on the stage (their locals then carry the placement at the
    // skeleton's root only); other roots' nodes stay where the file has them.
    let placed = skeleton_nodes(&rig);
    let skinned_mesh_node: Vec<bool> = (0..rig.nodes.len())
        .map(|n| document["nodes"][n].get("skin").is_some())
        .collect();

    // Every frame's locals, node by node.
    let mut locals: Vec<Vec<Trs>> = vec![Vec::with_capacity(poses.len()); rig.nodes.len()];
    for pose in poses {
        let worlds = posed_worlds(&rig, &retarget, pose, leg_m, &placed);
        for (n, node) in rig.nodes.iter().enumerate() {
            let parent = node.parent.map_or(Mat4::IDENTITY, |p| worlds[p]);
            let mut trs = Trs::from_matrix(parent.inverse() * worlds[n]);
            if let Some(previous) = locals[n].last()
                && previous.rotation.dot(trs.rotation) < 0.0
            {
                trs.rotation = -trs.rotation;
            }
            locals[n].push(trs);
        }
    }

    // The binary data: times, then each channel's values. A `.gltf` gets a binary chunk of its
    // own, which must be the first buffer.
    if !has_bin {
        let buffers = document["buffers"].as_array_mut();
        match buffers {
            Some(buffers) => buffers.insert(0, json!({"byteLength": 0})),
            None => document["buffers"] = json!([{"byteLength": 0}]),
        }
        if let Some(views) = document["bufferViews"].as_array_mut() {
            for view in views {
                if let Some(buffer) = view["buffer"].as_u64() {
                    view["buffer"] = json!(buffer + 1);
                }
            }
        }
    }
    pad_to_four(&mut bin);
    let data_start = bin.len();
    let mut accessors: Vec<Value> = Vec::new();
    let view = document["bufferViews"].as_array().map_or(0, Vec::len);
    let first_accessor = document["accessors"].as_array().map_or(0, Vec::len);
    let mut push_accessor = |bin: &mut Vec<u8>, values: &[f32], kind: &str, count: usize| {
        let offset = bin.len() - data_start;
        for v in values {
            bin.extend_from_slice(&v.to_le_bytes());
        }
        accessors.push(json!({
            "bufferView": view, "byteOffset": offset, "componentType": 5126,
            "count": count, "type": kind,
        }));
        first_accessor + accessors.len() - 1
    };
    let times: Vec<f32> = (0..poses.len())
        .map(|k| (k as f64 * frame_time_s) as f32)
        .collect();
    let input = push_accessor(&mut bin, &times, "SCALAR", times.len());

    let mut channels: Vec<Value> = Vec::new();
    let mut samplers: Vec<Value> = Vec::new();
    for (n, frames) in locals.iter().enumerate() {
        if skinned_mesh_node[n] {
            continue;
        }
        let first = frames[0];
        let moves_t = frames
            .iter()
            .any(|t| t.translation.distance(first.translation) > EPSILON);
        let moves_r = frames
            .iter()
            .any(|t| t.rotation.dot(first.rotation).abs() < 1.0 - EPSILON);
        let moves_s = frames
            .iter()
            .any(|t| t.scale.distance(first.scale) > EPSILON);
        let node = &mut document["nodes"][n];
        let Some(object) = node.as_object_mut() else {
            continue;
        };
        // TRS replaces a matrix (an animated node must not have one).
        object.remove("matrix");
        object.insert("translation".into(), json!(first.translation.to_array()));
        object.insert("rotation".into(), json!(first.rotation.to_array()));
        object.insert("scale".into(), json!(first.scale.to_array()));
        let mut channel = |path: &str, values: Vec<f32>, kind: &str| {
            let output = push_accessor(&mut bin, &values, kind, frames.len());
            samplers.push(json!({"input": input, "output": output, "interpolation": "LINEAR"}));
            channels
                .push(json!({"sampler": samplers.len() - 1, "target": {"node": n, "path": path}}));
        };
        if moves_t {
            channel(
                "translation",
                frames
                    .iter()
                    .flat_map(|t| t.translation.to_array())
                    .collect(),
                "VEC3",
            );
        }
        if moves_r {
            channel(
                "rotation",
                frames.iter().flat_map(|t| t.rotation.to_array()).collect(),
                "VEC4",
            );
        }
        if moves_s {
            channel(
                "scale",
                frames.iter().flat_map(|t| t.scale.to_array()).collect(),
                "VEC3",
            );
        }
    }
    // The input accessor needs its range.
    if let Some(times_accessor) = accessors.first_mut() {
        times_accessor["min"] = json!([times[0]]);
        times_accessor["max"] = json!([times[times.len() - 1]]);
    }
    let data_length = bin.len() - data_start;
    pad_to_four(&mut bin);

    let views = document["bufferViews"].as_array_mut();
    let new_view = json!({"buffer": 0, "byteOffset": data_start, "byteLength": data_length});
    match views {
        Some(views) => views.push(new_view),
        None => document["bufferViews"] = json!([new_view]),
    }
    match document["accessors"].as_array_mut() {
        Some(existing) => existing.extend(accessors),
        None => document["accessors"] = Value::Array(accessors),
    }
    let animation = json!({"name": name, "channels": channels, "samplers": samplers});
    match document["animations"].as_array_mut() {
        Some(animations) => animations.push(animation),
        None => document["animations"] = json!([animation]),
    }
    document["buffers"][0]["byteLength"] = json!(bin.len());
    Ok(shared::avatar::mannequin::glb_bytes(&document, &bin))
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared::humanoid::HumanoidBone;

    #[test]
    fn the_mannequin_carries_a_motion_that_poses_its_joints_as_the_stage_does() {
        let model = shared::avatar::mannequin::mannequin_glb([0.5, 0.5, 0.5]);
        let mut poses = vec![HumanoidPose::rest(Vec3::new(0.0, 0.9, 1.0)); 3];
        poses[1].bone_rotations[HumanoidBone::LeftUpperArm.index()] = Quat::from_rotation_z(-1.0);
        poses[2].hips_position_m.x = 0.5;
        let glb = animate(&model, &poses, 1.0 / 30.0, 0.84, "test").unwrap();
        let parsed = gltf::Gltf::from_slice(&glb).unwrap();
        let animation = parsed.animations().next().unwrap();
        assert_eq!(animation.name(), Some("test"));
        let targets: Vec<(usize, String)> = animation
            .channels()
            .map(|c| {
                (
                    c.target().node().index(),
                    format!("{:?}", c.target().property()),
                )
            })
            .collect();
        let rig = Rig::load(&model, &|_| None).unwrap();
        let arm = rig.humanoid[HumanoidBone::LeftUpperArm.index()].unwrap();
        assert!(
            targets.contains(&(arm, "Rotation".to_owned())),
            "{targets:?}"
        );
        // Bone lengths do not change: only the skeleton's root moves (with the hips).
        let hips = rig.humanoid[HumanoidBone::Hips.index()].unwrap();
        let moved: Vec<usize> = targets
            .iter()
            .filter(|(_, p)| p == "Translation")
            .map(|(n, _)| *n)
            .collect();
        assert_eq!(moved, vec![hips], "{targets:?}");
    }

    #[test]
    fn a_file_that_is_not_a_model_is_refused() {
        let poses = [HumanoidPose::rest(Vec3::ZERO)];
        assert!(animate(b"glTF nonsense", &poses, 0.1, 0.84, "x").is_err());
        let model = shared::avatar::mannequin::mannequin_glb([0.5, 0.5, 0.5]);
        assert!(matches!(
            animate(&model, &[], 0.1, 0.84, "x"),
            Err(GlbError::NoFrames)
        ));
    }
}
