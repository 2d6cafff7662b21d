//! The stage's canvas: WebGPU or WebGL2, whichever the bundle has, around the
//! [`StageRenderer`] that does the drawing. Each backend has its own way into the canvas
//! (`webgpu_target`, `webgl_target`); everything else is the same.

use shared::avatar::mesh::SkinnedMesh;
use shared::avatar::texture::Texture;

use crate::render::{AvatarDraw, MeshId, StageRenderer, StageView, TextureId};
use crate::scene::SceneDraw;

// Module-level choice of backend: each bundle is built with one (see the crate's features).
#[cfg(feature = "stage-webgpu")]
mod webgpu_target;
#[cfg(feature = "stage-webgpu")]
use webgpu_target::CanvasTarget;
#[cfg(feature = "stage-webgpu")]
const BACKENDS: wgpu::Backends = wgpu::Backends::BROWSER_WEBGPU;
#[cfg(feature = "stage-webgpu")]
pub const BACKEND_NAME: &str = "WebGPU";

#[cfg(all(feature = "stage-webgl", not(feature = "stage-webgpu")))]
mod webgl_target;
#[cfg(all(feature = "stage-webgl", not(feature = "stage-webgpu")))]
use webgl_target::CanvasTarget;
#[cfg(all(feature = "stage-webgl", not(feature = "stage-webgpu")))]
const BACKENDS: wgpu::Backends = wgpu::Backends::GL;
#[cfg(all(feature = "stage-webgl", not(feature = "stage-webgpu")))]
pub const BACKEND_NAME: &str = "WebGL2";

/// The canvas and the stage drawn into it.
pub struct Renderer {
    target: CanvasTarget,
    stage: StageRenderer,
}

impl Renderer {
    /// Sets up the GPU for `canvas`; the error says in words what the browser refused.
    pub async fn new(canvas: web_sys::HtmlCanvasElement) -> Result<Self, String> {
        let width = canvas.width().max(1);
        let height = canvas.height().max(1);
        CanvasTarget::prepare(&canvas)?;
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: BACKENDS,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let surface = instance
            .create_surface(wgpu::SurfaceTarget::Canvas(canvas.clone()))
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
        let target = CanvasTarget::new(canvas, surface, &adapter, &device, (width, height))?;
        let mut stage = StageRenderer::new(device, queue, target.format(), (width, height));
        stage.set_row_order(target.row_order());
        Ok(Self { target, stage })
    }

    /// The size the canvas is drawn at, pixels.
    pub fn size(&self) -> (u32, u32) {
        self.target.size()
    }

    /// Follows the canvas to a new size.
    pub fn resize(&mut self, width: u32, height: u32) {
        let max = self.stage.device().limits().max_texture_dimension_2d;
        let size = (width.clamp(1, max), height.clamp(1, max));
        if size == self.size() {
            return;
        }
        self.target.resize(self.stage.device(), size);
        self.stage.resize(size.0, size.1);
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
        let Some(frame) = self.target.frame(self.stage.device()) else {
            return false;
        };
        self.stage
            .draw(frame.view(), stage_view, draw, scenery, avatars);
        frame.present(self.stage.queue());
        true
    }
}
