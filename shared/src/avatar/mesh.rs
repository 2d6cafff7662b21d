//! The skinned triangles of a model, ready for the GPU: positions, normals, four joints and
//! weights per vertex, indices, and which rig node each skin joint is.
//!
//! A mesh without a skin under a bone node (a robot's rigid parts) is read as a skinned mesh
//! of one joint, its own node, with full weight: it then moves with that node like any skin.

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4, Vec3};

use super::rig::{ExternalLoader, load_buffers};
use super::{AvatarError, Stop};

/// At most this many joints per skin: one uniform palette of 256 matrices (16 KiB, WebGL2's
/// limit for a uniform binding).
pub const MAX_JOINTS: usize = 256;

/// One vertex of a skinned mesh.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct SkinnedVertex {
    /// Bind-pose position, model space.
    pub position: [f32; 3],
    /// Bind-pose normal.
    pub normal: [f32; 3],
    /// Indices into the skin's joints.
    pub joints: [u32; 4],
    /// Weights of those joints, summing to 1.
    pub weights: [f32; 4],
    /// Base colour texture coordinates (0, 0 without a texture).
    pub uv: [f32; 2],
}

impl SkinnedVertex {
    /// Where the vertex goes under `palette` (a skin's `model_from_bind` matrices), skinned on
    /// the CPU as the shader skins it (for the feet, tests and picking).
    pub fn skinned_position(&self, palette: &[Mat4]) -> Vec3 {
        let p = Vec3::from_array(self.position).extend(1.0);
        let mut out = glam::Vec4::ZERO;
        for (joint, weight) in self.joints.iter().zip(self.weights) {
            if let Some(matrix) = palette.get(*joint as usize) {
                out += (*matrix * p) * weight;
            }
        }
        out.truncate()
    }
}

/// One skinned primitive.
#[derive(Clone, Debug)]
pub struct SkinnedMesh {
    /// Vertices.
    pub vertices: Vec<SkinnedVertex>,
    /// Triangle list.
    pub indices: Vec<u32>,
    /// For each skin joint, the rig node it is.
    pub joint_nodes: Vec<usize>,
    /// Base colour factor (linear RGBA).
    pub base_color: [f32; 4],
    /// The base colour texture, an index into [`MeshSet::textures`].
    pub texture: Option<usize>,
    /// Fragments whose alpha is below this are not drawn (glTF `MASK`; `BLEND` is drawn as a
    /// mask at 0.5, so hair cards keep their shape); 0 for opaque.
    pub alpha_cutoff: f32,
    /// Both faces are drawn.
    pub double_sided: bool,
}

/// Every mesh of a model and the textures they use.
#[derive(Clone, Debug, Default)]
pub struct MeshSet {
    /// The meshes, one per primitive (rigid parts merged by material).
    pub meshes: Vec<SkinnedMesh>,
    /// Decoded base colour textures.
    pub textures: Vec<super::texture::TextureData>,
    /// What could not be used but did not stop the model (a missing texture).
    pub warnings: Vec<String>,
}

/// Reads every triangle primitive of a model: skinned ones as they are, rigid ones (a mesh on a
/// node without a skin) moved into bind space with `bind_world` (each node's bind transform,
/// from the rig) and bound to their node.
///
/// The images its materials draw are counted against the model's pixel budget from their
/// headers before any is decoded; `stop` is asked before each is.
pub fn load_skinned_meshes(
    bytes: &[u8],
    external: ExternalLoader<'_>,
    bind_world: &[Mat4],
    stop: Stop<'_>,
) -> Result<MeshSet, AvatarError> {
    let gltf = super::limits::parse(bytes)?;
    let buffers = load_buffers(&gltf, external)?;
    check_drawn_images(&gltf.document, &buffers, external)?;
    let get = |buffer: gltf::Buffer<'_>| buffers.get(buffer.index()).map(Vec::as_slice);
    let mut meshes = Vec::new();
    let mut rigid_parts = Vec::new();
    let mut textures = Textures::default();
    for node in gltf.document.nodes() {
        let Some(mesh) = node.mesh() else {
            continue;
        };
        let (joint_nodes, rigid): (Vec<usize>, Option<Mat4>) = match node.skin() {
            Some(skin) => (skin.joints().map(|j| j.index()).collect(), None),
            None => {
                let world = bind_world
                    .get(node.index())
                    .copied()
                    .unwrap_or(Mat4::IDENTITY);
                (vec![node.index()], Some(world))
            }
        };
        // Normals go through the inverse transpose, so a scaled part keeps its shading.
        let normal_from_local = rigid.map(|world| Mat3::from_mat4(world).inverse().transpose());
        if joint_nodes.len() > MAX_JOINTS {
            return Err(AvatarError::Parse(format!(
                "a skin has {} joints; at most {MAX_JOINTS} are supported",
                joint_nodes.len()
            )));
        }
        for primitive in mesh.primitives() {
            if primitive.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            let reader = primitive.reader(get);
            let Some(positions) = reader.read_positions() else {
                continue;
            };
            let mut positions: Vec<[f32; 3]> = positions.collect();
            let count = positions.len();
            let mut normals: Vec<[f32; 3]> = reader
                .read_normals()
                .map_or_else(|| vec![[0.0, 1.0, 0.0]; count], Iterator::collect);
            // A rigid part ignores any joints it may carry: its one joint is its node.
            let joints: Vec<[u16; 4]> = reader
                .read_joints(0)
                .filter(|_| rigid.is_none())
                .map_or_else(|| vec![[0; 4]; count], |j| j.into_u16().collect());
            let weights: Vec<[f32; 4]> = reader
                .read_weights(0)
                .filter(|_| rigid.is_none())
                .map_or_else(
                    || vec![[1.0, 0.0, 0.0, 0.0]; count],
                    |w| w.into_f32().collect(),
                );
            let material = primitive.material();
            let pbr = material.pbr_metallic_roughness();
            let texture_info = pbr.base_color_texture();
            let uvs: Vec<[f32; 2]> = texture_info
                .as_ref()
                .and_then(|info| reader.read_tex_coords(info.tex_coord()))
                .map_or_else(|| vec![[0.0; 2]; count], |t| t.into_f32().collect());
            let texture = match texture_info {
                None => None,
                Some(info) => textures.of(info.texture().source(), &buffers, external, stop)?,
            };
            let alpha_cutoff = match material.alpha_mode() {
                gltf::material::AlphaMode::Opaque => 0.0,
                gltf::material::AlphaMode::Mask => material.alpha_cutoff().unwrap_or(0.5),
                gltf::material::AlphaMode::Blend => 0.5,
            };
            if let (Some(world), Some(normal_from_local)) = (rigid, normal_from_local) {
                for p in &mut positions {
                    *p = world.transform_point3(Vec3::from_array(*p)).to_array();
                }
                for n in &mut normals {
                    *n = (normal_from_local * Vec3::from_array(*n))
                        .normalize_or(Vec3::Y)
                        .to_array();
                }
            }
            if normals.len() != count
                || joints.len() != count
                || weights.len() != count
                || uvs.len() != count
            {
                return Err(AvatarError::Parse(
                    "vertex attributes of different lengths".to_owned(),
                ));
            }
            let vertices = (0..count)
                .map(|i| {
                    let j = joints[i].map(u32::from);
                    if j.iter().any(|&j| j as usize >= joint_nodes.len()) {
                        return Err(AvatarError::Parse(format!(
                            "vertex {i} names a joint the skin lacks"
                        )));
                    }
                    Ok(SkinnedVertex {
                        position: positions[i],
                        normal: normals[i],
                        joints: j,
                        weights: weights[i],
                        uv: uvs[i],
                    })
                })
                .collect::<Result<Vec<_>, _>>()?;
            let indices: Vec<u32> = match reader.read_indices() {
                Some(indices) => indices.into_u32().collect(),
                None => (0..count as u32).collect(),
            };
            if indices.iter().any(|&i| i as usize >= count) {
                return Err(AvatarError::Parse(
                    "an index points past the vertices".to_owned(),
                ));
            }
            let mesh = SkinnedMesh {
                vertices,
                indices,
                joint_nodes: joint_nodes.clone(),
                base_color: pbr.base_color_factor(),
                texture,
                alpha_cutoff,
                double_sided: material.double_sided(),
            };
            if rigid.is_some() {
                rigid_parts.push(mesh);
            } else {
                meshes.push(mesh);
            }
        }
    }
    meshes.extend(merge_rigid_parts(rigid_parts));
    let Textures {
        textures,
        mut warnings,
        ..
    } = textures;
    warnings.dedup();
    Ok(MeshSet {
        meshes,
        textures,
        warnings,
    })
}

/// Counts the images a file's materials draw against the model's pixel budget, from their
/// headers, before any is decoded.
fn check_drawn_images(
    document: &gltf::Document,
    buffers: &[Vec<u8>],
    external: ExternalLoader<'_>,
) -> Result<(), AvatarError> {
    let mut drawn_images: Vec<gltf::Image<'_>> = Vec::new();
    for mesh in document.meshes() {
        for primitive in mesh.primitives() {
            let texture = primitive
                .material()
                .pbr_metallic_roughness()
                .base_color_texture();
            if let Some(image) = texture.map(|info| info.texture().source())
                && !drawn_images.iter().any(|i| i.index() == image.index())
            {
                drawn_images.push(image);
            }
        }
    }
    let sizes = super::texture::image_sizes(drawn_images.into_iter(), buffers, external);
    super::limits::check_image_budget(&sizes, super::texture::MAX_TEXTURE_SIDE)
}

/// A model's textures as its primitives ask for them: each image decoded once, however many
/// primitives use it.
#[derive(Default)]
struct Textures {
    textures: Vec<super::texture::TextureData>,
    /// glTF image index → texture index.
    of_image: std::collections::HashMap<usize, usize>,
    /// The images that could not be had.
    warnings: Vec<String>,
}

impl Textures {
    /// The texture of `image`, decoded now if it was not before (`stop` is asked first). One
    /// that cannot be had (an external file not uploaded with the model, a broken image)
    /// leaves the base colour: the avatar still moves, untextured.
    fn of(
        &mut self,
        image: gltf::Image<'_>,
        buffers: &[Vec<u8>],
        external: ExternalLoader<'_>,
        stop: Stop<'_>,
    ) -> Result<Option<usize>, AvatarError> {
        let index = image.index();
        if let Some(&known) = self.of_image.get(&index) {
            return Ok(Some(known));
        }
        if stop() {
            return Err(AvatarError::Stopped);
        }
        match super::texture::load_image(image, buffers, external) {
            Ok(decoded) => {
                self.textures.push(decoded);
                self.of_image.insert(index, self.textures.len() - 1);
                Ok(Some(self.textures.len() - 1))
            }
            Err(err) => {
                self.warnings
                    .push(format!("drawn without its texture: {err}"));
                Ok(None)
            }
        }
    }
}

/// Rigid parts of one colour become one mesh with a joint per part's node: one draw instead of
/// one per part (the debug robot has 66 parts in 3 colours).
fn merge_rigid_parts(parts: Vec<SkinnedMesh>) -> Vec<SkinnedMesh> {
    let mut merged: Vec<SkinnedMesh> = Vec::new();
    for part in parts {
        let node = part.joint_nodes.first().copied().unwrap_or_default();
        let target = merged.iter_mut().find(|m| {
            m.base_color == part.base_color
                && m.texture == part.texture
                && m.alpha_cutoff == part.alpha_cutoff
                && m.double_sided == part.double_sided
                && (m.joint_nodes.contains(&node) || m.joint_nodes.len() < MAX_JOINTS)
        });
        let Some(target) = target else {
            merged.push(part);
            continue;
        };
        let slot = match target.joint_nodes.iter().position(|&n| n == node) {
            Some(slot) => slot,
            None => {
                target.joint_nodes.push(node);
                target.joint_nodes.len() - 1
            }
        } as u32;
        let offset = target.vertices.len() as u32;
        target
            .vertices
            .extend(part.vertices.into_iter().map(|v| SkinnedVertex {
                joints: [slot, 0, 0, 0],
                ..v
            }));
        target
            .indices
            .extend(part.indices.into_iter().map(|i| i + offset));
    }
    merged
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::avatar::NEVER_STOP;
    use crate::avatar::mannequin::{SLOT_COLORS, mannequin_glb};

    #[test]
    fn the_mannequin_has_one_box_per_bone() {
        let set = load_skinned_meshes(&mannequin_glb(SLOT_COLORS[1]), &|_| None, &[], NEVER_STOP)
            .unwrap();
        assert!(set.textures.is_empty());
        let meshes = set.meshes;
        assert_eq!(meshes.len(), 1);
        let mesh = &meshes[0];
        // The 19 humanoid bones and 15 finger joints on each hand.
        let bones = 19 + 2 * 15;
        assert_eq!(mesh.joint_nodes.len(), bones);
        assert_eq!(mesh.vertices.len(), bones * 24);
        assert_eq!(mesh.indices.len(), bones * 36);
        assert_eq!(mesh.base_color[..3], SLOT_COLORS[1]);
    }

    #[test]
    fn a_broken_file_is_an_error_not_a_panic() {
        let mut glb = mannequin_glb(SLOT_COLORS[0]);
        glb.truncate(glb.len() / 2);
        assert!(load_skinned_meshes(&glb, &|_| None, &[], NEVER_STOP).is_err());
        assert!(load_skinned_meshes(b"not a model", &|_| None, &[], NEVER_STOP).is_err());
    }
}
