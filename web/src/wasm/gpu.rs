//! The stage's canvas: WebGPU or WebGL2, whichever the page chose of those the bundle has,
//! around the [`StageRenderer`] that does the drawing. Each backend has its own way into the
//! canvas (`webgpu_target`, `webgl_target`); everything else is the same.

use shared::avatar::mesh::SkinnedMesh;
use shared::avatar::texture::Texture;
use shared::projection::{Projection, TestPattern};

use crate::render::projection::ProjectionPass;
use crate::render::{AvatarDraw, MeshId, RowOrder, StageRenderer, StageView, TextureId};
use crate::scene::SceneDraw;

// Each backend's way into the canvas, built where the bundle has that backend: the stage
// bundle has both and the page chooses (www/stage.js), the compatibility bundle WebGL2 only.
#[cfg(feature = "stage-webgl")]
mod webgl_target;
#[cfg(feature = "stage-webgpu")]
mod webgpu_target;

/// The browser's drawing interface the stage draws with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// WebGPU (`navigator.gpu`).
    WebGpu,
    /// WebGL2, through wgpu's GL backend.
    WebGl2,
}

impl Backend {
    /// The backend the page asks for by name (`webgpu`, `webgl2`); the error says which this
    /// bundle has.
    pub fn parse(name: &str) -> Result<Self, String> {
        let backend = match name {
            "webgpu" => Self::WebGpu,
            "webgl2" => Self::WebGl2,
            _ => {
                return Err(format!(
                    "no stage backend called {name:?}: \"webgpu\" or \"webgl2\""
                ));
            }
        };
        if backend.in_bundle() {
            Ok(backend)
        } else {
            Err(format!(
                "this stage bundle was built without {}",
                backend.name()
            ))
        }
    }

    /// Its name, as the overlay, the dashboard and the tests say it.
    pub const fn name(self) -> &'static str {
        match self {
            Self::WebGpu => "WebGPU",
            Self::WebGl2 => "WebGL2",
        }
    }

    /// Whether this bundle was built with it.
    const fn in_bundle(self) -> bool {
        match self {
            Self::WebGpu => cfg!(feature = "stage-webgpu"),
            Self::WebGl2 => cfg!(feature = "stage-webgl"),
        }
    }

    /// wgpu's name for it.
    const fn wgpu_backends(self) -> wgpu::Backends {
        match self {
            Self::WebGpu => wgpu::Backends::BROWSER_WEBGPU,
            Self::WebGl2 => wgpu::Backends::GL,
        }
    }
}

/// The canvas as the chosen backend draws into it.
enum CanvasTarget {
    #[cfg(feature = "stage-webgpu")]
    WebGpu(webgpu_target::CanvasTarget),
    #[cfg(feature = "stage-webgl")]
    WebGl2(webgl_target::CanvasTarget),
}

/// One frame's target, of either backend.
enum Frame {
    #[cfg(feature = "stage-webgpu")]
    WebGpu(webgpu_target::Frame),
    #[cfg(feature = "stage-webgl")]
    WebGl2(webgl_target::Frame),
}

impl Frame {
    fn view(&self) -> &wgpu::TextureView {
        match self {
            #[cfg(feature = "stage-webgpu")]
            Self::WebGpu(frame) => frame.view(),
            #[cfg(feature = "stage-webgl")]
            Self::WebGl2(frame) => frame.view(),
        }
    }

    fn present(self, queue: &wgpu::Queue) {
        match self {
            #[cfg(feature = "stage-webgpu")]
            Self::WebGpu(frame) => frame.present(queue),
            #[cfg(feature = "stage-webgl")]
            Self::WebGl2(frame) => frame.present(queue),
        }
    }
}

impl CanvasTarget {
    /// What `backend` needs of the canvas before wgpu takes it.
    fn prepare(backend: Backend, canvas: &web_sys::HtmlCanvasElement) -> Result<(), String> {
        match backend {
            #[cfg(feature = "stage-webgpu")]
            Backend::WebGpu => webgpu_target::CanvasTarget::prepare(canvas),
            #[cfg(feature = "stage-webgl")]
            Backend::WebGl2 => webgl_target::CanvasTarget::prepare(canvas),
            #[cfg(not(all(feature = "stage-webgpu", feature = "stage-webgl")))]
            other => Err(format!(
                "this stage bundle was built without {}",
                other.name()
            )),
        }
    }

    fn new(
        backend: Backend,
        canvas: web_sys::HtmlCanvasElement,
        surface: wgpu::Surface<'static>,
        adapter: &wgpu::Adapter,
        device: &wgpu::Device,
        size: (u32, u32),
    ) -> Result<Self, String> {
        match backend {
            #[cfg(feature = "stage-webgpu")]
            Backend::WebGpu => {
                webgpu_target::CanvasTarget::new(canvas, surface, adapter, device, size)
                    .map(Self::WebGpu)
            }
            #[cfg(feature = "stage-webgl")]
            Backend::WebGl2 => {
                webgl_target::CanvasTarget::new(canvas, surface, adapter, device, size)
                    .map(Self::WebGl2)
            }
            #[cfg(not(all(feature = "stage-webgpu", feature = "stage-webgl")))]
            other => Err(format!(
                "this stage bundle was built without {}",
                other.name()
            )),
        }
    }

    fn format(&self) -> wgpu::TextureFormat {
        match self {
            #[cfg(feature = "stage-webgpu")]
            Self::WebGpu(target) => target.format(),
            #[cfg(feature = "stage-webgl")]
            Self::WebGl2(target) => target.format(),
        }
    }

    fn row_order(&self) -> RowOrder {
        match self {
            #[cfg(feature = "stage-webgpu")]
            Self::WebGpu(target) => target.row_order(),
            #[cfg(feature = "stage-webgl")]
            Self::WebGl2(target) => target.row_order(),
        }
    }

    fn size(&self) -> (u32, u32) {
        match self {
            #[cfg(feature = "stage-webgpu")]
            Self::WebGpu(target) => target.size(),
            #[cfg(feature = "stage-webgl")]
            Self::WebGl2(target) => target.size(),
        }
    }

    fn resize(&mut self, device: &wgpu::Device, size: (u32, u32)) {
        match self {
            #[cfg(feature = "stage-webgpu")]
            Self::WebGpu(target) => target.resize(device, size),
            #[cfg(feature = "stage-webgl")]
            Self::WebGl2(target) => target.resize(device, size),
        }
    }

    fn frame(&mut self, device: &wgpu::Device) -> Option<Frame> {
        match self {
            #[cfg(feature = "stage-webgpu")]
            Self::WebGpu(target) => target.frame(device).map(Frame::WebGpu),
            #[cfg(feature = "stage-webgl")]
            Self::WebGl2(target) => target.frame(device).map(Frame::WebGl2),
        }
    }
}

/// The canvas and the stage drawn into it.
pub struct Renderer {
    backend: Backend,
    target: CanvasTarget,
    stage: StageRenderer,
    /// Made the first time the output's projection maps anything (or shows a pattern).
    projection: Option<ProjectionPass>,
}

impl Renderer {
    /// Sets up the GPU for `canvas` with `backend`; the error says in words what the browser
    /// refused.
    pub async fn new(canvas: web_sys::HtmlCanvasElement, backend: Backend) -> Result<Self, String> {
        let width = canvas.width().max(1);
        let height = canvas.height().max(1);
        let backend_name = backend.name();
        CanvasTarget::prepare(backend, &canvas)?;
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: backend.wgpu_backends(),
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let surface = instance
            .create_surface(wgpu::SurfaceTarget::Canvas(canvas.clone()))
            .map_err(|err| format!("cannot draw into the canvas with {backend_name}: {err}"))?;
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                compatible_surface: Some(&surface),
                ..Default::default()
            })
            .await
            .map_err(|err| format!("no {backend_name} adapter: {err}"))?;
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
            .map_err(|err| format!("the {backend_name} device was refused: {err}"))?;
        let target =
            CanvasTarget::new(backend, canvas, surface, &adapter, &device, (width, height))?;
        let mut stage = StageRenderer::new(device, queue, target.format(), (width, height));
        stage.set_row_order(target.row_order());
        Ok(Self {
            backend,
            target,
            stage,
            projection: None,
        })
    }

    /// What it draws with.
    pub fn backend(&self) -> Backend {
        self.backend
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

    /// Draws one frame and presents it; returns whether anything was presented. An output
    /// whose `projection` maps nothing is drawn straight into the canvas; otherwise offscreen,
    /// then through the projection pass (`pattern`, with the output's name, instead of the
    /// stage while the projector is set up).
    pub fn render(
        &mut self,
        stage_view: &StageView,
        draw: &SceneDraw,
        scenery: &[AvatarDraw<'_>],
        avatars: &[AvatarDraw<'_>],
        projection: &Projection,
        pattern: Option<(TestPattern, &str)>,
    ) -> bool {
        let Some(frame) = self.target.frame(self.stage.device()) else {
            return false;
        };
        if projection.is_identity() && pattern.is_none() {
            self.stage.set_row_order(self.target.row_order());
            self.stage
                .draw(frame.view(), stage_view, draw, scenery, avatars);
        } else {
            let (device, queue) = (self.stage.device(), self.stage.queue());
            let format = self.target.format();
            let size = self.target.size();
            let pass = self
                .projection
                .get_or_insert_with(|| ProjectionPass::new(device, queue, format, format, size));
            pass.resize(device, size);
            pass.set(device, queue, projection, pattern);
            // A pattern stands in for the stage: the stage is not drawn under it.
            if pattern.is_none() {
                self.stage.set_row_order(RowOrder::TopDown);
                self.stage
                    .draw(pass.picture_view(), stage_view, draw, scenery, avatars);
            }
            pass.draw(
                self.stage.device(),
                self.stage.queue(),
                frame.view(),
                self.target.row_order(),
            );
        }
        frame.present(self.stage.queue());
        true
    }
}
