//! The stage's canvas: a wgpu surface on WebGPU or WebGL2, whichever the bundle has, around the
//! [`StageRenderer`] that does the drawing.

use shared::avatar::mesh::SkinnedMesh;
use shared::avatar::texture::Texture;

use crate::render::{AvatarDraw, MeshId, StageRenderer, StageView, TextureId};
use crate::scene::SceneDraw;

// Module-level choice of backend: each bundle is built with one (see the crate's features).
#[cfg(feature = "stage-webgpu")]
const BACKENDS: wgpu::Backends = wgpu::Backends::BROWSER_WEBGPU;
#[cfg(feature = "stage-webgpu")]
pub const BACKEND_NAME: &str = "WebGPU";
#[cfg(all(feature = "stage-webgl", not(feature = "stage-webgpu")))]
const BACKENDS: wgpu::Backends = wgpu::Backends::GL;
#[cfg(all(feature = "stage-webgl", not(feature = "stage-webgpu")))]
pub const BACKEND_NAME: &str = "WebGL2";
#[cfg(feature = "stage-webgpu")]
const PREFER_SRGB_SURFACE: bool = true;
#[cfg(all(feature = "stage-webgl", not(feature = "stage-webgpu")))]
const PREFER_SRGB_SURFACE: bool = false;

/// The canvas's surface and the stage drawn into it.
pub struct Renderer {
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    stage: StageRenderer,
}

impl Renderer {
    /// Sets up the GPU for `canvas`; the error says in words what the browser refused.
    pub async fn new(canvas: web_sys::HtmlCanvasElement) -> Result<Self, String> {
        let width = canvas.width().max(1);
        let height = canvas.height().max(1);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: BACKENDS,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let surface = instance
            .create_surface(wgpu::SurfaceTarget::Canvas(canvas))
            .map_err(|err| format!("cannot draw into the canvas with {BACKEND_NAME}: {err}"))?;
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                compatible_surface: Some(&surface),
                ..Default::default()
            })
            .await
            .map_err(|err| format!("no {BACKEND_NAME} adapter: {err}"))?;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("stage"),
                required_features: wgpu::Features::empty(),
                // WebGL2's limits everywhere, raised to the screen size the adapter allows.
                required_limits: wgpu::Limits::downlevel_webgl2_defaults()
                    .using_resolution(adapter.limits()),
                ..Default::default()
            })
            .await
            .map_err(|err| format!("the {BACKEND_NAME} device was refused: {err}"))?;

        let mut config = surface
            .get_default_config(&adapter, width, height)
            .ok_or_else(|| format!("the canvas cannot be configured for {BACKEND_NAME}"))?;
        // WebGPU: prefer an sRGB target (the GPU encodes). WebGL2: a plain one, the shaders
        // encoding: wgpu presents an sRGB one with a full-screen shader pass of its own every
        // frame, a plain one with a blit (on a software rasterizer the pass was a large share
        // of a frame).
        let caps = surface.get_capabilities(&adapter);
        let wanted = |f: &wgpu::TextureFormat| f.is_srgb() == PREFER_SRGB_SURFACE;
        if let Some(format) = caps.formats.iter().copied().find(wanted) {
            config.format = format;
        }
        config.present_mode = wgpu::PresentMode::Fifo;
        surface.configure(&device, &config);
        let stage = StageRenderer::new(device, queue, config.format, (width, height));
        Ok(Self {
            surface,
            config,
            stage,
        })
    }

    /// The size the surface is configured for, pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// Follows the canvas to a new size.
    pub fn resize(&mut self, width: u32, height: u32) {
        let max = self.stage.device().limits().max_texture_dimension_2d;
        let width = width.clamp(1, max);
        let height = height.clamp(1, max);
        if (width, height) == self.size() {
            return;
        }
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(self.stage.device(), &self.config);
        self.stage.resize(width, height);
    }

    /// Puts a texture on the GPU.
    pub fn upload_texture(&mut self, texture: &Texture) -> TextureId {
        self.stage.upload_texture(texture)
    }

    /// Frees a texture.
    pub fn release_texture(&mut self, id: TextureId) {
        self.stage.release_texture(id);
    }

    /// Textures a mesh after the fact.
    pub fn set_mesh_texture(&mut self, mesh: MeshId, texture: Option<TextureId>) {
        self.stage.set_mesh_texture(mesh, texture);
    }

    /// Puts every mesh of a model or set on the GPU (see [`StageRenderer::upload_meshes`]).
    pub fn upload_meshes(
        &mut self,
        meshes: &[SkinnedMesh],
        textures: &[Option<TextureId>],
    ) -> Vec<MeshId> {
        self.stage.upload_meshes(meshes, textures)
    }

    /// Frees a mesh.
    pub fn release_mesh(&mut self, id: MeshId) {
        self.stage.release_mesh(id);
    }

    /// Draws one frame and presents it; returns whether anything was presented.
    pub fn render(
        &mut self,
        stage_view: &StageView,
        draw: &SceneDraw,
        scenery: &[AvatarDraw<'_>],
        avatars: &[AvatarDraw<'_>],
    ) -> bool {
        let surface_texture = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(texture)
            | wgpu::CurrentSurfaceTexture::Suboptimal(texture) => texture,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(self.stage.device(), &self.config);
                return false;
            }
            _ => return false,
        };
        let view = surface_texture
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        self.stage.draw(&view, stage_view, draw, scenery, avatars);
        self.stage.queue().present(surface_texture);
        true
    }
}
