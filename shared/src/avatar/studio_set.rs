//! The built-in set, "studio": a floor, a back wall, two wings, a table and a tree, as a GLB
//! written here (like the mannequin). New shows find it in their sets folder, so a set can be
//! tried before one is made; tests use it as a set with a node hierarchy (the table's top and
//! legs are children of a turned, moved node) and scaled boxes.

use glam::{Quat, Vec3};
use serde_json::json;

use super::mannequin::glb_bytes;

/// Its file name in the sets folder.
pub const STUDIO_SET_NAME: &str = "studio.glb";

/// The materials, linear RGB.
const MATERIALS: [(&str, [f32; 3]); 5] = [
    ("floor", [0.09, 0.06, 0.045]),
    ("wall", [0.05, 0.06, 0.09]),
    ("wood", [0.30, 0.17, 0.08]),
    ("leaves", [0.06, 0.22, 0.07]),
    ("flat", [0.16, 0.16, 0.17]),
];

/// One box: material, centre, size (metres), turn about +Y (degrees).
struct Part {
    material: usize,
    centre: [f32; 3],
    size: [f32; 3],
    turn_deg: f32,
}

const fn part(material: usize, centre: [f32; 3], size: [f32; 3]) -> Part {
    Part {
        material,
        centre,
        size,
        turn_deg: 0.0,
    }
}

/// The set's free-standing parts, stage space.
const PARTS: [Part; 8] = [
    // The floor's top a hair under the stage floor, so that the grid's lines stay on top.
    part(0, [0.0, -0.052, -2.5], [9.0, 0.1, 8.0]),
    part(1, [0.0, 1.75, -6.0], [9.0, 3.5, 0.2]),
    Part {
        material: 4,
        centre: [-4.0, 1.5, -4.5],
        size: [0.1, 3.0, 2.2],
        turn_deg: 12.0,
    },
    Part {
        material: 4,
        centre: [4.0, 1.5, -4.5],
        size: [0.1, 3.0, 2.2],
        turn_deg: -12.0,
    },
    // A tree: a trunk and three tiers of leaves.
    part(2, [-2.8, 0.9, -4.8], [0.25, 1.8, 0.25]),
    part(3, [-2.8, 1.7, -4.8], [1.4, 0.6, 1.4]),
    part(3, [-2.8, 2.25, -4.8], [1.0, 0.5, 1.0]),
    part(3, [-2.8, 2.7, -4.8], [0.55, 0.4, 0.55]),
];

/// The table, in its own node's space (its node stands at [`TABLE_AT`], turned 20°).
const TABLE: [Part; 5] = [
    part(2, [0.0, 0.76, 0.0], [1.2, 0.04, 0.7]),
    part(2, [-0.55, 0.37, -0.3], [0.05, 0.74, 0.05]),
    part(2, [0.55, 0.37, -0.3], [0.05, 0.74, 0.05]),
    part(2, [-0.55, 0.37, 0.3], [0.05, 0.74, 0.05]),
    part(2, [0.55, 0.37, 0.3], [0.05, 0.74, 0.05]),
];
const TABLE_AT: [f32; 3] = [2.3, 0.0, -4.3];

/// A unit cube (−0.5..0.5): positions, normals, counter-clockwise indices seen from outside.
fn unit_box() -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u16>) {
    let (mut positions, mut normals, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            let u = Vec3::from_array([n.y, n.z, n.x]).abs();
            let w = n.cross(u);
            let base = positions.len() as u16;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                positions.push(((n + u * a + w * b) * 0.5).to_array());
                normals.push(n.to_array());
            }
            // n × u = w, so u then w runs counter-clockwise seen from outside.
            indices.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
        }
    }
    (positions, normals, indices)
}

/// The studio set as GLB bytes.
pub fn studio_set_glb() -> Vec<u8> {
    let (positions, normals, indices) = unit_box();
    let mut bin: Vec<u8> = Vec::new();
    for bytes in [
        bytemuck::cast_slice::<_, u8>(&positions),
        bytemuck::cast_slice(&normals),
        bytemuck::cast_slice(&indices),
    ] {
        bin.extend_from_slice(bytes);
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
    }
    let positions_len = positions.len() * 12;
    let views = json!([
        {"buffer": 0, "byteOffset": 0, "byteLength": positions_len, "target": 34962},
        {"buffer": 0, "byteOffset": positions_len, "byteLength": positions_len, "target": 34962},
        {"buffer": 0, "byteOffset": 2 * positions_len, "byteLength": indices.len() * 2, "target": 34963},
    ]);
    let accessors = json!([
        {"bufferView": 0, "componentType": 5126, "count": positions.len(), "type": "VEC3",
         "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
        {"bufferView": 1, "componentType": 5126, "count": normals.len(), "type": "VEC3"},
        {"bufferView": 2, "componentType": 5123, "count": indices.len(), "type": "SCALAR"},
    ]);
    // One box mesh per material; every part is a node that scales, turns and places one.
    let meshes: Vec<_> = MATERIALS
        .iter()
        .enumerate()
        .map(|(i, (name, _))| {
            json!({"name": name, "primitives": [{
                "attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": i
            }]})
        })
        .collect();
    let materials: Vec<_> = MATERIALS
        .iter()
        .map(|(name, [r, g, b])| {
            json!({"name": name, "pbrMetallicRoughness": {
                "baseColorFactor": [r, g, b, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.9
            }})
        })
        .collect();
    let node = |p: &Part| {
        json!({
            "mesh": p.material,
            "translation": p.centre,
            "rotation": Quat::from_rotation_y(p.turn_deg.to_radians()).to_array(),
            "scale": p.size,
        })
    };
    let mut nodes: Vec<_> = PARTS.iter().map(node).collect();
    let table_children: Vec<usize> = (0..TABLE.len()).map(|i| nodes.len() + 1 + i).collect();
    nodes.push(json!({
        "name": "table",
        "translation": TABLE_AT,
        "rotation": Quat::from_rotation_y(20f32.to_radians()).to_array(),
        "children": table_children,
    }));
    nodes.extend(TABLE.iter().map(node));
    let roots: Vec<usize> = (0..=PARTS.len()).collect();
    let document = json!({
        "asset": {"version": "2.0", "generator": "Kehastus studio set"},
        "scene": 0,
        "scenes": [{"name": "studio", "nodes": roots}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    glb_bytes(&document, &bin)
}
