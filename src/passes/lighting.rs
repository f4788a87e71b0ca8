//! Lighting pass (compute, brute force): see shaders/lighting.wgsl.

use std::collections::HashMap;

use super::{shader_module, storage_entry, texture_entry, uniform_entry};
use crate::error::Result;
use crate::shader::LightingKey;

pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
pub const WORKGROUP: u32 = 8;

pub struct LightingPass {
    pub bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pipelines: HashMap<LightingKey, wgpu::ComputePipeline>,
}

impl LightingPass {
    pub fn new(device: &wgpu::Device) -> Self {
        let c = wgpu::ShaderStages::COMPUTE;
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lighting bind group layout"),
            entries: &[
                uniform_entry(0, c),
                storage_entry(1, c),
                storage_entry(2, c),
                storage_entry(3, c),
                texture_entry(4, c, wgpu::TextureSampleType::Uint),
                texture_entry(5, c, wgpu::TextureSampleType::Uint),
                wgpu::BindGroupLayoutEntry {
                    binding: 6,
                    visibility: c,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: HDR_FORMAT,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lighting pipeline layout"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        LightingPass { bind_group_layout, layout, pipelines: HashMap::new() }
    }

    /// Compiles the pipeline for `key` unless cached; returns whether it compiled one.
    pub fn prepare(&mut self, device: &wgpu::Device, key: LightingKey) -> Result<bool> {
        if self.pipelines.contains_key(&key) {
            return Ok(false);
        }
        let defines = key.defines();
        let module = shader_module(device, "lighting.wgsl", &defines)?;
        let label = format!("lighting pipeline {key:?}");
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(&label),
            layout: Some(&self.layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        self.pipelines.insert(key, pipeline);
        Ok(true)
    }

    /// Records the pass; `prepare(key)` must have run.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        key: LightingKey,
        bind_group: &wgpu::BindGroup,
        width: u32,
        height: u32,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("lighting pass"), timestamp_writes });
        pass.set_pipeline(&self.pipelines[&key]);
        pass.set_bind_group(0, bind_group, &[]);
        pass.dispatch_workgroups(width.div_ceil(WORKGROUP), height.div_ceil(WORKGROUP), 1);
    }
}
