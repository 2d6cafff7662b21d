//! The skeleton view and the floor grid (`shaders/skeleton.wgsl`): lit cubes at the joints
//! (instanced), lines along the bones and the grid's lines; depth tested and written like the
//! scene. Uniforms only, so it runs on WebGL2.

use wgpu::util::DeviceExt as _;

use super::pipelines::{PipelineSpec, create_pipeline, stage_shader};
use crate::scene::{self, CubeInstance, LineVertex, SceneDraw};

/// Six bodies of 25 joints.
const MAX_CUBES: usize = 6 * 25;
/// Six bodies of 24 bones, two vertices each.
const MAX_LINE_VERTICES: usize = 6 * 24 * 2;

/// The skeleton view's pipelines and buffers.
pub struct SkeletonDraw {
    /// The plain and the mirrored pipeline (culled triangles wind the other way mirrored).
    cube_pipelines: [wgpu::RenderPipeline; 2],
    line_pipeline: wgpu::RenderPipeline,
    cube_vertices: wgpu::Buffer,
    cube_instances: wgpu::Buffer,
    line_vertices: wgpu::Buffer,
    grid: wgpu::Buffer,
    grid_vertex_count: u32,
}

/// What [`SkeletonDraw::write`] wrote for this frame.
#[derive(Clone, Copy, Debug)]
pub struct SkeletonCounts {
    cubes: u32,
    line_vertices: u32,
}

impl SkeletonDraw {
    /// For targets of `format`, with the renderer's globals layout.
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        globals: &wgpu::BindGroupLayout,
    ) -> Self {
        let shader = stage_shader(
            device,
            "skeleton.wgsl",
            include_str!("../shaders/skeleton.wgsl"),
        );
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skeleton"),
            bind_group_layouts: &[Some(globals)],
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
        let cubes = PipelineSpec {
            label: "cubes",
            layout: &layout,
            module: &shader,
            vertex_entry: "vs_cube",
            fragment_entry: "fs_main",
            buffers: &cube_layouts,
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull: true,
            mirrored: false,
        };
        let cube_pipelines = [false, true]
            .map(|mirrored| create_pipeline(device, format, &PipelineSpec { mirrored, ..cubes }));
        let line_pipeline = create_pipeline(
            device,
            format,
            &PipelineSpec {
                label: "lines",
                vertex_entry: "vs_line",
                buffers: &line_layouts,
                topology: wgpu::PrimitiveTopology::LineList,
                cull: false,
                ..cubes
            },
        );
        let grid_lines = scene::floor_grid();
        Self {
            cube_pipelines,
            line_pipeline,
            cube_vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("unit cube"),
                contents: bytemuck::cast_slice(&scene::unit_cube()),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            cube_instances: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("joint cubes"),
                size: (MAX_CUBES * size_of::<CubeInstance>()) as u64,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            line_vertices: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("bone lines"),
                size: (MAX_LINE_VERTICES * size_of::<LineVertex>()) as u64,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            grid: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("floor grid"),
                contents: bytemuck::cast_slice(&grid_lines),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            grid_vertex_count: grid_lines.len() as u32,
        }
    }

    /// Writes this frame's cubes and lines (as many as fit).
    pub fn write(&self, queue: &wgpu::Queue, draw: &SceneDraw) -> SkeletonCounts {
        let cubes = &draw.cubes[..draw.cubes.len().min(MAX_CUBES)];
        let lines = &draw.lines[..draw.lines.len().min(MAX_LINE_VERTICES)];
        if !cubes.is_empty() {
            queue.write_buffer(&self.cube_instances, 0, bytemuck::cast_slice(cubes));
        }
        if !lines.is_empty() {
            queue.write_buffer(&self.line_vertices, 0, bytemuck::cast_slice(lines));
        }
        SkeletonCounts {
            cubes: cubes.len() as u32,
            line_vertices: lines.len() as u32,
        }
    }

    /// Draws the floor grid; the globals are bound at 0.
    pub fn draw_grid(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.line_pipeline);
        pass.set_vertex_buffer(0, self.grid.slice(..));
        pass.draw(0..self.grid_vertex_count, 0..1);
    }

    /// Draws the bones' lines written for this frame.
    pub fn draw_lines(&self, pass: &mut wgpu::RenderPass<'_>, counts: SkeletonCounts) {
        if counts.line_vertices > 0 {
            pass.set_pipeline(&self.line_pipeline);
            pass.set_vertex_buffer(0, self.line_vertices.slice(..));
            pass.draw(0..counts.line_vertices, 0..1);
        }
    }

    /// Draws the joints' cubes written for this frame, mirrored (`1`) or not (`0`).
    pub fn draw_cubes(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        counts: SkeletonCounts,
        mirrored: usize,
    ) {
        if counts.cubes > 0 {
            pass.set_pipeline(&self.cube_pipelines[mirrored]);
            pass.set_vertex_buffer(0, self.cube_vertices.slice(..));
            pass.set_vertex_buffer(1, self.cube_instances.slice(..));
            pass.draw(0..36, 0..counts.cubes);
        }
    }
}
