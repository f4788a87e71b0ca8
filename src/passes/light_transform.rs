//! Light transform pass (compute): see shaders/light_transform.wgsl. Two
//! pipelines per variant — `scatter` (the frame's changed records into the
//! persistent world-space arrays) and `transform` (every place to view
//! space) — with a bind group each, so that each stays within the four
//! storage buffers a stage may bind on WebGPU's downlevel limits. The
//! variant is the arithmetic: f64 (`F64`, on devices with SHADER_F64) or f32 pairs.

use super::{
    bind_group, compute_pipeline, grid_1d, pipeline_layout, shader_module, storage_entry, storage_rw_entry,
    uniform_entry, PipelineCache,
};
use crate::error::Result;
use crate::light_set::record::TransformPrecision;

struct Pipelines {
    scatter: wgpu::ComputePipeline,
    transform: wgpu::ComputePipeline,
}

pub struct LightTransformPass {
    scatter_layout: wgpu::BindGroupLayout,
    transform_layout: wgpu::BindGroupLayout,
    scatter_pipeline_layout: wgpu::PipelineLayout,
    transform_pipeline_layout: wgpu::PipelineLayout,
    pipelines: PipelineCache<TransformPrecision, Pipelines>,
    scatter_group: Option<wgpu::BindGroup>,
    transform_group: Option<wgpu::BindGroup>,
}

/// What the pass reads and writes.
pub struct LightTransformResources<'a> {
    pub params: &'a wgpu::Buffer,
    pub world: &'a wgpu::Buffer,
    pub precise: &'a wgpu::Buffer,
    pub updates: &'a wgpu::Buffer,
    pub update_precise: &'a wgpu::Buffer,
    pub lights: &'a wgpu::Buffer,
    /// Bytes of `lights` to bind (at most the buffer).
    pub lights_bytes: u64,
    pub cull: &'a wgpu::Buffer,
}

impl LightTransformPass {
    pub fn new(device: &wgpu::Device) -> Self {
        let c = wgpu::ShaderStages::COMPUTE;
        let scatter_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("light scatter bind group layout"),
            entries: &[
                uniform_entry(0, c),
                storage_rw_entry(1, c),
                storage_rw_entry(2, c),
                storage_entry(5, c),
                storage_entry(6, c),
            ],
        });
        let transform_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("light transform bind group layout"),
            entries: &[
                uniform_entry(0, c),
                storage_rw_entry(1, c),
                storage_rw_entry(2, c),
                storage_rw_entry(3, c),
                storage_rw_entry(4, c),
            ],
        });
        LightTransformPass {
            scatter_pipeline_layout: pipeline_layout(device, "light scatter pipeline layout", &scatter_layout),
            transform_pipeline_layout: pipeline_layout(device, "light transform pipeline layout", &transform_layout),
            scatter_layout,
            transform_layout,
            pipelines: PipelineCache::default(),
            scatter_group: None,
            transform_group: None,
        }
    }

    /// Compiles the variant unless cached; returns how many pipelines it made.
    pub fn prepare(&mut self, device: &wgpu::Device, precision: TransformPrecision) -> Result<u64> {
        let (sl, tl) = (&self.scatter_pipeline_layout, &self.transform_pipeline_layout);
        let made = self.pipelines.prepare(device, "LightTransformPass::prepare", precision, || {
            let defines: &[&str] = if precision == TransformPrecision::F64 { &["F64"] } else { &[] };
            let module = shader_module(device, "light_transform.wgsl", defines)?;
            Ok(Pipelines {
                scatter: compute_pipeline(device, "light scatter", sl, &module, "scatter"),
                transform: compute_pipeline(device, "light transform", tl, &module, "transform"),
            })
        })?;
        Ok(2 * made as u64)
    }

    /// Remakes the bind groups; returns how many it made.
    pub fn bind(&mut self, device: &wgpu::Device, r: &LightTransformResources) -> u64 {
        self.scatter_group = Some(bind_group(
            device,
            "light scatter bind group",
            &self.scatter_layout,
            &[
                (0, r.params.as_entire_binding()),
                (1, r.world.as_entire_binding()),
                (2, r.precise.as_entire_binding()),
                (5, r.updates.as_entire_binding()),
                (6, r.update_precise.as_entire_binding()),
            ],
        ));
        self.transform_group = Some(bind_group(
            device,
            "light transform bind group",
            &self.transform_layout,
            &[
                (0, r.params.as_entire_binding()),
                (1, r.world.as_entire_binding()),
                (2, r.precise.as_entire_binding()),
                (3, super::window(r.lights, Some(r.lights_bytes))),
                (4, r.cull.as_entire_binding()),
            ],
        ));
        2
    }

    /// Scatters `updates` records, then transforms `count` places (either may be 0).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        precision: TransformPrecision,
        updates: u32,
        count: u32,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let p = self.pipelines.get(&precision);
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("light transform pass"), timestamp_writes });
        if updates > 0 {
            pass.set_pipeline(&p.scatter);
            pass.set_bind_group(0, self.scatter_group.as_ref().expect("LightTransformPass::bind ran"), &[]);
            let (x, y) = grid_1d(updates.div_ceil(64));
            pass.dispatch_workgroups(x, y, 1);
        }
        if count > 0 {
            pass.set_pipeline(&p.transform);
            pass.set_bind_group(0, self.transform_group.as_ref().expect("LightTransformPass::bind ran"), &[]);
            let (x, y) = grid_1d(count.div_ceil(64));
            pass.dispatch_workgroups(x, y, 1);
        }
    }
}
