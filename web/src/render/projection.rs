//! The projection pass: the stage's picture (drawn offscreen first) or a test pattern, through
//! the output's warp mesh onto the target, with soft edges, trim, black-level lift and masks
//! (`shaders/projection.wgsl`). One full-screen pass; an output whose projection changes
//! nothing ([`Projection::is_identity`]) and shows no pattern skips it and draws straight in.

use shared::projection::{Projection, TestPattern};
use wgpu::util::DeviceExt as _;

use super::pipelines::{sampler_entry, stage_shader, texture_entry, uniform_entry};
use super::{RowOrder, target_descriptor};
use crate::mask_raster::{MaskLight, mask_light};
use crate::test_pattern::pattern_rgba;
use crate::warp_mesh::{WarpMesh, WarpVertex};

/// `Mapping` in `shaders/projection.wgsl`, field for field.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MappingUniforms {
    /// Per side (top, right, bottom, left): width, curve, 1 / gamma, unused.
    pub edges: [[f32; 4]; 4],
    /// Colour × brightness, and the black-level lift.
    pub trim: [f32; 4],
    /// Decode the picture, encode the output, bottom-up rows, unused (1 or 0 each).
    pub flags: [f32; 4],
    /// The target's width and height, pixels, then unused.
    pub target_size: [f32; 4],
}

impl MappingUniforms {
    /// For `projection` onto a target of `size` whose rows run `rows`, from a picture whose
    /// texels are sRGB-encoded values if `decode`, into a target that is not sRGB if `encode`.
    pub fn new(
        projection: &Projection,
        size: (u32, u32),
        rows: RowOrder,
        decode: bool,
        encode: bool,
    ) -> Self {
        let flag = |on: bool| if on { 1.0 } else { 0.0 };
        let trim = &projection.trim;
        Self {
            edges: projection
                .edges
                .map(|e| [e.width, e.curve, 1.0 / e.gamma.max(0.1), 0.0]),
            trim: [
                trim.colour[0] * trim.brightness,
                trim.colour[1] * trim.brightness,
                trim.colour[2] * trim.brightness,
                trim.black_lift,
            ],
            flags: [
                flag(decode),
                flag(encode),
                flag(rows == RowOrder::BottomUp),
                0.0,
            ],
            target_size: [size.0 as f32, size.1 as f32, 0.0, 0.0],
        }
    }
}

/// What the pass draws from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Source {
    /// The stage's picture, drawn into [`ProjectionPass::picture_view`].
    Stage,
    /// The test pattern.
    Pattern,
}

/// A pattern on the GPU and what it was drawn for.
struct PatternTexture {
    pattern: TestPattern,
    name: String,
    size: (u32, u32),
    view: wgpu::TextureView,
    bind_group: wgpu::BindGroup,
}

/// The largest side a test pattern is drawn at (on the CPU, once per change).
const MAX_PATTERN_SIDE: u32 = 2048;

/// The pass, its picture and what it last mapped.
pub struct ProjectionPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    uniforms: wgpu::Buffer,
    picture_format: wgpu::TextureFormat,
    target_format: wgpu::TextureFormat,
    size: (u32, u32),
    picture: wgpu::Texture,
    picture_view: wgpu::TextureView,
    mask: wgpu::TextureView,
    stage_bind_group: wgpu::BindGroup,
    pattern: Option<PatternTexture>,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    /// The projection the mesh and the mask are of, and the size the mask was made for.
    mapped: Option<(Projection, (u32, u32))>,
    source: Source,
}

impl ProjectionPass {
    /// For a stage picture of `picture_format` (the stage renderer's) drawn onto targets of
    /// `target_format`, `size` pixels; mapping nothing until [`ProjectionPass::set`].
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        picture_format: wgpu::TextureFormat,
        target_format: wgpu::TextureFormat,
        size: (u32, u32),
    ) -> Self {
        let module = stage_shader(
            device,
            "projection.wgsl",
            include_str!("../shaders/projection.wgsl"),
        );
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("projection"),
            entries: &[
                uniform_entry(1),
                texture_entry(2),
                sampler_entry(3),
                texture_entry(4),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("projection"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("projection"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_projection"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: size_of::<WarpVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x2],
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_projection"),
                compilation_options: Default::default(),
                targets: &[Some(target_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("projection"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("projection"),
            size: size_of::<MappingUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mask = upload_mask(device, queue, &mask_light(&[], size));
        let picture = create_picture(device, picture_format, size);
        let picture_view = picture.create_view(&wgpu::TextureViewDescriptor::default());
        let (vertices, indices, index_count) = upload_mesh(device, &WarpMesh::default());
        let stage_bind_group =
            bind_group(device, &layout, &uniforms, &picture_view, &sampler, &mask);
        Self {
            pipeline,
            layout,
            sampler,
            uniforms,
            picture_format,
            target_format,
            size,
            picture,
            picture_view,
            mask,
            stage_bind_group,
            pattern: None,
            vertices,
            indices,
            index_count,
            mapped: None,
            source: Source::Stage,
        }
    }

    /// The pass's binding drawing from `picture`, with the current mask.
    fn binding(&self, device: &wgpu::Device, picture: &wgpu::TextureView) -> wgpu::BindGroup {
        bind_group(
            device,
            &self.layout,
            &self.uniforms,
            picture,
            &self.sampler,
            &self.mask,
        )
    }

    /// Where the stage's picture is drawn (top-down rows, the pass's size).
    pub fn picture_view(&self) -> &wgpu::TextureView {
        &self.picture_view
    }

    /// The picture's texture (tests write a known picture into it).
    pub fn picture(&self) -> &wgpu::Texture {
        &self.picture
    }

    /// Follows the target to a new size.
    pub fn resize(&mut self, device: &wgpu::Device, size: (u32, u32)) {
        if size == self.size {
            return;
        }
        self.size = size;
        self.picture = create_picture(device, self.picture_format, size);
        self.picture_view = self
            .picture
            .create_view(&wgpu::TextureViewDescriptor::default());
        self.stage_bind_group = self.binding(device, &self.picture_view);
        // The mask follows the raster's aspect and the pattern its size: both are made again.
        self.mapped = None;
        self.pattern = None;
    }

    /// Maps `projection` from now on, showing `pattern` (with the output's `name`) instead of
    /// the stage if there is one; remakes only what changed.
    pub fn set(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        projection: &Projection,
        pattern: Option<(TestPattern, &str)>,
    ) {
        let mapped = self
            .mapped
            .as_ref()
            .is_some_and(|(p, size)| p == projection && *size == self.size);
        if !mapped {
            let masks_same = self
                .mapped
                .as_ref()
                .is_some_and(|(p, size)| p.masks == projection.masks && *size == self.size);
            if !masks_same {
                self.mask = upload_mask(device, queue, &mask_light(&projection.masks, self.size));
            }
            let (vertices, indices, index_count) = upload_mesh(device, &WarpMesh::of(projection));
            self.vertices = vertices;
            self.indices = indices;
            self.index_count = index_count;
            self.mapped = Some((projection.clone(), self.size));
            self.stage_bind_group = self.binding(device, &self.picture_view);
            // A pattern up keeps its pixels; only its binding takes the new mask.
            if let Some(view) = self.pattern.as_ref().map(|p| p.view.clone()) {
                let binding = self.binding(device, &view);
                if let Some(shown) = &mut self.pattern {
                    shown.bind_group = binding;
                }
            }
        }
        self.source = match pattern {
            None => Source::Stage,
            Some((pattern, name)) => {
                self.show_pattern(device, queue, pattern, name);
                Source::Pattern
            }
        };
    }

    /// Draws `pattern` for this size and mask, unless it is up already.
    fn show_pattern(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        pattern: TestPattern,
        name: &str,
    ) {
        let shown = self
            .pattern
            .as_ref()
            .is_some_and(|p| p.pattern == pattern && p.name == name && p.size == self.size);
        if shown {
            return;
        }
        let (width, height) = self.size;
        let scale = f64::from(MAX_PATTERN_SIDE) / f64::from(width.max(height).max(1));
        let drawn = if scale < 1.0 {
            (
                ((f64::from(width) * scale) as u32).max(1),
                ((f64::from(height) * scale) as u32).max(1),
            )
        } else {
            (width.max(1), height.max(1))
        };
        let rgba = pattern_rgba(pattern, name, drawn);
        let texture = device.create_texture_with_data(
            queue,
            &target_descriptor(
                "test pattern",
                drawn,
                wgpu::TextureFormat::Rgba8UnormSrgb,
                wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            ),
            wgpu::util::TextureDataOrder::LayerMajor,
            &rgba,
        );
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let bind_group = self.binding(device, &view);
        self.pattern = Some(PatternTexture {
            pattern,
            name: name.to_owned(),
            size: self.size,
            view,
            bind_group,
        });
    }

    /// Draws the mapped picture into `target` (of the pass's size, rows running `rows`),
    /// black where the picture does not reach; submits the work.
    pub fn draw(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        rows: RowOrder,
    ) {
        let default = Projection::default();
        let projection = self.mapped.as_ref().map_or(&default, |(p, _)| p);
        let (bind_group, decode) = match (self.source, &self.pattern) {
            (Source::Pattern, Some(pattern)) => (&pattern.bind_group, false),
            _ => (&self.stage_bind_group, !self.picture_format.is_srgb()),
        };
        let uniforms = MappingUniforms::new(
            projection,
            self.size,
            rows,
            decode,
            !self.target_format.is_srgb(),
        );
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms));
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("projection"),
        });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("projection"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if self.index_count > 0 {
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, bind_group, &[]);
                pass.set_vertex_buffer(0, self.vertices.slice(..));
                pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..self.index_count, 0, 0..1);
            }
        }
        queue.submit([encoder.finish()]);
    }
}

/// The offscreen picture the stage draws into: sampled by the pass, written by tests.
fn create_picture(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    (width, height): (u32, u32),
) -> wgpu::Texture {
    device.create_texture(&target_descriptor(
        "stage picture",
        (width.max(1), height.max(1)),
        format,
        wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_DST,
    ))
}

fn upload_mask(device: &wgpu::Device, queue: &wgpu::Queue, light: &MaskLight) -> wgpu::TextureView {
    device
        .create_texture_with_data(
            queue,
            &target_descriptor(
                "mask light",
                (light.width, light.height),
                wgpu::TextureFormat::R8Unorm,
                wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            ),
            wgpu::util::TextureDataOrder::LayerMajor,
            &light.texels,
        )
        .create_view(&wgpu::TextureViewDescriptor::default())
}

fn upload_mesh(device: &wgpu::Device, mesh: &WarpMesh) -> (wgpu::Buffer, wgpu::Buffer, u32) {
    // A buffer is never empty (wgpu refuses a zero-sized vertex buffer slice).
    let zero = [WarpVertex {
        clip: [0.0; 4],
        uv: [0.0; 2],
    }];
    let vertices: &[WarpVertex] = if mesh.vertices.is_empty() {
        &zero
    } else {
        &mesh.vertices
    };
    let indices: &[u32] = if mesh.indices.is_empty() {
        &[0; 3]
    } else {
        &mesh.indices
    };
    let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("warp mesh"),
        contents: bytemuck::cast_slice(vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let index_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("warp mesh indices"),
        contents: bytemuck::cast_slice(indices),
        usage: wgpu::BufferUsages::INDEX,
    });
    (vertex_buffer, index_buffer, mesh.indices.len() as u32)
}

fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    uniforms: &wgpu::Buffer,
    picture: &wgpu::TextureView,
    sampler: &wgpu::Sampler,
    mask: &wgpu::TextureView,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("projection"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 1,
                resource: uniforms.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::TextureView(picture),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
            wgpu::BindGroupEntry {
                binding: 4,
                resource: wgpu::BindingResource::TextureView(mask),
            },
        ],
    })
}
