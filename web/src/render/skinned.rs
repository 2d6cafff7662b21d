//! The skinned meshes' pipelines (`shaders/skinned.wgsl`): avatars and sets alike, each draw's
//! palette and material at an offset into two uniform buffers, its base colour texture beside;
//! plain and mirrored, opaque and cut out, culled and two-sided.

use shared::avatar::mesh::SkinnedVertex;

use super::draw_uniforms::{MATERIAL_BINDING_BYTES, PALETTE_BINDING_BYTES};
use super::pipelines::{
    PipelineSpec, create_pipeline, dynamic_uniform_entry, sampler_entry, stage_shader,
    texture_entry,
};

/// The skinned shader's fragment entries: whole opaque draws, and those that may discard
/// fragments (an alpha mask, a crossfade's dither).
const FRAGMENT_ENTRIES: [&str; 2] = ["fs_opaque", "fs_skinned"];

/// The pipelines, their bindings' layouts and the texture sampler.
pub struct SkinnedPipelines {
    /// Per fragment entry ([`FRAGMENT_ENTRIES`]: opaque, cut out), the plain and the mirrored
    /// pipeline.
    culled: [[wgpu::RenderPipeline; 2]; 2],
    /// For double-sided materials (hair, cloth): nothing culled; opaque and cut out.
    two_sided: [wgpu::RenderPipeline; 2],
    /// A draw's palette and material (group 1).
    pub avatar_layout: wgpu::BindGroupLayout,
    /// A draw's base colour texture and sampler (group 2).
    pub texture_layout: wgpu::BindGroupLayout,
    /// Trilinear, repeating.
    pub sampler: wgpu::Sampler,
}

impl SkinnedPipelines {
    /// For targets of `format`, with the renderer's globals layout.
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        globals: &wgpu::BindGroupLayout,
    ) -> Self {
        let shader = stage_shader(
            device,
            "skinned.wgsl",
            include_str!("../shaders/skinned.wgsl"),
        );
        let avatar_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("avatar"),
            entries: &[
                dynamic_uniform_entry(0, PALETTE_BINDING_BYTES),
                dynamic_uniform_entry(1, MATERIAL_BINDING_BYTES),
            ],
        });
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("base colour texture"),
            entries: &[texture_entry(0), sampler_entry(1)],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skinned"),
            bind_group_layouts: &[Some(globals), Some(&avatar_layout), Some(&texture_layout)],
            immediate_size: 0,
        });
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: size_of::<SkinnedVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32x4, 3 => Float32x4, 4 => Float32x2],
        })];
        let spec = PipelineSpec {
            label: "avatars",
            layout: &layout,
            module: &shader,
            vertex_entry: "vs_skinned",
            fragment_entry: "fs_skinned",
            buffers: &buffers,
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull: true,
            mirrored: false,
        };
        let culled = FRAGMENT_ENTRIES.map(|fragment_entry| {
            [false, true].map(|mirrored| {
                create_pipeline(
                    device,
                    format,
                    &PipelineSpec {
                        mirrored,
                        fragment_entry,
                        ..spec
                    },
                )
            })
        });
        let two_sided = FRAGMENT_ENTRIES.map(|fragment_entry| {
            create_pipeline(
                device,
                format,
                &PipelineSpec {
                    label: "avatars, two-sided",
                    cull: false,
                    fragment_entry,
                    ..spec
                },
            )
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("base colour"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        Self {
            culled,
            two_sided,
            avatar_layout,
            texture_layout,
            sampler,
        }
    }

    /// The pipeline for a mesh: cut out (it may discard fragments) or opaque, double-sided or
    /// culled, and for a culled one mirrored (`1`) or not (`0`).
    pub fn for_mesh(
        &self,
        cut_out: bool,
        double_sided: bool,
        mirrored: usize,
    ) -> &wgpu::RenderPipeline {
        let entry = usize::from(cut_out);
        if double_sided {
            &self.two_sided[entry]
        } else {
            &self.culled[entry][mirrored]
        }
    }
}
