//! The GPU side of a frame: pipelines, buffers, the render pass.

use super::RenderError;
use super::camera::OrbitCamera;
use super::gpu::GpuContext;
use super::mesh::{LineVertex, SceneMesh, SurfaceVertex};
use super::offscreen::{self, COLOR_FORMAT, DEPTH_FORMAT, RenderTarget, SAMPLE_COUNT};
use glam::Vec3;

/// Uniform block shared by both shaders (layout of `Globals` in `shaders/*.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    clip_from_world: [[f32; 4]; 4],
    eye: [f32; 4],
    light_dir: [f32; 4],
    params: [f32; 4],
}

/// Half-width of each stripe, as a fraction of a turn around the tube.
pub const STRIPE_HALF_WIDTH: f32 = 0.065;

/// Background colour (linear RGB).
pub const BACKGROUND: wgpu::Color = wgpu::Color {
    r: 0.010,
    g: 0.012,
    b: 0.018,
    a: 1.0,
};

/// A vertex or index buffer that grows when the data outgrow it.
struct GrowBuffer {
    buffer: wgpu::Buffer,
    usage: wgpu::BufferUsages,
    label: &'static str,
}

impl GrowBuffer {
    fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages) -> Self {
        let usage = usage | wgpu::BufferUsages::COPY_DST;
        GrowBuffer {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 4096,
                usage,
                mapped_at_creation: false,
            }),
            usage,
            label,
        }
    }

    fn write(&mut self, gpu: &GpuContext, bytes: &[u8]) {
        let needed = (bytes.len() as u64).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
        if needed > self.buffer.size() {
            self.buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: needed.next_power_of_two(),
                usage: self.usage,
                mapped_at_creation: false,
            });
        }
        if !bytes.is_empty() {
            let mut padded;
            let data = if bytes.len() as u64 == needed {
                bytes
            } else {
                padded = bytes.to_vec();
                padded.resize(needed as usize, 0);
                &padded[..]
            };
            gpu.queue.write_buffer(&self.buffer, 0, data);
        }
    }
}

/// Draws scene meshes into offscreen targets. Owns its pipelines and buffers; one per
/// device.
pub struct Renderer {
    gpu: GpuContext,
    surface_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    surface_vertices: GrowBuffer,
    surface_indices: GrowBuffer,
    line_vertices: GrowBuffer,
    surface_index_count: u32,
    line_vertex_count: u32,
    target: Option<RenderTarget>,
    /// Stripes painted on the tube.
    pub stripes: bool,
}

impl Renderer {
    /// Creates the pipelines on `gpu` (compiles the shaders).
    pub fn new(gpu: GpuContext) -> Self {
        let device = &gpu.device;
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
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
            label: Some("scene"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let rod_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("rod.wgsl"),
            source: wgpu::ShaderSource::Wgsl(
                concat!(
                    include_str!("../shaders/globals.wgsl"),
                    include_str!("../shaders/rod.wgsl")
                )
                .into(),
            ),
        });
        let line_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("lines.wgsl"),
            source: wgpu::ShaderSource::Wgsl(
                concat!(
                    include_str!("../shaders/globals.wgsl"),
                    include_str!("../shaders/lines.wgsl")
                )
                .into(),
            ),
        });
        let surface_attrs = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Float32x3, 3 => Float32, 4 => Float32
        ];
        let line_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let make = |label,
                    shader: &wgpu::ShaderModule,
                    stride,
                    attrs: &[wgpu::VertexAttribute],
                    topology| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: stride,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: attrs,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: SAMPLE_COUNT,
                    mask: !0,
                    alpha_to_coverage_enabled: false,
                },
                fragment: Some(wgpu::FragmentState {
                    module: shader,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let surface_pipeline = make(
            "surfaces",
            &rod_shader,
            std::mem::size_of::<SurfaceVertex>() as u64,
            &surface_attrs,
            wgpu::PrimitiveTopology::TriangleList,
        );
        let line_pipeline = make(
            "lines",
            &line_shader,
            std::mem::size_of::<LineVertex>() as u64,
            &line_attrs,
            wgpu::PrimitiveTopology::LineList,
        );
        let surface_vertices =
            GrowBuffer::new(device, "surface vertices", wgpu::BufferUsages::VERTEX);
        let surface_indices = GrowBuffer::new(device, "surface indices", wgpu::BufferUsages::INDEX);
        let line_vertices = GrowBuffer::new(device, "line vertices", wgpu::BufferUsages::VERTEX);
        Renderer {
            gpu,
            surface_pipeline,
            line_pipeline,
            globals,
            bind_group,
            surface_vertices,
            surface_indices,
            line_vertices,
            surface_index_count: 0,
            line_vertex_count: 0,
            target: None,
            stripes: true,
        }
    }

    /// The device this renderer draws with.
    pub fn gpu(&self) -> &GpuContext {
        &self.gpu
    }

    /// Draws `mesh` seen by `camera` into the renderer's own target of `size` (recreated when
    /// the size changes) and returns that target. The work is submitted, not waited for.
    ///
    /// # Errors
    /// [`RenderError::InvalidSize`] for a size the device cannot hold.
    pub fn draw(
        &mut self,
        mesh: &SceneMesh,
        camera: &OrbitCamera,
        size: (u32, u32),
    ) -> Result<&RenderTarget, RenderError> {
        if self.target.as_ref().is_none_or(|t| t.size != size) {
            self.target = Some(RenderTarget::new(&self.gpu, size)?);
        }
        self.upload(mesh, camera, size);
        let Some(target) = self.target.as_ref() else {
            return Err(RenderError::Readback("render target missing".into()));
        };
        let mut encoder = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target.msaa_view,
                    depth_slice: None,
                    resolve_target: Some(&target.resolved_view),
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(BACKGROUND),
                        store: wgpu::StoreOp::Discard,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &target.depth_view,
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
            pass.set_bind_group(0, &self.bind_group, &[]);
            if self.line_vertex_count > 0 {
                pass.set_pipeline(&self.line_pipeline);
                pass.set_vertex_buffer(0, self.line_vertices.buffer.slice(..));
                pass.draw(0..self.line_vertex_count, 0..1);
            }
            if self.surface_index_count > 0 {
                pass.set_pipeline(&self.surface_pipeline);
                pass.set_vertex_buffer(0, self.surface_vertices.buffer.slice(..));
                pass.set_index_buffer(
                    self.surface_indices.buffer.slice(..),
                    wgpu::IndexFormat::Uint32,
                );
                pass.draw_indexed(0..self.surface_index_count, 0, 0..1);
            }
        }
        self.gpu.queue.submit([encoder.finish()]);
        Ok(target)
    }

    /// Draws like [`Renderer::draw`] and reads the frame back.
    ///
    /// # Errors
    /// As [`Renderer::draw`], and [`RenderError::Readback`].
    pub fn draw_to_image(
        &mut self,
        mesh: &SceneMesh,
        camera: &OrbitCamera,
        size: (u32, u32),
    ) -> Result<image::RgbaImage, RenderError> {
        self.draw(mesh, camera, size)?;
        let Some(target) = self.target.as_ref() else {
            return Err(RenderError::Readback("render target missing".into()));
        };
        offscreen::read_texture(&self.gpu, &target.resolved, size)
    }

    fn upload(&mut self, mesh: &SceneMesh, camera: &OrbitCamera, size: (u32, u32)) {
        let aspect = size.0 as f32 / size.1.max(1) as f32;
        let eye = camera.eye();
        // Key light from above, over the viewer's right shoulder.
        let forward = (camera.target - eye).normalize_or(Vec3::X);
        let right = forward.cross(Vec3::Z).normalize_or(Vec3::Y);
        let light = (-forward + 0.6 * right + 1.2 * Vec3::Z).normalize();
        let globals = Globals {
            clip_from_world: camera.clip_from_world(aspect).to_cols_array_2d(),
            eye: eye.extend(1.0).into(),
            light_dir: light.extend(0.0).into(),
            params: [
                STRIPE_HALF_WIDTH,
                if self.stripes { 1.0 } else { 0.0 },
                0.0,
                0.0,
            ],
        };
        self.gpu
            .queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let gpu = &self.gpu;
        self.surface_vertices
            .write(gpu, bytemuck::cast_slice(&mesh.surface_vertices));
        self.surface_indices
            .write(gpu, bytemuck::cast_slice(&mesh.surface_indices));
        self.line_vertices
            .write(gpu, bytemuck::cast_slice(&mesh.line_vertices));
        self.surface_index_count = mesh.surface_indices.len() as u32;
        self.line_vertex_count = mesh.line_vertices.len() as u32;
    }
}
