//! The stage's drawing, on any wgpu device: the floor, the skinned avatars and the skeleton view,
//! into a colour target the caller gives (the canvas's surface in the browser, an offscreen
//! texture in tests). Only WebGL2's limits are assumed: uniforms, no storage buffers.

mod background;
mod draw_uniforms;
mod material;
mod mipmaps;
mod pipelines;
pub mod projection;
mod shadows;
mod skeleton;
mod skinned;
pub mod view;

use glam::Mat4;
use wgpu::util::DeviceExt as _;

use shared::avatar::mesh::SkinnedMesh;
use shared::avatar::scenery::SetScene;
use shared::avatar::texture::Texture;

use crate::scene::SceneDraw;
use background::BackgroundDraw;
use draw_uniforms::{MATERIAL_BINDING_BYTES, PALETTE_BINDING_BYTES, Packed};
pub use material::Dissolve;
use material::Material;
use pipelines::uniform_entry;
use shadows::ShadowDraw;
use skeleton::SkeletonDraw;
use skinned::SkinnedPipelines;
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
    background: BackgroundDraw,
    shadows: ShadowDraw,
    /// The skeleton view and the floor grid.
    skeleton: SkeletonDraw,
    /// Culled pipelines come in pairs: the plain one and the mirrored one (whose triangles
    /// wind the other way on screen).
    skinned: SkinnedPipelines,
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
        let skinned = SkinnedPipelines::new(&device, format, &layout);
        let uniforms =
            UniformBuffers::new(&device, &skinned.avatar_layout, Packed::default().sizes());
        let uniform_alignment = device.limits().min_uniform_buffer_offset_alignment;
        let white = upload_rgba(&device, &queue, 1, 1, &[255; 4])
            .create_view(&wgpu::TextureViewDescriptor::default());
        let background = BackgroundDraw::new(&device, format, &layout);
        let shadows = ShadowDraw::new(&device, format, &layout);
        let skeleton = SkeletonDraw::new(&device, format, &layout);

        Self {
            device,
            queue,
            size: (width, height),
            depth,
            encode_srgb,
            rows: RowOrder::TopDown,
            globals,
            bind_group,
            background,
            shadows,
            skeleton,
            skinned,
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
            layout: &self.skinned.texture_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(
                        texture_view.as_ref().unwrap_or(&self.white),
                    ),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.skinned.sampler),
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
        self.uniforms = UniformBuffers::new(&self.device, &self.skinned.avatar_layout, sizes);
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
        read_texture(&self.device, &self.queue, target)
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
        let skeleton = self.skeleton.write(&self.queue, draw);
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
                self.skeleton.draw_grid(&mut pass);
            }
            self.shadows.draw(&mut pass, shadow_count);
            self.skeleton.draw_lines(&mut pass, skeleton);
            self.draw_meshes(&mut pass, avatars, avatar_offsets, mirrored);
            pass.set_bind_group(0, &self.bind_group, &[]);
            self.skeleton.draw_cubes(&mut pass, skeleton, mirrored);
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
            let cut_out = mesh.alpha_cutoff > 0.0 || avatar.dissolve != Dissolve::Whole;
            let pipeline = self.skinned.for_mesh(cut_out, mesh.double_sided, mirrored);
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

/// The pixels of `target` (an RGBA8 texture made with `COPY_SRC`) as tightly packed rows, top
/// first. Waits for the GPU.
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    target: &wgpu::Texture,
) -> Result<Vec<u8>, String> {
    let (width, height) = (target.width(), target.height());
    let row = width * 4;
    // Rows of a copy are padded to 256 bytes.
    let padded = row.div_ceil(256) * 256;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded * height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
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
    queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    readback
        .slice(..)
        .map_async(wgpu::MapMode::Read, move |result| {
            tx.send(result).ok();
        });
    device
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
