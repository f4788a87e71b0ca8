//! G-buffer pass (raster): see shaders/gbuffer.wgsl for what each target holds.

use super::{shader_module, storage_entry, uniform_entry};
use crate::error::Result;
use crate::geometry::Geometry;
use crate::gpu::types::{GpuVertex, BACKGROUND};

pub const POSITION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
pub const NORMAL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The G-buffer textures of one size.
pub struct GBufferTargets {
    pub position: wgpu::Texture,
    pub position_view: wgpu::TextureView,
    pub normal: wgpu::Texture,
    pub normal_view: wgpu::TextureView,
    pub depth_view: wgpu::TextureView,
}

fn target(
    device: &wgpu::Device,
    label: &str,
    format: wgpu::TextureFormat,
    w: u32,
    h: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

impl GBufferTargets {
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        use wgpu::TextureUsages as U;
        let usage = U::RENDER_ATTACHMENT | U::TEXTURE_BINDING | U::COPY_SRC;
        let position = target(device, "gbuffer position", POSITION_FORMAT, width, height, usage);
        let normal = target(device, "gbuffer normal+material", NORMAL_FORMAT, width, height, usage);
        let depth = target(device, "gbuffer depth", DEPTH_FORMAT, width, height, U::RENDER_ATTACHMENT);
        GBufferTargets {
            position_view: position.create_view(&Default::default()),
            normal_view: normal.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            position,
            normal,
        }
    }
}

pub struct GBufferPass {
    pub bind_group_layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    bind_group: Option<wgpu::BindGroup>,
}

impl GBufferPass {
    pub fn new(device: &wgpu::Device) -> Result<Self> {
        let vis = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gbuffer bind group layout"),
            entries: &[uniform_entry(0, vis), storage_entry(1, wgpu::ShaderStages::VERTEX)],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("gbuffer pipeline layout"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let module = shader_module(device, "gbuffer.wgsl", &[])?;
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("gbuffer pipeline"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<GpuVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                // Two-sided: back faces are drawn and get flipped normals.
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                // Reversed Z: nearer is greater.
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(POSITION_FORMAT.into()), Some(NORMAL_FORMAT.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        Ok(GBufferPass { bind_group_layout, pipeline, bind_group: None })
    }

    /// Remakes the bind group; returns how many it made.
    pub fn bind(&mut self, device: &wgpu::Device, frame: &wgpu::Buffer, instances: &wgpu::Buffer) -> u64 {
        self.bind_group = Some(super::bind_group(
            device,
            "gbuffer bind group",
            &self.bind_group_layout,
            &[(0, frame.as_entire_binding()), (1, instances.as_entire_binding())],
        ));
        1
    }

    /// Clears the G-buffer and draws every instance.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &GBufferTargets,
        geometry: &Geometry,
        instance_meshes: &[usize],
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let mut pass = begin_gbuffer_pass(encoder, "gbuffer pass", targets, timestamp_writes);
        if instance_meshes.is_empty() {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, self.bind_group.as_ref().expect("GBufferPass::bind ran"), &[]);
        draw_instances(&mut pass, geometry, instance_meshes);
    }
}

/// A render pass into the G-buffer targets, cleared (the Gouraud pass writes the same targets).
pub(crate) fn begin_gbuffer_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    targets: &GBufferTargets,
    timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
) -> wgpu::RenderPass<'e> {
    let bg = BACKGROUND as f64;
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[
            Some(wgpu::RenderPassColorAttachment {
                view: &targets.position_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            }),
            Some(wgpu::RenderPassColorAttachment {
                view: &targets.normal_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r: 0.0, g: 0.0, b: 0.0, a: bg }),
                    store: wgpu::StoreOp::Store,
                },
            }),
        ],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &targets.depth_view,
            depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Discard }),
            stencil_ops: None,
        }),
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// Draws every instance's mesh (vertex and index buffers of `geometry`).
pub(crate) fn draw_instances(pass: &mut wgpu::RenderPass<'_>, geometry: &Geometry, instance_meshes: &[usize]) {
    pass.set_vertex_buffer(0, geometry.vertices.slice(..));
    pass.set_index_buffer(geometry.indices.slice(..), wgpu::IndexFormat::Uint32);
    for (i, &mesh) in instance_meshes.iter().enumerate() {
        let r = &geometry.ranges[mesh];
        if r.index_count == 0 {
            continue;
        }
        let i = i as u32;
        pass.draw_indexed(r.first_index..r.first_index + r.index_count, r.base_vertex, i..i + 1);
    }
}
