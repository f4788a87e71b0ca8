//! Light binning pass (compute): coarse masks → scan → coarse lists, then
//! fine counts → scan → fine lists, in one compute pass per batch of lights.
//! See shaders/bin_coarse.wgsl, shaders/bin_fine.wgsl and `crate::binning`.

use super::scan::{ScanInput, ScanJob, ScanPass};
use super::{
    compute_pipeline, grid_1d, pipeline_layout, shader_module, storage_entry, storage_rw_entry, storage_window_entry,
    uniform_entry, window,
};
use crate::binning::TileGrid;
use crate::error::Result;
use crate::gpu::tiles::TileBuffers;
use crate::shader::BinningKey;

/// The most lights a batch may have for fine binning's flat walk (`FLAT_WALK` in
/// shaders/shared/types.wgsl): one coarse list entry a loop iteration, inside llvmpipe's
/// 65,535 iterations an invocation; larger batches take the eight-fold walk, `count_long`.
pub const FLAT_WALK: u32 = 60_000;

struct Pipelines {
    mask: wgpu::ComputePipeline,
    block_sums: wgpu::ComputePipeline,
    coarse_fill: wgpu::ComputePipeline,
    fine_count: wgpu::ComputePipeline,
    fine_count_long: wgpu::ComputePipeline,
    fine_fill: wgpu::ComputePipeline,
    fine_fill_long: wgpu::ComputePipeline,
    overflow_dispatch: wgpu::ComputePipeline,
}

/// The bind groups of one set of [`TileBuffers`]; remade when a buffer is replaced.
struct Bindings {
    mask: wgpu::BindGroup,
    block_sums: wgpu::BindGroup,
    coarse_fill: wgpu::BindGroup,
    fine_count: wgpu::BindGroup,
    fine_fill: wgpu::BindGroup,
    overflow_dispatch: wgpu::BindGroup,
    coarse_scan: ScanJob,
    fine_scan: ScanJob,
}

pub struct BinningPass {
    mask_bgl: wgpu::BindGroupLayout,
    block_sums_bgl: wgpu::BindGroupLayout,
    coarse_fill_bgl: wgpu::BindGroupLayout,
    fine_count_bgl: wgpu::BindGroupLayout,
    fine_fill_bgl: wgpu::BindGroupLayout,
    overflow_bgl: wgpu::BindGroupLayout,
    layouts: [wgpu::PipelineLayout; 6],
    pipelines: super::PipelineCache<BinningKey, Pipelines>,
    scan: ScanPass,
    bindings: Option<Bindings>,
}

fn bgl(device: &wgpu::Device, label: &str, entries: &[wgpu::BindGroupLayoutEntry]) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries })
}

impl BinningPass {
    pub fn new(device: &wgpu::Device) -> Result<Self> {
        let c = wgpu::ShaderStages::COMPUTE;
        let mask_bgl = bgl(
            device,
            "coarse mask bind group layout",
            &[uniform_entry(0, c), storage_window_entry(1, c), storage_entry(2, c), storage_rw_entry(3, c)],
        );
        let block_sums_bgl = bgl(
            device,
            "coarse block sums bind group layout",
            &[uniform_entry(0, c), storage_entry(4, c), storage_rw_entry(7, c)],
        );
        let coarse_fill_bgl = bgl(
            device,
            "coarse fill bind group layout",
            &[uniform_entry(0, c), storage_entry(4, c), storage_entry(5, c), storage_rw_entry(6, c)],
        );
        let fine_count_bgl = bgl(
            device,
            "fine count bind group layout",
            &[
                uniform_entry(0, c),
                storage_window_entry(1, c),
                storage_entry(2, c),
                storage_entry(3, c),
                storage_rw_entry(4, c),
            ],
        );
        let fine_fill_bgl = bgl(
            device,
            "fine fill bind group layout",
            &[
                uniform_entry(0, c),
                storage_window_entry(1, c),
                storage_entry(2, c),
                storage_entry(3, c),
                storage_rw_entry(5, c),
            ],
        );
        let overflow_bgl = bgl(
            device,
            "overflow dispatch bind group layout",
            &[uniform_entry(0, c), storage_rw_entry(4, c), storage_rw_entry(5, c), storage_rw_entry(7, c)],
        );
        let layouts = [
            pipeline_layout(device, "coarse mask pipeline layout", &mask_bgl),
            pipeline_layout(device, "coarse fill pipeline layout", &coarse_fill_bgl),
            pipeline_layout(device, "fine count pipeline layout", &fine_count_bgl),
            pipeline_layout(device, "fine fill pipeline layout", &fine_fill_bgl),
            pipeline_layout(device, "overflow dispatch pipeline layout", &overflow_bgl),
            pipeline_layout(device, "coarse block sums pipeline layout", &block_sums_bgl),
        ];
        Ok(BinningPass {
            mask_bgl,
            block_sums_bgl,
            coarse_fill_bgl,
            fine_count_bgl,
            fine_fill_bgl,
            overflow_bgl,
            layouts,
            pipelines: super::PipelineCache::default(),
            scan: ScanPass::new(device)?,
            bindings: None,
        })
    }

    /// Compiles the pipelines for `key` unless cached; returns how many it compiled.
    pub fn prepare(&mut self, device: &wgpu::Device, key: BinningKey) -> Result<u64> {
        let l = &self.layouts;
        let made = self.pipelines.prepare(device, "binning pipelines", key, || {
            let coarse = shader_module(device, "bin_coarse.wgsl", &key.defines())?;
            let fine = shader_module(device, "bin_fine.wgsl", &key.defines())?;
            Ok(Pipelines {
                mask: compute_pipeline(device, &format!("coarse mask {key:?}"), &l[0], &coarse, "mask"),
                block_sums: compute_pipeline(
                    device,
                    &format!("coarse block sums {key:?}"),
                    &l[5],
                    &coarse,
                    "block_sums",
                ),
                coarse_fill: compute_pipeline(device, &format!("coarse fill {key:?}"), &l[1], &coarse, "fill"),
                fine_count: compute_pipeline(device, &format!("fine count {key:?}"), &l[2], &fine, "count"),
                fine_count_long: compute_pipeline(
                    device,
                    &format!("fine count, long lists {key:?}"),
                    &l[2],
                    &fine,
                    "count_long",
                ),
                fine_fill: compute_pipeline(device, &format!("fine fill {key:?}"), &l[3], &fine, "fill"),
                fine_fill_long: compute_pipeline(
                    device,
                    &format!("fine fill, long lists {key:?}"),
                    &l[3],
                    &fine,
                    "fill_long",
                ),
                overflow_dispatch: compute_pipeline(
                    device,
                    &format!("overflow dispatch {key:?}"),
                    &l[4],
                    &fine,
                    "overflow_dispatch",
                ),
            })
        })?;
        Ok(if made { 8 } else { 0 })
    }

    /// Remakes the bind groups and scan plans for `buffers`; returns how many bind groups it made.
    pub fn bind(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, b: &TileBuffers) -> u64 {
        fn e(buf: &wgpu::Buffer) -> wgpu::BindingResource<'_> {
            buf.as_entire_binding()
        }
        let bg = |label: &str, layout: &wgpu::BindGroupLayout, res: &[(u32, wgpu::BindingResource<'_>)]| {
            super::bind_group(device, label, layout, res)
        };
        let params = e(&b.params);
        let mask = bg(
            "coarse mask bind group",
            &self.mask_bgl,
            &[
                (0, params.clone()),
                (1, window(&b.cull.buffer, b.cull_window)),
                (2, e(&b.coarse_bounds.buffer)),
                (3, e(&b.masks.buffer)),
            ],
        );
        let block_sums = bg(
            "coarse block sums bind group",
            &self.block_sums_bgl,
            &[(0, params.clone()), (4, e(&b.masks.buffer)), (7, e(&b.block_counts.buffer))],
        );
        let coarse_fill = bg(
            "coarse fill bind group",
            &self.coarse_fill_bgl,
            &[
                (0, params.clone()),
                (4, e(&b.masks.buffer)),
                (5, e(&b.block_offsets.buffer)),
                (6, e(&b.coarse_lists.buffer)),
            ],
        );
        let shared = [
            (0, params.clone()),
            (1, window(&b.cull.buffer, b.cull_window)),
            (2, e(&b.coarse_lists.buffer)),
            (3, e(&b.fine_bounds.buffer)),
        ];
        let mut count_res = shared.to_vec();
        count_res.push((4, e(&b.fine_counts.buffer)));
        let mut fill_res = shared.to_vec();
        fill_res.push((5, e(&b.fine_lists.buffer)));
        let fine_count = bg("fine count bind group", &self.fine_count_bgl, &count_res);
        let fine_fill = bg("fine fill bind group", &self.fine_fill_bgl, &fill_res);
        let overflow_dispatch = bg(
            "overflow dispatch bind group",
            &self.overflow_bgl,
            &[
                (0, params.clone()),
                (4, e(&b.fine_counts.buffer)),
                (5, e(&b.fine_lists.buffer)),
                (7, e(&b.overflow_args)),
            ],
        );
        let blocks = ScanInput { buffer: &b.block_counts.buffer, n: b.coarse_blocks() as u32 };
        let coarse_scan = self.scan.job(device, queue, "coarse scan", blocks, &b.block_offsets.buffer);
        let counts = ScanInput { buffer: &b.fine_counts.buffer, n: b.grid.n_cells() as u32 };
        let fine_scan = self.scan.job(device, queue, "fine scan", counts, &b.fine_lists.buffer);
        self.bindings = Some(Bindings {
            mask,
            block_sums,
            coarse_fill,
            fine_count,
            fine_fill,
            overflow_dispatch,
            coarse_scan,
            fine_scan,
        });
        8
    }

    /// Bytes of scan scratch memory in use.
    pub fn scratch_bytes(&self) -> u64 {
        self.bindings.as_ref().map_or(0, |b| b.coarse_scan.scratch_bytes() + b.fine_scan.scratch_bytes())
    }

    /// Records one batch: clears the masks, then in one compute pass the coarse masks,
    /// block sums, scan and fill, the fine count, scan and fill (the flat walk's, or for a
    /// batch of more than [`FLAT_WALK`] lights the eight-fold one's), and the overflow
    /// dispatch size.
    /// `cull_offset`: where the batch's window of culling records starts (bytes).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        key: BinningKey,
        buffers: &TileBuffers,
        light_count: u32,
        cull_offset: u32,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let p = self.pipelines.get(&key);
        let b = self.bindings.as_ref().expect("BinningPass::bind ran");
        let grid: &TileGrid = &buffers.grid;
        encoder.clear_buffer(&buffers.masks.buffer, 0, Some(buffers.mask_words().max(1) * 4));
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("binning pass"), timestamp_writes });
        let dispatch = |pass: &mut wgpu::ComputePass<'_>, pipeline, group, offsets: &[u32], n: u32| {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, offsets);
            let (x, y) = grid_1d(n);
            pass.dispatch_workgroups(x, y, 1);
        };
        let cull = [cull_offset];
        dispatch(&mut pass, &p.mask, &b.mask, &cull, light_count.div_ceil(64));
        // One invocation per block of COARSE_BLOCK mask words, 64 a workgroup.
        let block_groups = (buffers.coarse_blocks() as u32).div_ceil(64);
        dispatch(&mut pass, &p.block_sums, &b.block_sums, &[], block_groups);
        self.scan.record(&mut pass, &b.coarse_scan);
        dispatch(&mut pass, &p.coarse_fill, &b.coarse_fill, &[], block_groups);
        // One invocation per fine tile, 64 a workgroup.
        let fine_groups = (grid.n_cells() as u32).div_ceil(64);
        // A coarse list holds at most the batch's lights: up to FLAT_WALK of them the flat
        // walk takes every list; a larger batch takes the eight-fold walk for every cell.
        let (count, fill) = if light_count > FLAT_WALK {
            (&p.fine_count_long, &p.fine_fill_long)
        } else {
            (&p.fine_count, &p.fine_fill)
        };
        dispatch(&mut pass, count, &b.fine_count, &cull, fine_groups);
        self.scan.record(&mut pass, &b.fine_scan);
        dispatch(&mut pass, fill, &b.fine_fill, &cull, fine_groups);
        dispatch(&mut pass, &p.overflow_dispatch, &b.overflow_dispatch, &[], 1);
    }
}
