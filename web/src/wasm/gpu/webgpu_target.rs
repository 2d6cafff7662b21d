//! Into a WebGPU canvas: its surface's current texture each frame, presented after the draw.

/// The canvas's configured surface.
pub struct CanvasTarget {
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
}

/// One frame's texture, to draw into and then present.
pub struct Frame {
    texture: wgpu::SurfaceTexture,
    view: wgpu::TextureView,
}

impl Frame {
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    pub fn present(self, queue: &wgpu::Queue) {
        queue.present(self.texture);
    }
}

impl CanvasTarget {
    /// Nothing to do before wgpu takes the canvas.
    pub fn prepare(_canvas: &web_sys::HtmlCanvasElement) -> Result<(), String> {
        Ok(())
    }

    /// Configures the surface, preferring an sRGB format (the GPU encodes).
    pub fn new(
        _canvas: web_sys::HtmlCanvasElement,
        surface: wgpu::Surface<'static>,
        adapter: &wgpu::Adapter,
        device: &wgpu::Device,
        (width, height): (u32, u32),
    ) -> Result<Self, String> {
        let mut config = surface
            .get_default_config(adapter, width, height)
            .ok_or_else(|| "the canvas cannot be configured for WebGPU".to_owned())?;
        let caps = surface.get_capabilities(adapter);
        if let Some(format) = caps.formats.iter().copied().find(|f| f.is_srgb()) {
            config.format = format;
        }
        config.present_mode = wgpu::PresentMode::Fifo;
        surface.configure(device, &config);
        Ok(Self { surface, config })
    }

    pub fn format(&self) -> wgpu::TextureFormat {
        self.config.format
    }

    pub fn row_order(&self) -> crate::render::RowOrder {
        crate::render::RowOrder::TopDown
    }

    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    pub fn resize(&mut self, device: &wgpu::Device, (width, height): (u32, u32)) {
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(device, &self.config);
    }

    /// The texture to draw this frame into; `None` (after reconfiguring) when the surface was
    /// lost or is out of date, or when there is none to have yet.
    pub fn frame(&mut self, device: &wgpu::Device) -> Option<Frame> {
        let texture = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(texture)
            | wgpu::CurrentSurfaceTexture::Suboptimal(texture) => texture,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(device, &self.config);
                return None;
            }
            _ => return None,
        };
        let view = texture
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        Some(Frame { texture, view })
    }
}
