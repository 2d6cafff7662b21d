//! The stage's drawing, on any wgpu device: the floor, the skinned avatars and the skeleton view,
//! into a colour target the caller gives (the canvas's surface in the browser, an offscreen
//! texture in tests). Only WebGL2's limits are assumed: uniforms, no storage buffers.

mod background;
mod draw_uniforms;
mod material;
mod mipmaps;
mod shadows;
pub mod view;

use glam::Mat4;
use wgpu::util::DeviceExt as _;

use shared::avatar::mesh::{SkinnedMesh, SkinnedVertex};
use shared::avatar::scenery::SetScene;
use shared::avatar::texture::Texture;

use crate::scene::{self, CubeInstance, LineVertex, SceneDraw};
use background::BackgroundDraw;
use draw_uniforms::{MATERIAL_BINDING_BYTES, PALETTE_BINDING_BYTES, Packed};
pub use material::Dissolve;
use material::Material;
use shadows::ShadowDraw;
pub use view::{ContactShadow, Globals, RowOrder, StageView};

/// A skinned mesh uploaded to the GPU, by [`StageRenderer::upload_mesh`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshId(usize);

/// The format of offscreen renders (films, tests): 8-bit RGBA, sRGB encoded by the GPU.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// One skinned mesh of an avatar to draw this frame.
pub struct AvatarDraw<'a> {
    /// Which mesh.
    pub mesh: MeshId,
    /// `stage_from_bind` per skin joint.
    pub palette: &'a [Mat4],
    /// Base colour (linear RGB).
    pub color: [f32; 3],
    /// 0..1.
    pub visibility: f32,
    /// How much of it is drawn (a model's crossfade).
    pub dissolve: Dissolve,
}

/// An [`AvatarDraw`] that owns its palette: built for a frame, lent to [`StageRenderer::draw`].
#[derive(Clone, Debug)]
pub struct PosedMesh {
    /// Which mesh.
    pub mesh: MeshId,
    /// `stage_from_bind` per skin joint.
    pub palette: Vec<Mat4>,
    /// Base colour (linear RGB).
    pub color: [f32; 3],
    /// 0..1.
    pub visibility: f32,
    /// How much of it is drawn.
    pub dissolve: Dissolve,
}

impl PosedMesh {
    /// A posed model's parts ([`crate::slot_pose::pose_slot_model`]) as draws of its meshes
    /// on the GPU (`meshes`, uploaded in the model's order).
    pub fn of_parts(
        parts: Vec<crate::slot_pose::PosedPart>,
        meshes: &[MeshId],
        visibility: f32,
        dissolve: Dissolve,
    ) -> impl Iterator<Item = Self> + '_ {
        parts.into_iter().zip(meshes).map(move |(part, mesh)| Self {
            mesh: *mesh,
            palette: part.palette,
            color: part.color,
            visibility,
            dissolve,
        })
    }

    /// The draw, borrowing the palette.
    pub fn draw(&self) -> AvatarDraw<'_> {
        AvatarDraw {
            mesh: self.mesh,
            palette: &self.palette,
            color: self.color,
            visibility: self.visibility,
            dissolve: self.dissolve,
        }
    }
}

/// The draws of a set whose meshes are `meshes` (uploaded in order), `weight` of it seen: each
/// mesh where the file put it, in its own colour.
pub fn scenery_draws<'a>(set: &'a SetScene, meshes: &[MeshId], weight: f32) -> Vec<AvatarDraw<'a>> {
    if weight <= 0.0 {
        return Vec::new();
    }
    set.meshes
        .iter()
        .zip(&set.palettes)
        .zip(meshes)
        .map(|((mesh, palette), id)| {
            let [r, g, b, _] = mesh.base_color;
            AvatarDraw {
                mesh: *id,
                palette,
                color: [r, g, b],
                visibility: weight.min(1.0),
                dissolve: Dissolve::Whole,
            }
        })
        .collect()
}

/// A texture uploaded to the GPU, by [`StageRenderer::upload_texture`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TextureId(usize);

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    /// Its base colour texture (the white one without), with the sampler.
    texture_bind_group: wgpu::BindGroup,
    /// Whether that is a texture (the shader skips sampling the white one).
    textured: bool,
    alpha_cutoff: f32,
    double_sided: bool,
}

/// The frame's packed palettes and materials ([`draw_uniforms::Packed`]) on the GPU, one bind
/// group over both with dynamic offsets; grown when a frame needs more.
struct UniformBuffers {
    palettes: wgpu::Buffer,
    materials: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

impl UniformBuffers {
    fn new(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        [palettes, materials]: [u64; 2],
    ) -> Self {
        let buffer = |label: &str, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let palettes = buffer("joint palettes", palettes);
        let materials = buffer("avatar materials", materials);
        fn window(buffer: &wgpu::Buffer, size: u64) -> wgpu::BindingResource<'_> {
            wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer,
                offset: 0,
                size: wgpu::BufferSize::new(size),
            })
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("avatar"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: window(&palettes, PALETTE_BINDING_BYTES),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: window(&materials, MATERIAL_BINDING_BYTES),
                },
            ],
        });
        Self {
            palettes,
            materials,
            bind_group,
        }
    }
}

pub(crate) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24Plus;
/// Six bodies of 25 joints.
const MAX_CUBES: usize = 6 * 25;
/// Six bodies of 24 bones, two vertices each.
const MAX_LINE_VERTICES: usize = 6 * 24 * 2;

/// Everything needed to draw the stage on one device.
pub struct StageRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    size: (u32, u32),
    depth: wgpu::TextureView,
    encode_srgb: bool,
    /// How the targets drawn into lay out their rows.
    rows: RowOrder,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Culled pipelines come in pairs: the plain one and the mirrored one (whose triangles
    /// wind the other way on screen).
    cube_pipelines: [wgpu::RenderPipeline; 2],
    line_pipeline: wgpu::RenderPipeline,
    background: BackgroundDraw,
    shadows: ShadowDraw,
    cube_vertices: wgpu::Buffer,
    cube_instances: wgpu::Buffer,
    line_vertices: wgpu::Buffer,
    grid: wgpu::Buffer,
    grid_vertex_count: u32,
    /// Per fragment entry ([`SKINNED_FRAGMENT_ENTRIES`]: opaque, cut out), the plain and the
    /// mirrored pipeline.
    skinned_pipelines: [[wgpu::RenderPipeline; 2]; 2],
    /// For double-sided materials (hair, cloth): nothing culled; opaque and cut out.
    skinned_two_sided_pipelines: [wgpu::RenderPipeline; 2],
    avatar_layout: wgpu::BindGroupLayout,
    texture_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    /// Untextured meshes sample this 1×1 white texture.
    white: wgpu::TextureView,
    textures: Vec<Option<wgpu::Texture>>,
    meshes: Vec<Option<GpuMesh>>,
    uniforms: UniformBuffers,
    /// The device's alignment of a dynamic uniform offset, bytes.
    uniform_alignment: u32,
}

impl StageRenderer {
    /// Pipelines and buffers for drawing into `format` targets of `width` × `height` pixels.
    /// A target format that is not sRGB gets its output encoded by the shaders.
    pub fn new(
        device: wgpu::Device,
        queue: wgpu::Queue,
        format: wgpu::TextureFormat,
        (width, height): (u32, u32),
    ) -> Self {
        let encode_srgb = !format.is_srgb();
        let depth = create_depth(&device, width, height);

        let shader = stage_shader(
            &device,
            "skeleton.wgsl",
            include_str!("../shaders/skeleton.wgsl"),
        );
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[uniform_entry(0)],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skeleton"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });

        let cube_layouts = [
            Some(wgpu::VertexBufferLayout {
                array_stride: 24,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: size_of::<CubeInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &wgpu::vertex_attr_array![2 => Float32x3, 3 => Float32, 4 => Float32x4],
            }),
        ];
        let line_layouts = [Some(wgpu::VertexBufferLayout {
            array_stride: size_of::<LineVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &[
                wgpu::VertexAttribute {
                    format: wgpu::VertexFormat::Float32x3,
                    offset: 0,
                    shader_location: 0,
                },
                wgpu::VertexAttribute {
                    format: wgpu::VertexFormat::Float32x4,
                    offset: 16,
                    shader_location: 1,
                },
            ],
        })];
        let cube_spec = PipelineSpec {
            label: "cubes",
            layout: &pipeline_layout,
            module: &shader,
            vertex_entry: "vs_cube",
            fragment_entry: "fs_main",
            buffers: &cube_layouts,
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull: true,
            mirrored: false,
        };
        let cube_pipelines = [false, true].map(|mirrored| {
            create_pipeline(
                &device,
                format,
                &PipelineSpec {
                    mirrored,
                    ..cube_spec
                },
            )
        });
        let line_pipeline = create_pipeline(
            &device,
            format,
            &PipelineSpec {
                label: "lines",
                layout: &pipeline_layout,
                module: &shader,
                vertex_entry: "vs_line",
                fragment_entry: "fs_main",
                buffers: &line_layouts,
                topology: wgpu::PrimitiveTopology::LineList,
                cull: false,
                mirrored: false,
            },
        );

        let skinned_shader = stage_shader(
            &device,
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
        let uniforms = UniformBuffers::new(&device, &avatar_layout, Packed::default().sizes());
        let uniform_alignment = device.limits().min_uniform_buffer_offset_alignment;
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("base colour texture"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let skinned_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skinned"),
            bind_group_layouts: &[Some(&layout), Some(&avatar_layout), Some(&texture_layout)],
            immediate_size: 0,
        });
        let skinned_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: size_of::<SkinnedVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32x4, 3 => Float32x4, 4 => Float32x2],
        })];
        let skinned_spec = PipelineSpec {
            label: "avatars",
            layout: &skinned_layout,
            module: &skinned_shader,
            vertex_entry: "vs_skinned",
            fragment_entry: "fs_skinned",
            buffers: &skinned_buffers,
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull: true,
            mirrored: false,
        };
        let skinned_pipelines = SKINNED_FRAGMENT_ENTRIES.map(|fragment_entry| {
            [false, true].map(|mirrored| {
                create_pipeline(
                    &device,
                    format,
                    &PipelineSpec {
                        mirrored,
                        fragment_entry,
                        ..skinned_spec
                    },
                )
            })
        });
        let skinned_two_sided_pipelines = SKINNED_FRAGMENT_ENTRIES.map(|fragment_entry| {
            create_pipeline(
                &device,
                format,
                &PipelineSpec {
                    label: "avatars, two-sided",
                    cull: false,
                    fragment_entry,
                    ..skinned_spec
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
        let white = upload_rgba(&device, &queue, 1, 1, &[255; 4])
            .create_view(&wgpu::TextureViewDescriptor::default());
        let cube_vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("unit cube"),
            contents: bytemuck::cast_slice(&scene::unit_cube()),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let cube_instances = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("joint cubes"),
            size: (MAX_CUBES * size_of::<CubeInstance>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let line_vertices = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bone lines"),
            size: (MAX_LINE_VERTICES * size_of::<LineVertex>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let grid_lines = scene::floor_grid();
        let grid = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("floor grid"),
            contents: bytemuck::cast_slice(&grid_lines),
            usage: wgpu::BufferUsages::VERTEX,
        });

        let background = BackgroundDraw::new(&device, format, &layout);
        let shadows = ShadowDraw::new(&device, format, &layout);

        Self {
            device,
            queue,
            size: (width, height),
            depth,
            encode_srgb,
            rows: RowOrder::TopDown,
            globals,
            bind_group,
            cube_pipelines,
            line_pipeline,
            background,
            shadows,
            cube_vertices,
            cube_instances,
            line_vertices,
            grid,
            grid_vertex_count: grid_lines.len() as u32,
            skinned_pipelines,
            skinned_two_sided_pipelines,
            avatar_layout,
            texture_layout,
            sampler,
            white,
            textures: Vec::new(),
            meshes: Vec::new(),
            uniforms,
            uniform_alignment,
        }
    }

    /// The device, for the caller's own work (surfaces, read-backs).
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// Puts a decoded texture on the GPU.
    pub fn upload_texture(&mut self, texture: &Texture) -> TextureId {
        let gpu = upload_rgba(
            &self.device,
            &self.queue,
            texture.width,
            texture.height,
            &texture.rgba,
        );
        match self.textures.iter().position(Option::is_none) {
            Some(free) => {
                self.textures[free] = Some(gpu);
                TextureId(free)
            }
            None => {
                self.textures.push(Some(gpu));
                TextureId(self.textures.len() - 1)
            }
        }
    }

    /// Frees a texture (its meshes must be released too).
    pub fn release_texture(&mut self, id: TextureId) {
        if let Some(texture) = self.textures.get_mut(id.0).and_then(Option::take) {
            texture.destroy();
        }
    }

    /// The bind group that samples `texture`, or white.
    /// The bind group of `texture` (the white one without), and whether it is a texture.
    fn texture_bind_group(&self, texture: Option<TextureId>) -> (wgpu::BindGroup, bool) {
        let texture_view = texture
            .and_then(|id| self.textures.get(id.0))
            .and_then(Option::as_ref)
            .map(|t| t.create_view(&wgpu::TextureViewDescriptor::default()));
        let group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("base colour texture"),
            layout: &self.texture_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(
                        texture_view.as_ref().unwrap_or(&self.white),
                    ),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        });
        (group, texture_view.is_some())
    }

    /// Textures a mesh after the fact (its texture decoded later than its geometry loaded).
    pub fn set_mesh_texture(&mut self, mesh: MeshId, texture: Option<TextureId>) {
        let (bind_group, textured) = self.texture_bind_group(texture);
        if let Some(Some(gpu)) = self.meshes.get_mut(mesh.0) {
            gpu.texture_bind_group = bind_group;
            gpu.textured = textured;
        }
    }

    /// Puts a mesh on the GPU for [`AvatarDraw`]s, textured with `texture` if it has one.
    pub fn upload_mesh(&mut self, mesh: &SkinnedMesh, texture: Option<TextureId>) -> MeshId {
        let (texture_bind_group, textured) = self.texture_bind_group(texture);
        let vertices = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("avatar vertices"),
                contents: bytemuck::cast_slice(&mesh.vertices),
                usage: wgpu::BufferUsages::VERTEX,
            });
        let indices = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("avatar indices"),
                contents: bytemuck::cast_slice(&mesh.indices),
                usage: wgpu::BufferUsages::INDEX,
            });
        let gpu = GpuMesh {
            vertices,
            indices,
            index_count: mesh.indices.len() as u32,
            texture_bind_group,
            textured,
            alpha_cutoff: mesh.alpha_cutoff,
            double_sided: mesh.double_sided,
        };
        // Reuse a freed place, so a long show of model changes does not grow the list.
        if let Some(free) = self.meshes.iter().position(Option::is_none) {
            self.meshes[free] = Some(gpu);
            MeshId(free)
        } else {
            self.meshes.push(Some(gpu));
            MeshId(self.meshes.len() - 1)
        }
    }

    /// Uploads every mesh of a model or set, each with its texture where `textures` (by the
    /// file's texture index) has one yet.
    pub fn upload_meshes(
        &mut self,
        meshes: &[SkinnedMesh],
        textures: &[Option<TextureId>],
    ) -> Vec<MeshId> {
        meshes
            .iter()
            .map(|m| {
                let texture = m.texture.and_then(|t| textures.get(t).copied().flatten());
                self.upload_mesh(m, texture)
            })
            .collect()
    }

    /// Frees a mesh's GPU buffers (a model no longer used).
    pub fn release_mesh(&mut self, id: MeshId) {
        if let Some(mesh) = self.meshes.get_mut(id.0).and_then(Option::take) {
            mesh.vertices.destroy();
            mesh.indices.destroy();
        }
    }

    /// The buffers big enough for `sizes` (grown to the next power of two, so a show that
    /// adds meshes does not make new ones every frame).
    fn ensure_uniforms(&mut self, [palettes, materials]: [u64; 2]) {
        if self.uniforms.palettes.size() >= palettes && self.uniforms.materials.size() >= materials
        {
            return;
        }
        let grow = |needed: u64, now: u64| needed.max(now).next_power_of_two();
        let sizes = [
            grow(palettes, self.uniforms.palettes.size()),
            grow(materials, self.uniforms.materials.size()),
        ];
        self.uniforms = UniformBuffers::new(&self.device, &self.avatar_layout, sizes);
    }

    /// The target size, pixels.
    pub fn size(&self) -> (u32, u32) {
        self.size
    }

    /// Follows the target to a new size.
    pub fn resize(&mut self, width: u32, height: u32) {
        if (width, height) != self.size {
            self.size = (width, height);
            self.depth = create_depth(&self.device, width, height);
        }
    }

    /// A texture to draw into offscreen and read back with [`StageRenderer::read_pixels`]: the
    /// renderer's size, in [`OFFSCREEN_FORMAT`] (the renderer must have been made for it).
    pub fn offscreen_target(&self) -> wgpu::Texture {
        let (width, height) = self.size();
        self.device.create_texture(&target_descriptor(
            "offscreen",
            (width, height),
            OFFSCREEN_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        ))
    }

    /// The pixels of `target` (an RGBA8 texture of [`StageRenderer::size`], made with
    /// `COPY_SRC`) as tightly packed rows, top first: for offscreen renders (films, tests).
    /// Waits for the GPU.
    pub fn read_pixels(&self, target: &wgpu::Texture) -> Result<Vec<u8>, String> {
        let (width, height) = (target.width(), target.height());
        let row = width * 4;
        // Rows of a copy are padded to 256 bytes.
        let padded = row.div_ceil(256) * 256;
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded * height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        encoder.copy_texture_to_buffer(
            target.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(height),
                },
            },
            target.size(),
        );
        self.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        readback
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |result| {
                tx.send(result).ok();
            });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|err| format!("the GPU did not finish: {err}"))?;
        rx.recv()
            .map_err(|_| "the frame was never read back".to_owned())?
            .map_err(|err| format!("cannot read the frame back: {err}"))?;
        let data = readback
            .slice(..)
            .get_mapped_range()
            .map_err(|err| format!("cannot read the frame back: {err:?}"))?;
        let mut pixels = Vec::with_capacity((row * height) as usize);
        for y in 0..height as usize {
            let start = y * padded as usize;
            pixels.extend_from_slice(&data[start..start + row as usize]);
        }
        Ok(pixels)
    }

    /// Draws into targets whose rows run `rows` from now on (every texture is
    /// [`RowOrder::TopDown`], the default; a WebGL2 canvas's own framebuffer is bottom-up).
    pub fn set_row_order(&mut self, rows: RowOrder) {
        self.rows = rows;
    }

    /// Draws one frame into `target` (of [`StageRenderer::size`]) as `view` asks: the
    /// background, the floor grid, the set (`scenery`: meshes drawn like avatars', before the
    /// shadows fall on them), the shadows, the avatars and, if wanted, the skeleton view;
    /// submits the work.
    pub fn draw(
        &mut self,
        target: &wgpu::TextureView,
        view: &StageView,
        draw: &SceneDraw,
        scenery: &[AvatarDraw<'_>],
        avatars: &[AvatarDraw<'_>],
    ) {
        let (width, height) = (self.size.0 as f32, self.size.1 as f32);
        let bottom_up = self.rows == RowOrder::BottomUp;
        let globals = Globals::new(view, self.encode_srgb).with_rows(self.rows, height);
        // Every draw's palette and material in one write each.
        let packed = Packed::new(
            scenery.iter().chain(avatars).map(|avatar| {
                let mesh = self.meshes.get(avatar.mesh.0).and_then(Option::as_ref);
                let cutoff = mesh.map_or(0.0, |m| m.alpha_cutoff);
                let textured = mesh.is_some_and(|m| m.textured);
                let material = Material::new(
                    avatar.color,
                    avatar.visibility,
                    cutoff,
                    avatar.dissolve,
                    textured,
                );
                (avatar.palette, material)
            }),
            self.uniform_alignment,
        );
        self.ensure_uniforms(packed.sizes());
        if !packed.palettes.is_empty() {
            self.queue
                .write_buffer(&self.uniforms.palettes, 0, &packed.palettes);
        }
        if !packed.materials.is_empty() {
            self.queue
                .write_buffer(&self.uniforms.materials, 0, &packed.materials);
        }
        self.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let shadow_count = self.shadows.write(&self.queue, &view.shadows);
        let cubes = &draw.cubes[..draw.cubes.len().min(MAX_CUBES)];
        let lines = &draw.lines[..draw.lines.len().min(MAX_LINE_VERTICES)];
        if !cubes.is_empty() {
            self.queue
                .write_buffer(&self.cube_instances, 0, bytemuck::cast_slice(cubes));
        }
        if !lines.is_empty() {
            self.queue
                .write_buffer(&self.line_vertices, 0, bytemuck::cast_slice(lines));
        }
        // Turned upside down, every triangle winds the other way on screen, as mirrored.
        let mirrored = usize::from(view.mirror != bottom_up);
        let [x, y, w, h] = view.viewport;
        // Inside the target, at least a pixel (wgpu refuses anything else).
        let x = x.clamp(0.0, width - 1.0);
        let y = y.clamp(0.0, height - 1.0);
        let (w, h) = (w.clamp(1.0, width - x), h.clamp(1.0, height - y));
        // The viewport's y counts the target's rows, from its bottom on a bottom-up one.
        let target_y = if bottom_up { height - y - h } else { y };

        // A one-colour background over the whole target is a clear, not a pass over every pixel
        // (on a software rasterizer a full-screen pass is milliseconds).
        let whole_target = [x, y, w, h] == [0.0, 0.0, width, height];
        let background_clear = (whole_target && view.background[0] == view.background[1])
            .then(|| clear_color(view.background[0], self.encode_srgb));
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("stage"),
            });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("stage"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        // Black outside the picture (letterbox and safe area).
                        load: wgpu::LoadOp::Clear(background_clear.unwrap_or(wgpu::Color::BLACK)),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_viewport(x, target_y, w, h, 0.0, 1.0);
            pass.set_bind_group(0, &self.bind_group, &[]);
            // The set first, then the background where it left the far plane (see
            // `background`), then what blends over both.
            let (set_offsets, avatar_offsets) = packed.offsets.split_at(scenery.len());
            self.draw_meshes(&mut pass, scenery, set_offsets, mirrored);
            pass.set_bind_group(0, &self.bind_group, &[]);
            if background_clear.is_none() {
                self.background.draw(&mut pass);
            }
            if view.grid {
                pass.set_pipeline(&self.line_pipeline);
                pass.set_vertex_buffer(0, self.grid.slice(..));
                pass.draw(0..self.grid_vertex_count, 0..1);
            }
            self.shadows.draw(&mut pass, shadow_count);
            if !lines.is_empty() {
                pass.set_pipeline(&self.line_pipeline);
                pass.set_vertex_buffer(0, self.line_vertices.slice(..));
                pass.draw(0..lines.len() as u32, 0..1);
            }
            self.draw_meshes(&mut pass, avatars, avatar_offsets, mirrored);
            pass.set_bind_group(0, &self.bind_group, &[]);
            if !cubes.is_empty() {
                pass.set_pipeline(&self.cube_pipelines[mirrored]);
                pass.set_vertex_buffer(0, self.cube_vertices.slice(..));
                pass.set_vertex_buffer(1, self.cube_instances.slice(..));
                pass.draw(0..36, 0..cubes.len() as u32);
            }
        }
        self.queue.submit([encoder.finish()]);
    }

    /// Draws skinned meshes, each with its uniforms' offsets (written before the pass). The
    /// pipeline is set only when it changes (on WebGL2 each set is a round of GL state).
    fn draw_meshes(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        draws: &[AvatarDraw<'_>],
        offsets: &[[u32; 2]],
        mirrored: usize,
    ) {
        let mut current: Option<&wgpu::RenderPipeline> = None;
        for (avatar, offsets) in draws.iter().zip(offsets) {
            let Some(Some(mesh)) = self.meshes.get(avatar.mesh.0) else {
                continue;
            };
            // Discarding fragments (an alpha mask, a crossfade) costs the early depth test:
            // only the draws that need it get that shader.
            let cut_out =
                usize::from(mesh.alpha_cutoff > 0.0 || avatar.dissolve != Dissolve::Whole);
            let pipeline = if mesh.double_sided {
                &self.skinned_two_sided_pipelines[cut_out]
            } else {
                &self.skinned_pipelines[cut_out][mirrored]
            };
            if !current.is_some_and(|c| std::ptr::eq(c, pipeline)) {
                pass.set_pipeline(pipeline);
                current = Some(pipeline);
            }
            pass.set_bind_group(2, &mesh.texture_bind_group, &[]);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.set_bind_group(1, &self.uniforms.bind_group, offsets);
            pass.draw_indexed(0..mesh.index_count, 0, 0..1);
        }
    }
}

/// The clear value that shows linear `rgb` on a target (encoded here when the target is not
/// sRGB, as the shaders encode).
fn clear_color(rgb: [f32; 3], encode_srgb: bool) -> wgpu::Color {
    let channel = |c: f32| {
        let c = c.clamp(0.0, 1.0);
        f64::from(if encode_srgb {
            shared::look::srgb_from_linear(c)
        } else {
            c
        })
    };
    wgpu::Color {
        r: channel(rgb[0]),
        g: channel(rgb[1]),
        b: channel(rgb[2]),
        a: 1.0,
    }
}

/// A stage shader: `source` after the prelude every one of them is built with (`Globals`, the
/// sRGB encoder, the light; WGSL has no include).
pub(crate) fn stage_shader(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    let prelude = include_str!("../shaders/common.wgsl");
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(format!("{prelude}{source}").into()),
    })
}

/// A uniform buffer binding seen by both shader stages.
fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A uniform buffer binding seen by both shader stages, at an offset given with each draw, of
/// `size` bytes.
fn dynamic_uniform_entry(binding: u32, size: u64) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: true,
            min_binding_size: wgpu::BufferSize::new(size),
        },
        count: None,
    }
}

/// The skinned shader's fragment entries: whole opaque draws, and those that may discard
/// fragments (an alpha mask, a crossfade's dither).
const SKINNED_FRAGMENT_ENTRIES: [&str; 2] = ["fs_opaque", "fs_skinned"];

/// Where a pipeline's shaders are and what it draws.
struct PipelineSpec<'a> {
    label: &'a str,
    layout: &'a wgpu::PipelineLayout,
    module: &'a wgpu::ShaderModule,
    vertex_entry: &'a str,
    fragment_entry: &'a str,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    topology: wgpu::PrimitiveTopology,
    /// Cull back faces (triangles only).
    cull: bool,
    /// For a mirrored camera: front faces wind clockwise on screen.
    mirrored: bool,
}

/// One render pipeline: depth tested and written, back faces culled if asked.
fn create_pipeline(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    spec: &PipelineSpec<'_>,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(spec.layout),
        vertex: wgpu::VertexState {
            module: spec.module,
            entry_point: Some(spec.vertex_entry),
            compilation_options: Default::default(),
            buffers: spec.buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: spec.topology,
            front_face: if spec.mirrored {
                wgpu::FrontFace::Cw
            } else {
                wgpu::FrontFace::Ccw
            },
            cull_mode: spec.cull.then_some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: spec.module,
            entry_point: Some(spec.fragment_entry),
            compilation_options: Default::default(),
            targets: &[Some(format.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// An sRGB RGBA8 texture with these pixels and its mip chain (sampled as linear colour,
/// trilinearly).
fn upload_rgba(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    width: u32,
    height: u32,
    rgba: &[u8],
) -> wgpu::Texture {
    let (mip_level_count, chain) = mipmaps::mip_chain(width, height, rgba);
    device.create_texture_with_data(
        queue,
        &wgpu::TextureDescriptor {
            label: Some("base colour"),
            size: wgpu::Extent3d {
                width: width.max(1),
                height: height.max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8UnormSrgb,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        &chain,
    )
}

fn create_depth(device: &wgpu::Device, width: u32, height: u32) -> wgpu::TextureView {
    device
        .create_texture(&target_descriptor(
            "depth",
            (width, height),
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        ))
        .create_view(&wgpu::TextureViewDescriptor::default())
}

/// A render target's texture: 2D, `width` × `height`, one mip level, one sample.
pub fn target_descriptor(
    label: &'static str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::TextureDescriptor<'static> {
    wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    }
}
