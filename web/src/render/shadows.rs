//! Contact shadows: their pipeline (`shaders/shadow.wgsl`, blended, depth tested but not
//! written) and their per-instance data.

use super::pipelines::{OverGlobals, over_globals};
use super::view::ContactShadow;

/// The most shadows a frame draws (an avatar each).
pub const MAX_SHADOWS: usize = 12;

/// One shadow as the vertex shader reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ShadowInstance {
    /// Centre on the floor, stage metres.
    pub centre_m: [f32; 3],
    /// Metres.
    pub radius_m: f32,
    /// 0..1 at the centre.
    pub strength: f32,
}

impl From<&ContactShadow> for ShadowInstance {
    fn from(shadow: &ContactShadow) -> Self {
        Self {
            centre_m: shadow.centre_m.to_array(),
            radius_m: shadow.radius_m.max(0.0),
            strength: shadow.strength.clamp(0.0, 1.0),
        }
    }
}

/// The shadow draw's pipeline and instance buffer.
pub struct ShadowDraw {
    pipeline: wgpu::RenderPipeline,
    instances: wgpu::Buffer,
}

impl ShadowDraw {
    /// For targets of `format`, with the renderer's globals layout.
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        globals: &wgpu::BindGroupLayout,
    ) -> Self {
        let spec = OverGlobals {
            file: "shadow.wgsl",
            source: include_str!("../shaders/shadow.wgsl"),
            vertex_entry: "vs_shadow",
            fragment_entry: "fs_shadow",
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: size_of::<ShadowInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32, 2 => Float32],
            })],
            blend: Some(wgpu::BlendState::ALPHA_BLENDING),
        };
        let pipeline = over_globals(device, format, globals, &spec);
        let instances = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadows"),
            size: (MAX_SHADOWS * size_of::<ShadowInstance>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            pipeline,
            instances,
        }
    }

    /// Writes this frame's shadows; returns how many will be drawn.
    pub fn write(&self, queue: &wgpu::Queue, shadows: &[ContactShadow]) -> u32 {
        let instances: Vec<ShadowInstance> = shadows
            .iter()
            .take(MAX_SHADOWS)
            .filter(|s| s.radius_m > 0.0 && s.strength > 0.0 && s.centre_m.is_finite())
            .map(ShadowInstance::from)
            .collect();
        if !instances.is_empty() {
            queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&instances));
        }
        instances.len() as u32
    }

    /// Draws `count` shadows written by [`ShadowDraw::write`]; the globals are bound at 0.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, count: u32) {
        if count == 0 {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_vertex_buffer(0, self.instances.slice(..));
        pass.draw(0..6, 0..count);
    }
}
