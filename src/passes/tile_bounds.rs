//! Tile bounds pass (compute): see shaders/tile_bounds.wgsl. Its one
//! variant is the G-buffer layout it reads (`compact`: COMPACT).

use super::{
    compute_pipeline, grid_1d, pipeline_layout, shader_module, storage_rw_entry, texture_entry, uniform_entry,
    PipelineCache,
};
use crate::binning::TileGrid;
use crate::error::Result;

struct Pipelines {
    from_pixels: wgpu::ComputePipeline,
    merge: wgpu::ComputePipeline,
}

pub struct TileBoundsPass {
    pub bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pipelines: PipelineCache<bool, Pipelines>,
    bind_group: Option<wgpu::BindGroup>,
}

/// What the pass reads and writes.
pub struct TileBoundsResources<'a> {
    pub params: &'a wgpu::Buffer,
    pub position: &'a wgpu::TextureView,
    pub normal: &'a wgpu::TextureView,
    pub fine_bounds: &'a wgpu::Buffer,
    pub coarse_bounds: &'a wgpu::Buffer,
    pub auto_stats: &'a wgpu::Buffer,
}

impl TileBoundsPass {
    pub fn new(device: &wgpu::Device) -> Result<Self> {
        let c = wgpu::ShaderStages::COMPUTE;
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tile bounds bind group layout"),
            entries: &[
                uniform_entry(0, c),
                texture_entry(1, c, wgpu::TextureSampleType::Uint),
                storage_rw_entry(2, c),
                storage_rw_entry(3, c),
                texture_entry(4, c, wgpu::TextureSampleType::Uint),
                storage_rw_entry(5, c),
            ],
        });
        let layout = pipeline_layout(device, "tile bounds pipeline layout", &bind_group_layout);
        let mut pass =
            TileBoundsPass { bind_group_layout, layout, pipelines: PipelineCache::default(), bind_group: None };
        pass.prepare(device, false)?;
        Ok(pass)
    }

    /// Compiles the variant reading the compact (or full) G-buffer unless cached; returns how many it made.
    pub fn prepare(&mut self, device: &wgpu::Device, compact: bool) -> Result<u64> {
        let layout = &self.layout;
        let made = self.pipelines.prepare(device, "TileBoundsPass::prepare", compact, || {
            let module = shader_module(device, "tile_bounds.wgsl", if compact { &["COMPACT"] } else { &[] })?;
            Ok(Pipelines {
                from_pixels: compute_pipeline(device, "tile bounds from pixels", layout, &module, "from_pixels"),
                merge: compute_pipeline(device, "tile bounds merge", layout, &module, "merge"),
            })
        })?;
        Ok(2 * made as u64)
    }

    /// Remakes the bind group; returns how many it made.
    pub fn bind(&mut self, device: &wgpu::Device, r: &TileBoundsResources) -> u64 {
        self.bind_group = Some(super::bind_group(
            device,
            "tile bounds bind group",
            &self.bind_group_layout,
            &[
                (0, r.params.as_entire_binding()),
                (1, wgpu::BindingResource::TextureView(r.position)),
                (2, r.fine_bounds.as_entire_binding()),
                (3, r.coarse_bounds.as_entire_binding()),
                (4, wgpu::BindingResource::TextureView(r.normal)),
                (5, r.auto_stats.as_entire_binding()),
            ],
        ));
        1
    }

    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        grid: &TileGrid,
        compact: bool,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let p = self.pipelines.get(&compact);
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("tile bounds pass"), timestamp_writes });
        pass.set_bind_group(0, self.bind_group.as_ref().expect("TileBoundsPass::bind ran"), &[]);
        pass.set_pipeline(&p.from_pixels);
        // One thread per fine cell (a tile, or a cluster), 64 a workgroup.
        let (x, y) = grid_1d((grid.n_cells() as u32).div_ceil(64));
        pass.dispatch_workgroups(x, y, 1);
        pass.set_pipeline(&p.merge);
        let (x, y) = grid_1d(grid.n_coarse() as u32);
        pass.dispatch_workgroups(x, y, 1);
    }
}
