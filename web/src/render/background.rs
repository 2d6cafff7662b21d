//! The background: a gradient over the whole picture at the far plane
//! (`shaders/background.wgsl`), drawn after the set and before anything blended: depth tested
//! (less or equal, not written), so only where the set left the far plane do its fragments
//! run (a set covers most of the picture; on a software rasterizer every covered pixel
//! costs).

use super::pipelines::{OverGlobals, over_globals};

/// The background's pipeline.
pub struct BackgroundDraw {
    pipeline: wgpu::RenderPipeline,
}

impl BackgroundDraw {
    /// For targets of `format`, with the renderer's globals layout.
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        globals: &wgpu::BindGroupLayout,
    ) -> Self {
        let spec = OverGlobals {
            file: "background.wgsl",
            source: include_str!("../shaders/background.wgsl"),
            vertex_entry: "vs_background",
            fragment_entry: "fs_background",
            buffers: &[],
            blend: None,
        };
        Self {
            pipeline: over_globals(device, format, globals, &spec),
        }
    }

    /// Draws it; the globals are bound at 0.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.draw(0..3, 0..1);
    }
}
