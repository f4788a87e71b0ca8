//! GPU-written lights' validation pass (compute): see shaders/gpu_lights.wgsl.
//! One pipeline per arithmetic (the light transform's: f64 where the device
//! has SHADER_F64, f32 otherwise), one thread per record of the capacity.

use super::{
    bind_group, compute_pipeline, grid_1d, pipeline_layout, shader_module, storage_entry, storage_rw_entry,
    uniform_entry, PipelineCache,
};
use crate::error::Result;
use crate::light_set::record::TransformPrecision;

pub struct GpuLightsPass {
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: PipelineCache<TransformPrecision, wgpu::ComputePipeline>,
    group: Option<wgpu::BindGroup>,
}

/// What the pass reads and writes.
pub struct GpuLightsResources<'a> {
    pub params: &'a wgpu::Buffer,
    /// The host's records (count, then the capacity's records).
    pub host: &'a wgpu::Buffer,
    pub world: &'a wgpu::Buffer,
    pub precise: &'a wgpu::Buffer,
    pub report: &'a wgpu::Buffer,
}

impl GpuLightsPass {
    pub fn new(device: &wgpu::Device) -> Self {
        let c = wgpu::ShaderStages::COMPUTE;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("GPU-written lights bind group layout"),
            entries: &[
                uniform_entry(0, c),
                storage_entry(1, c),
                storage_rw_entry(2, c),
                storage_rw_entry(3, c),
                storage_rw_entry(4, c),
            ],
        });
        GpuLightsPass {
            pipeline_layout: pipeline_layout(device, "GPU-written lights pipeline layout", &layout),
            layout,
            pipelines: PipelineCache::default(),
            group: None,
        }
    }

    /// Compiles the variant unless cached; returns how many pipelines it made.
    pub fn prepare(&mut self, device: &wgpu::Device, precision: TransformPrecision) -> Result<u64> {
        let layout = &self.pipeline_layout;
        let made = self.pipelines.prepare(device, "GpuLightsPass::prepare", precision, || {
            let defines: &[&str] = if precision == TransformPrecision::F64 { &["F64"] } else { &[] };
            let module = shader_module(device, "gpu_lights.wgsl", defines)?;
            Ok(compute_pipeline(device, "GPU-written lights", layout, &module, "validate"))
        })?;
        Ok(made as u64)
    }

    /// Remakes the bind group; returns how many it made.
    pub fn bind(&mut self, device: &wgpu::Device, r: &GpuLightsResources) -> u64 {
        self.group = Some(bind_group(
            device,
            "GPU-written lights bind group",
            &self.layout,
            &[
                (0, r.params.as_entire_binding()),
                (1, r.host.as_entire_binding()),
                (2, r.world.as_entire_binding()),
                (3, r.precise.as_entire_binding()),
                (4, r.report.as_entire_binding()),
            ],
        ));
        1
    }

    /// Validates `capacity` records into their places.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        precision: TransformPrecision,
        capacity: u32,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("GPU-written lights pass"),
            timestamp_writes,
        });
        pass.set_pipeline(self.pipelines.get(&precision));
        pass.set_bind_group(0, self.group.as_ref().expect("GpuLightsPass::bind ran"), &[]);
        let (x, y) = grid_1d(capacity.div_ceil(64));
        pass.dispatch_workgroups(x, y, 1);
    }
}
