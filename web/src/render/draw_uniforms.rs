//! Every skinned draw's palette and material of a frame, packed into two uniform buffers bound
//! with dynamic offsets: a frame writes each buffer once, and meshes of one skin (an avatar's
//! body, hair and clothes) share one palette instead of uploading the same matrices again. On
//! WebGL2 each buffer write is a call into the GL; one per draw was two per mesh.

use glam::Mat4;
use shared::avatar::mesh::MAX_JOINTS;

use super::material::Material;

/// The bytes a palette binding covers: the shader's `array<mat4x4<f32>, 256>`.
pub const PALETTE_BINDING_BYTES: u64 = (MAX_JOINTS * 64) as u64;
/// The bytes a material binding covers.
pub const MATERIAL_BINDING_BYTES: u64 = size_of::<Material>() as u64;

/// A frame's uniforms as bytes, and where each draw's are.
#[derive(Debug, Default, PartialEq)]
pub struct Packed {
    /// Every distinct palette, each at an offset aligned for a dynamic binding.
    pub palettes: Vec<u8>,
    /// Every draw's material, likewise.
    pub materials: Vec<u8>,
    /// Per draw: its palette's offset and its material's, bytes.
    pub offsets: Vec<[u32; 2]>,
}

impl Packed {
    /// Packs `draws` (each a palette and a material), offsets a multiple of `alignment` (the
    /// device's `min_uniform_buffer_offset_alignment`). A palette equal to the one before it is
    /// not written again. Palettes past [`MAX_JOINTS`] are cut there.
    pub fn new<'a>(draws: impl Iterator<Item = (&'a [Mat4], Material)>, alignment: u32) -> Self {
        let align = |n: usize| n.next_multiple_of(alignment.max(1) as usize);
        let mut packed = Self::default();
        let mut previous: Option<(&[Mat4], u32)> = None;
        for (palette, material) in draws {
            let palette = &palette[..palette.len().min(MAX_JOINTS)];
            let palette_offset = match previous {
                Some((before, offset)) if before == palette => offset,
                _ => {
                    let offset = align(packed.palettes.len());
                    packed.palettes.resize(offset, 0);
                    for matrix in palette {
                        packed
                            .palettes
                            .extend_from_slice(bytemuck::bytes_of(&matrix.to_cols_array()));
                    }
                    let offset = u32::try_from(offset).unwrap_or(u32::MAX);
                    previous = Some((palette, offset));
                    offset
                }
            };
            let material_offset = align(packed.materials.len());
            packed.materials.resize(material_offset, 0);
            packed
                .materials
                .extend_from_slice(bytemuck::bytes_of(&material));
            packed.offsets.push([
                palette_offset,
                u32::try_from(material_offset).unwrap_or(u32::MAX),
            ]);
        }
        packed
    }

    /// The buffer sizes these need: every binding's window inside its buffer.
    pub fn sizes(&self) -> [u64; 2] {
        let window = |len: usize, last: Option<u32>, binding: u64| {
            let end = last.map_or(0, |offset| u64::from(offset) + binding);
            end.max(len as u64).max(binding)
        };
        let last_palette = self.offsets.iter().map(|o| o[0]).max();
        let last_material = self.offsets.iter().map(|o| o[1]).max();
        [
            window(self.palettes.len(), last_palette, PALETTE_BINDING_BYTES),
            window(self.materials.len(), last_material, MATERIAL_BINDING_BYTES),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model_fade::Dissolve;

    fn material(visibility: f32) -> Material {
        Material::new([1.0; 3], visibility, 0.0, Dissolve::Whole, false)
    }

    #[test]
    fn meshes_of_one_skin_share_a_palette_and_offsets_are_aligned() {
        let body = vec![Mat4::from_translation(glam::Vec3::X); 40];
        let hair = body.clone();
        let other = vec![Mat4::IDENTITY; 3];
        let draws = [
            (body.as_slice(), material(1.0)),
            (hair.as_slice(), material(0.5)),
            (other.as_slice(), material(1.0)),
        ];
        let packed = Packed::new(draws.into_iter(), 256);
        // The body and its hair: one palette; the other mesh's after it, aligned.
        assert_eq!(packed.offsets[0][0], packed.offsets[1][0]);
        assert_eq!(packed.offsets[2][0], (40 * 64_u32).next_multiple_of(256));
        assert_eq!(
            packed.palettes.len(),
            (40 * 64_usize).next_multiple_of(256) + 3 * 64
        );
        // Every material its own, 256 apart.
        assert_eq!(
            packed.offsets.iter().map(|o| o[1]).collect::<Vec<_>>(),
            [0, 256, 512]
        );
        let second: &Material = bytemuck::from_bytes(&packed.materials[256..288]);
        assert_eq!(second.color[3], 0.5);
        // Each binding's window fits in its buffer.
        let [palettes, materials] = packed.sizes();
        assert_eq!(
            palettes,
            u64::from(packed.offsets[2][0]) + PALETTE_BINDING_BYTES
        );
        assert_eq!(materials, 512 + MATERIAL_BINDING_BYTES);
    }

    #[test]
    fn nothing_drawn_still_sizes_one_binding() {
        let packed = Packed::new(std::iter::empty(), 256);
        assert_eq!(
            packed.sizes(),
            [PALETTE_BINDING_BYTES, MATERIAL_BINDING_BYTES]
        );
    }
}
