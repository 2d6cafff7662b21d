//! The skeleton of a glTF file: every node with its parent and its bind-pose transform. Skin
//! joints take their bind pose from the inverse bind matrices (several real models' node TRS is
//! another pose); other nodes from the node hierarchy.

use base64::Engine as _;
use glam::Mat4;

use super::AvatarError;
use super::humanoid_map::{self, MappingSource};
use super::rig_node::RigNode;
use crate::humanoid::HumanoidBone;

/// A model's skeleton.
#[derive(Clone, Debug)]
pub struct Rig {
    /// Every node, indexed as in the file.
    pub nodes: Vec<RigNode>,
    /// The node of each humanoid bone, if the rig has it.
    pub humanoid: [Option<usize>; HumanoidBone::COUNT],
    /// How the humanoid bones were found.
    pub mapping: MappingSource,
    /// The finger joints, where the rig has them.
    pub fingers: super::fingers::FingerMap,
}

/// Resolves a buffer URI that is not inside the file (an external `.bin`); `None` if unknown.
pub type ExternalLoader<'a> = &'a dyn Fn(&str) -> Option<Vec<u8>>;

/// Every buffer of a parsed file: the GLB's BIN chunk, base64 data URIs, or external files.
pub(crate) fn load_buffers(
    gltf: &gltf::Gltf,
    external: ExternalLoader<'_>,
) -> Result<Vec<Vec<u8>>, AvatarError> {
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for buffer in gltf.document.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => gltf
                .blob
                .clone()
                .ok_or_else(|| AvatarError::MissingBuffer("BIN chunk".to_owned()))?,
            gltf::buffer::Source::Uri(uri) => match uri.strip_prefix("data:") {
                Some(data) => {
                    let encoded = data.split_once(";base64,").map(|(_, e)| e).ok_or_else(|| {
                        AvatarError::MissingBuffer("a data URI that is not base64".to_owned())
                    })?;
                    base64::engine::general_purpose::STANDARD
                        .decode(encoded)
                        .map_err(|err| AvatarError::MissingBuffer(format!("data URI: {err}")))?
                }
                None => external(uri).ok_or_else(|| AvatarError::MissingBuffer(uri.to_owned()))?,
            },
        };
        if data.len() < buffer.length() {
            return Err(AvatarError::MissingBuffer(format!(
                "{} (has {} bytes, needs {})",
                buffer.index(),
                data.len(),
                buffer.length()
            )));
        }
        buffers.push(data);
    }
    Ok(buffers)
}

impl Rig {
    /// Reads the skeleton of a `.glb`, `.gltf` or `.vrm` file.
    pub fn load(bytes: &[u8], external: ExternalLoader<'_>) -> Result<Self, AvatarError> {
        let gltf = super::limits::parse(bytes)?;
        let document = &gltf.document;
        let buffers = load_buffers(&gltf, external)?;

        let count = document.nodes().count();
        let mut nodes: Vec<RigNode> = document
            .nodes()
            .map(|node| RigNode {
                name: node.name().unwrap_or_default().to_owned(),
                parent: None,
                children: node.children().map(|c| c.index()).collect(),
                bind_world: Mat4::IDENTITY,
                rest_world: Mat4::IDENTITY,
                is_joint: false,
            })
            .collect();
        for index in 0..count {
            for child in nodes[index].children.clone() {
                if let Some(node) = nodes.get_mut(child) {
                    node.parent = Some(index);
                }
            }
        }
        // World transforms from the hierarchy, parents first.
        let locals: Vec<Mat4> = document
            .nodes()
            .map(|node| Mat4::from_cols_array_2d(&node.transform().matrix()))
            .collect();
        let mut done = vec![false; count];
        for start in 0..count {
            let mut chain = vec![start];
            while let Some(parent) = chain.last().and_then(|&n| nodes[n].parent) {
                if done[parent] || chain.contains(&parent) {
                    break;
                }
                chain.push(parent);
            }
            for &n in chain.iter().rev() {
                if done[n] {
                    continue;
                }
                let parent_world = nodes[n]
                    .parent
                    .map_or(Mat4::IDENTITY, |p| nodes[p].bind_world);
                nodes[n].bind_world = parent_world * locals[n];
                nodes[n].rest_world = nodes[n].bind_world;
                done[n] = true;
            }
        }
        // Skin joints: the inverse bind matrices are the bind pose.
        for skin in document.skins() {
            let reader = skin.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
            let inverse_binds: Option<Vec<[[f32; 4]; 4]>> =
                reader.read_inverse_bind_matrices().map(Iterator::collect);
            for (i, joint) in skin.joints().enumerate() {
                let Some(node) = nodes.get_mut(joint.index()) else {
                    continue;
                };
                if node.is_joint {
                    continue; // The first skin that uses a joint decides.
                }
                node.is_joint = true;
                if let Some(inverse_bind) = inverse_binds.as_ref().and_then(|m| m.get(i)) {
                    let bind = Mat4::from_cols_array_2d(inverse_bind).inverse();
                    // A matrix that is nearly singular inverts to a finite but absurd pose
                    // (an axis 1e38 long), which overflows once posed: the node's own is kept.
                    if plausible_bind(&bind) {
                        node.bind_world = bind;
                    }
                }
            }
        }
        // A node below a skin joint that is not one itself (an `_end` tip, a toe) hangs off
        // that joint's bind pose, not the scene's: where a mesh node carries a transform (an
        // armature exported at 100 times its size) the two differ, and mixing them puts a
        // finger's tip metres from its finger. Parents first, once each (a hostile file's
        // chain of thousands of nodes stays linear).
        let mut order: Vec<usize> = (0..count).filter(|&n| nodes[n].parent.is_none()).collect();
        let mut next = 0;
        while next < order.len() && order.len() <= count {
            for &child in &nodes[order[next]].children {
                if child < count && nodes[child].parent == Some(order[next]) {
                    order.push(child);
                }
            }
            next += 1;
        }
        let mut below_joint = vec![false; count];
        for &n in &order {
            let Some(parent) = nodes[n].parent else {
                continue;
            };
            if nodes[n].is_joint || !(nodes[parent].is_joint || below_joint[parent]) {
                continue;
            }
            below_joint[n] = true;
            nodes[n].bind_world = nodes[parent].bind_world * locals[n];
        }
        let (humanoid, mapping) = humanoid_map::map(document, &nodes)?;
        let fingers = super::fingers::map(document, &nodes, &humanoid);
        Ok(Self {
            nodes,
            humanoid,
            mapping,
            fingers,
        })
    }

    /// The node of a humanoid bone.
    pub fn node(&self, bone: HumanoidBone) -> Option<&RigNode> {
        self.humanoid[bone.index()].and_then(|n| self.nodes.get(n))
    }

    /// A foot node's toes: its one child, or the child named so; none if neither.
    pub fn toes(&self, foot: usize) -> Option<usize> {
        let children = &self.nodes.get(foot)?.children;
        match children.as_slice() {
            [only] => Some(*only),
            _ => children.iter().copied().find(|&c| {
                self.nodes
                    .get(c)
                    .is_some_and(|n| n.name.to_ascii_lowercase().contains("toe"))
            }),
        }
    }
}

/// The farthest a bind pose may place a joint, and the longest and shortest its axes may be: a
/// model in centimetres is a few hundred units tall, one in metres a few.
const MAX_BIND_EXTENT: f32 = 1.0e6;
const MIN_BIND_AXIS: f32 = 1.0e-6;

/// Whether `bind` is a pose a model could have: finite, within [`MAX_BIND_EXTENT`], no axis
/// collapsed or exploded.
fn plausible_bind(bind: &Mat4) -> bool {
    bind.is_finite()
        && bind.w_axis.truncate().length() <= MAX_BIND_EXTENT
        && [bind.x_axis, bind.y_axis, bind.z_axis]
            .iter()
            .all(|axis| (MIN_BIND_AXIS..=MAX_BIND_EXTENT).contains(&axis.truncate().length()))
}
