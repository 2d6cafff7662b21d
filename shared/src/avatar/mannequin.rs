//! The default avatar: a rigged mannequin made by this code, written as a real `.glb` that the
//! loader reads like any other model. T-pose facing +Z, 1.75 m, VRM humanoid bone names (fingers
//! too, so it makes a fist), one box per bone skinned rigidly to it, in one of six slot colours.

use crate::humanoid::HumanoidBone;
use glam::{Mat4, Vec3};
use serde_json::json;

/// The six slot colours (linear RGB): told apart on a dark stage, and from each other.
pub const SLOT_COLORS: [[f32; 3]; 6] = [
    [0.80, 0.18, 0.14],
    [0.10, 0.45, 0.85],
    [0.15, 0.70, 0.25],
    [0.90, 0.65, 0.08],
    [0.60, 0.20, 0.75],
    [0.08, 0.70, 0.70],
];

/// One bone of the mannequin and its box, which runs from the bone's head to its tail.
struct BoneBox {
    name: String,
    /// Index of the parent in the list.
    parent: Option<usize>,
    head: Vec3,
    tail: Vec3,
    half_thickness: f32,
}

/// The bones: the humanoid ones, then five fingers of three joints on each hand.
fn skeleton() -> Vec<BoneBox> {
    let mut bones: Vec<BoneBox> = humanoid_bones()
        .into_iter()
        .map(|(bone, head, tail, half_thickness)| BoneBox {
            name: bone.vrm_name().to_owned(),
            parent: None,
            head,
            tail,
            half_thickness,
        })
        .collect();
    let humanoid = humanoid_bones();
    for (i, (bone, ..)) in humanoid.iter().enumerate() {
        bones[i].parent = bone
            .parent()
            .and_then(|p| humanoid.iter().position(|(b, ..)| *b == p));
    }
    for (side, hand, x) in [
        ("left", HumanoidBone::LeftHand, 1.0f32),
        ("right", HumanoidBone::RightHand, -1.0),
    ] {
        let hand_index = humanoid.iter().position(|(b, ..)| *b == hand);
        // (finger, base, direction, joint lengths, half thickness); the palm faces down and the
        // thumb forward, as in the VRM T-pose.
        let fingers = [
            (
                "Thumb",
                Vec3::new(0.735, 1.415, 0.03),
                Vec3::new(0.55, -0.1, 0.83),
                [0.03, 0.026, 0.022],
                0.0095,
            ),
            (
                "Index",
                Vec3::new(0.79, 1.42, 0.027),
                Vec3::X,
                [0.03, 0.022, 0.018],
                0.0085,
            ),
            (
                "Middle",
                Vec3::new(0.79, 1.42, 0.009),
                Vec3::X,
                [0.034, 0.024, 0.019],
                0.0085,
            ),
            (
                "Ring",
                Vec3::new(0.79, 1.42, -0.009),
                Vec3::X,
                [0.031, 0.022, 0.018],
                0.0085,
            ),
            (
                "Little",
                Vec3::new(0.785, 1.42, -0.026),
                Vec3::X,
                [0.024, 0.017, 0.015],
                0.0075,
            ),
        ];
        for (finger, base, direction, lengths, half_thickness) in fingers {
            let joints = if finger == "Thumb" {
                ["Metacarpal", "Proximal", "Distal"]
            } else {
                ["Proximal", "Intermediate", "Distal"]
            };
            let mirror = Vec3::new(x, 1.0, 1.0);
            let direction = (direction * mirror).normalize_or_zero();
            let mut head = base * mirror;
            let mut parent = hand_index;
            for (joint, length) in joints.iter().zip(lengths) {
                let tail = head + direction * length;
                bones.push(BoneBox {
                    name: format!("{side}{finger}{joint}"),
                    parent,
                    head,
                    tail,
                    half_thickness,
                });
                parent = Some(bones.len() - 1);
                head = tail;
            }
        }
    }
    bones
}

/// The humanoid bones: head position, tail position, half thickness.
fn humanoid_bones() -> Vec<(HumanoidBone, Vec3, Vec3, f32)> {
    use HumanoidBone::*;
    let v = Vec3::new;
    vec![
        (Hips, v(0.0, 0.95, 0.0), v(0.0, 1.08, 0.0), 0.13),
        (Spine, v(0.0, 1.08, 0.0), v(0.0, 1.25, 0.0), 0.12),
        (Chest, v(0.0, 1.25, 0.0), v(0.0, 1.45, 0.0), 0.14),
        (Neck, v(0.0, 1.45, 0.0), v(0.0, 1.55, 0.0), 0.05),
        (Head, v(0.0, 1.55, 0.0), v(0.0, 1.77, 0.0), 0.10),
        (LeftShoulder, v(0.03, 1.42, 0.0), v(0.18, 1.42, 0.0), 0.05),
        (LeftUpperArm, v(0.18, 1.42, 0.0), v(0.46, 1.42, 0.0), 0.045),
        (LeftLowerArm, v(0.46, 1.42, 0.0), v(0.71, 1.42, 0.0), 0.04),
        (LeftHand, v(0.71, 1.42, 0.0), v(0.79, 1.42, 0.0), 0.035),
        (
            RightShoulder,
            v(-0.03, 1.42, 0.0),
            v(-0.18, 1.42, 0.0),
            0.05,
        ),
        (
            RightUpperArm,
            v(-0.18, 1.42, 0.0),
            v(-0.46, 1.42, 0.0),
            0.045,
        ),
        (
            RightLowerArm,
            v(-0.46, 1.42, 0.0),
            v(-0.71, 1.42, 0.0),
            0.04,
        ),
        (RightHand, v(-0.71, 1.42, 0.0), v(-0.79, 1.42, 0.0), 0.035),
        (LeftUpperLeg, v(0.09, 0.92, 0.0), v(0.09, 0.50, 0.0), 0.07),
        (LeftLowerLeg, v(0.09, 0.50, 0.0), v(0.09, 0.08, 0.0), 0.055),
        (LeftFoot, v(0.09, 0.08, 0.0), v(0.09, 0.03, 0.18), 0.045),
        (
            RightUpperLeg,
            v(-0.09, 0.92, 0.0),
            v(-0.09, 0.50, 0.0),
            0.07,
        ),
        (
            RightLowerLeg,
            v(-0.09, 0.50, 0.0),
            v(-0.09, 0.08, 0.0),
            0.055,
        ),
        (RightFoot, v(-0.09, 0.08, 0.0), v(-0.09, 0.03, 0.18), 0.045),
    ]
}

/// Where each humanoid bone of the mannequin starts in its T-pose, metres, in
/// [`HumanoidBone`] order: a 1.75 m adult's proportions, for a bone a recording never shows.
pub fn rest_heads_m() -> [Vec3; HumanoidBone::COUNT] {
    let mut heads = [Vec3::ZERO; HumanoidBone::COUNT];
    for (bone, head, ..) in humanoid_bones() {
        heads[bone.index()] = head;
    }
    heads
}

fn pad_to_four(bytes: &mut Vec<u8>, with: u8) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(with);
    }
}

/// The mannequin as GLB bytes, in `color` (linear RGB).
pub fn mannequin_glb(color: [f32; 3]) -> Vec<u8> {
    let bones = skeleton();
    let mut positions: Vec<[f32; 3]> = Vec::new();
    let mut normals: Vec<[f32; 3]> = Vec::new();
    let mut joints: Vec<[u16; 4]> = Vec::new();
    let mut weights: Vec<[f32; 4]> = Vec::new();
    let mut indices: Vec<u16> = Vec::new();
    for (joint, bone) in bones.iter().enumerate() {
        let (head, tail, half) = (&bone.head, &bone.tail, &bone.half_thickness);
        // A box from head to tail: its long axis along the bone, `half` thick either side.
        let axis = *tail - *head;
        let along = axis.normalize_or_zero();
        let side = along.any_orthonormal_vector();
        let other = along.cross(side);
        let centre = (*head + *tail) * 0.5;
        let extents = [axis.length() * 0.5, *half, *half];
        let frame = [along, side, other];
        for (face_axis, sign) in [
            (0usize, 1.0f32),
            (0, -1.0),
            (1, 1.0),
            (1, -1.0),
            (2, 1.0),
            (2, -1.0),
        ] {
            let n = frame[face_axis] * sign;
            let u = frame[(face_axis + 1) % 3];
            let w = frame[(face_axis + 2) % 3];
            let (eu, ew) = (extents[(face_axis + 1) % 3], extents[(face_axis + 2) % 3]);
            let base = positions.len() as u16;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let p = centre + n * extents[face_axis] + u * (a * eu) + w * (b * ew);
                positions.push(p.to_array());
                normals.push(n.to_array());
                joints.push([joint as u16, 0, 0, 0]);
                weights.push([1.0, 0.0, 0.0, 0.0]);
            }
            // Counter-clockwise seen from outside: u × w = ±n.
            let outward = u.cross(w).dot(n) > 0.0;
            let quad = if outward {
                [0, 1, 2, 0, 2, 3]
            } else {
                [0, 2, 1, 0, 3, 2]
            };
            indices.extend(quad.iter().map(|i| base + i));
        }
    }

    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut push_view = |bytes: &[u8], target: Option<u32>| {
        pad_to_four(&mut bin, 0);
        let offset = bin.len();
        bin.extend_from_slice(bytes);
        let mut view = json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()});
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        views.push(view);
        views.len() - 1
    };
    let (min, max) =
        positions
            .iter()
            .fold(([f32::MAX; 3], [f32::MIN; 3]), |(mut lo, mut hi), p| {
                for i in 0..3 {
                    lo[i] = lo[i].min(p[i]);
                    hi[i] = hi[i].max(p[i]);
                }
                (lo, hi)
            });
    let inverse_binds: Vec<[f32; 16]> = bones
        .iter()
        .map(|bone| Mat4::from_translation(-bone.head).to_cols_array())
        .collect();
    let position_view = push_view(bytemuck::cast_slice(&positions), Some(34962));
    let normal_view = push_view(bytemuck::cast_slice(&normals), Some(34962));
    let joint_view = push_view(bytemuck::cast_slice(&joints), Some(34962));
    let weight_view = push_view(bytemuck::cast_slice(&weights), Some(34962));
    let index_view = push_view(bytemuck::cast_slice(&indices), Some(34963));
    let inverse_bind_view = push_view(bytemuck::cast_slice(&inverse_binds), None);
    pad_to_four(&mut bin, 0);

    // Nodes: 0 = the mesh, 1.. = the bones, each parented to its humanoid parent, translations
    // relative to it.
    let mut nodes = vec![json!({"name": "mannequin", "mesh": 0, "skin": 0})];
    for (index, bone) in bones.iter().enumerate() {
        let parent_head = bone.parent.map_or(Vec3::ZERO, |p| bones[p].head);
        let children: Vec<usize> = bones
            .iter()
            .enumerate()
            .filter(|(_, b)| b.parent == Some(index))
            .map(|(i, _)| i + 1)
            .collect();
        let mut node =
            json!({"name": bone.name, "translation": (bone.head - parent_head).to_array()});
        if !children.is_empty() {
            node["children"] = json!(children);
        }
        nodes.push(node);
    }
    let hips_node = 1 + bones.iter().position(|b| b.parent.is_none()).unwrap_or(0);
    let document = json!({
        "asset": {"version": "2.0", "generator": "Kehastus mannequin"},
        "scene": 0,
        "scenes": [{"nodes": [0, hips_node]}],
        "nodes": nodes,
        "meshes": [{"name": "mannequin", "primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1, "JOINTS_0": 2, "WEIGHTS_0": 3},
            "indices": 4, "material": 0
        }]}],
        "materials": [{"name": "mannequin", "pbrMetallicRoughness": {
            "baseColorFactor": [color[0], color[1], color[2], 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 0.8
        }}],
        "skins": [{"joints": (1..=bones.len()).collect::<Vec<_>>(), "inverseBindMatrices": 5, "skeleton": hips_node}],
        "accessors": [
            {"bufferView": position_view, "componentType": 5126, "count": positions.len(), "type": "VEC3", "min": min, "max": max},
            {"bufferView": normal_view, "componentType": 5126, "count": normals.len(), "type": "VEC3"},
            {"bufferView": joint_view, "componentType": 5123, "count": joints.len(), "type": "VEC4"},
            {"bufferView": weight_view, "componentType": 5126, "count": weights.len(), "type": "VEC4"},
            {"bufferView": index_view, "componentType": 5123, "count": indices.len(), "type": "SCALAR"},
            {"bufferView": inverse_bind_view, "componentType": 5126, "count": inverse_binds.len(), "type": "MAT4"}
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}]
    });
    glb_bytes(&document, &bin)
}

/// A binary glTF of `document` and its buffer `bin` (whose length is a multiple of four).
pub fn glb_bytes(document: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut json_chunk = document.to_string().into_bytes();
    pad_to_four(&mut json_chunk, b' ');
    let total = 12 + 8 + json_chunk.len() + 8 + bin.len();
    let mut glb = Vec::with_capacity(total);
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(total as u32).to_le_bytes());
    glb.extend_from_slice(&(json_chunk.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&json_chunk);
    glb.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(bin);
    glb
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::avatar::humanoid_map::MappingSource;
    use crate::avatar::rig::Rig;

    #[test]
    fn the_mannequin_is_a_valid_glb_the_loader_maps_fully() {
        let glb = mannequin_glb(SLOT_COLORS[0]);
        let gltf = gltf::Gltf::from_slice(&glb).unwrap();
        assert_eq!(gltf.document.skins().count(), 1);
        let rig = Rig::load(&glb, &|_| None).unwrap();
        assert_eq!(rig.mapping, MappingSource::Names);
        assert!(
            rig.humanoid.iter().all(Option::is_some),
            "every bone mapped"
        );
        let hand = rig
            .node(HumanoidBone::LeftHand)
            .map(|n| n.bind_position())
            .unwrap_or_default();
        assert!(hand.distance(Vec3::new(0.71, 1.42, 0.0)) < 1e-5, "{hand}");
        // Fingers, three joints each, on both hands.
        assert!(
            rig.fingers.iter().flatten().flatten().all(Option::is_some),
            "{:?}",
            rig.fingers
        );
    }

    #[test]
    fn each_slot_gets_its_own_colour() {
        for (i, a) in SLOT_COLORS.iter().enumerate() {
            for b in &SLOT_COLORS[i + 1..] {
                let distance: f32 = a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum();
                assert!(distance > 0.4, "{a:?} and {b:?} look alike");
            }
        }
    }
}
