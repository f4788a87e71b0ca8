//! Gouraud pass (raster): lights every vertex and interpolates the colour into
//! the G-buffer's targets, in place of the G-buffer pass (see shaders/gouraud.wgsl).

use std::collections::HashMap;

use super::gbuffer::{GBufferTargets, DEPTH_FORMAT, NORMAL_FORMAT, POSITION_FORMAT};
use super::{shader_module, storage_entry, uniform_entry};
use crate::error::Result;
use crate::geometry::Geometry;
use crate::gpu::types::GpuVertex;
use crate::shader::LightingKey;

/// What the pass reads.
pub struct GouraudResources<'a> {
    pub frame: &'a wgpu::Buffer,
    pub instances: &'a wgpu::Buffer,
    pub materials: &'a wgpu::Buffer,
    pub dir_lights: &'a wgpu::Buffer,
    pub local_lights: &'a wgpu::Buffer,
}

pub struct GouraudPass {
    pub bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pipelines: HashMap<LightingKey, wgpu::RenderPipeline>,
    bind_group: Option<wgpu::BindGroup>,
}

impl GouraudPass {
    pub fn new(device: &wgpu::Device) -> Self {
        let vis = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let vs = wgpu::ShaderStages::VERTEX;
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gouraud bind group layout"),
            // Four storage buffers in the vertex stage: WebGPU's downlevel limits allow four.
            entries: &[
                uniform_entry(0, vis),
                storage_entry(1, vs),
                storage_entry(2, vs),
                storage_entry(3, vs),
                storage_entry(4, vs),
            ],
        });
        let layout = super::pipeline_layout(device, "gouraud pipeline layout", &bind_group_layout);
        GouraudPass { bind_group_layout, layout, pipelines: HashMap::new(), bind_group: None }
    }

    /// Compiles the pipeline for `key` (its light kinds and model switches) unless cached.
    pub fn prepare(&mut self, device: &wgpu::Device, key: LightingKey) -> Result<bool> {
        let key = Self::cache_key(key);
        if self.pipelines.contains_key(&key) {
            return Ok(false);
        }
        let module = shader_module(device, "gouraud.wgsl", &key.defines())?;
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(&format!("gouraud pipeline {key:?}")),
            layout: Some(&self.layout),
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
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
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
        self.pipelines.insert(key, pipeline);
        Ok(true)
    }

    /// The key fields the Gouraud shader reads (others share a pipeline).
    fn cache_key(key: LightingKey) -> LightingKey {
        LightingKey { tiled: false, accumulate: false, tile_size: 0, f16: false, gouraud: true, ..key }
    }

    pub fn bind(&mut self, device: &wgpu::Device, r: &GouraudResources) -> u64 {
        self.bind_group = Some(super::bind_group(
            device,
            "gouraud bind group",
            &self.bind_group_layout,
            &[
                (0, r.frame.as_entire_binding()),
                (1, r.instances.as_entire_binding()),
                (2, r.materials.as_entire_binding()),
                (3, r.dir_lights.as_entire_binding()),
                (4, r.local_lights.as_entire_binding()),
            ],
        ));
        1
    }

    /// Clears the G-buffer targets and draws every instance, lit per vertex.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        key: LightingKey,
        targets: &GBufferTargets,
        geometry: &Geometry,
        draws: super::gbuffer::Draws<'_>,
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let mut pass = super::gbuffer::begin_gbuffer_pass(encoder, "gouraud pass", targets, false, timestamp_writes);
        if !draws.any(false) {
            return;
        }
        pass.set_pipeline(&self.pipelines[&Self::cache_key(key)]);
        pass.set_bind_group(0, self.bind_group.as_ref().expect("GouraudPass::bind ran"), &[]);
        super::gbuffer::draw_instances(&mut pass, geometry, draws);
    }
}
