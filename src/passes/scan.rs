//! Prefix-sum pass (compute): see shaders/scan.wgsl. A [`ScanJob`] is one
//! planned scan of n elements (its level offsets, parameters and bind group);
//! the binning pass keeps one for the coarse mask blocks' counts and one for the fine counts.

use super::{compute_pipeline, grid_1d, pipeline_layout, shader_module, storage_entry, storage_rw_entry};
use crate::error::Result;
use crate::gpu::types::GpuScanParams;

const BLOCK: u32 = 1024;

pub struct ScanPass {
    pub bind_group_layout: wgpu::BindGroupLayout,
    scan_input: wgpu::ComputePipeline,
    scan_sums: wgpu::ComputePipeline,
    add_output: wgpu::ComputePipeline,
    add_sums: wgpu::ComputePipeline,
}

#[derive(Clone, Copy, Debug)]
enum Step {
    ScanInput,
    ScanSums,
    AddOutput,
    AddSums,
}

/// What a scan reads: the first `n` u32 of `buffer`.
pub struct ScanInput<'a> {
    pub buffer: &'a wgpu::Buffer,
    pub n: u32,
}

/// One planned scan: `output[0..n]` = exclusive prefix sums of `input[0..n]`, `output[n]` = total.
pub struct ScanJob {
    pub n: u32,
    steps: Vec<(Step, GpuScanParams)>,
    stride: u32,
    params: wgpu::Buffer,
    sums: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

impl ScanPass {
    pub fn new(device: &wgpu::Device) -> Result<Self> {
        let c = wgpu::ShaderStages::COMPUTE;
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scan bind group layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: c,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<GpuScanParams>() as u64),
                    },
                    count: None,
                },
                storage_entry(1, c),
                storage_rw_entry(2, c),
                storage_rw_entry(3, c),
            ],
        });
        let layout = pipeline_layout(device, "scan pipeline layout", &bind_group_layout);
        let plain = shader_module(device, "scan.wgsl", &[])?;
        let sums = shader_module(device, "scan.wgsl", &["SUMS"])?;
        Ok(ScanPass {
            scan_input: compute_pipeline(device, "scan input", &layout, &plain, "scan"),
            scan_sums: compute_pipeline(device, "scan sums", &layout, &sums, "scan"),
            add_output: compute_pipeline(device, "scan add output", &layout, &plain, "add"),
            add_sums: compute_pipeline(device, "scan add sums", &layout, &sums, "add"),
            bind_group_layout,
        })
    }

    /// Plans a scan of `input` into `output`, which must hold n + 1 u32.
    pub fn job(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        label: &str,
        input: ScanInput,
        output: &wgpu::Buffer,
    ) -> ScanJob {
        let ScanInput { buffer: input, n } = input;
        // Level k scans n_k elements; its block sums go to region k of `sums` (n_{k+1} + 1 slots).
        let mut sizes = vec![n];
        while *sizes.last().unwrap() > BLOCK {
            let next = sizes.last().unwrap().div_ceil(BLOCK);
            sizes.push(next);
        }
        let mut region = Vec::new();
        let mut at = 0u32;
        for &s in &sizes {
            region.push(at);
            at += s.div_ceil(BLOCK) + 1;
        }
        let mut steps = Vec::new();
        for (k, &nk) in sizes.iter().enumerate() {
            let data = if k == 0 { 0 } else { region[k - 1] };
            let step = if k == 0 { Step::ScanInput } else { Step::ScanSums };
            steps.push((step, GpuScanParams { n: nk, in_offset: data, out_offset: data, sum_offset: region[k] }));
        }
        for k in (0..sizes.len() - 1).rev() {
            let data = if k == 0 { 0 } else { region[k - 1] };
            let step = if k == 0 { Step::AddOutput } else { Step::AddSums };
            steps.push((step, GpuScanParams { n: sizes[k], in_offset: data, out_offset: data, sum_offset: region[k] }));
        }
        let stride = device.limits().min_uniform_buffer_offset_alignment.max(16);
        let mut bytes = vec![0u8; (stride as usize) * steps.len()];
        for (i, (_, p)) in steps.iter().enumerate() {
            let o = i * stride as usize;
            bytes[o..o + 16].copy_from_slice(bytemuck::bytes_of(p));
        }
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(&format!("{label} params")),
            size: bytes.len() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        queue.write_buffer(&params, 0, &bytes);
        let sums = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(&format!("{label} block sums")),
            size: (at as u64 * 4).max(16),
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let bind_group = super::bind_group(
            device,
            &format!("{label} bind group"),
            &self.bind_group_layout,
            &[
                (
                    0,
                    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &params,
                        offset: 0,
                        size: wgpu::BufferSize::new(16),
                    }),
                ),
                (1, input.as_entire_binding()),
                (2, output.as_entire_binding()),
                (3, sums.as_entire_binding()),
            ],
        );
        ScanJob { n, steps, stride, params, sums, bind_group }
    }

    /// Records the job's dispatches into an open compute pass.
    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, job: &ScanJob) {
        for (i, (step, p)) in job.steps.iter().enumerate() {
            let pipeline = match step {
                Step::ScanInput => &self.scan_input,
                Step::ScanSums => &self.scan_sums,
                Step::AddOutput => &self.add_output,
                Step::AddSums => &self.add_sums,
            };
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &job.bind_group, &[i as u32 * job.stride]);
            // Scan steps run one invocation per block, 64 a workgroup; add steps a workgroup per block.
            let blocks = p.n.div_ceil(BLOCK);
            let groups = match step {
                Step::ScanInput | Step::ScanSums => blocks.div_ceil(64),
                Step::AddOutput | Step::AddSums => blocks,
            };
            let (x, y) = grid_1d(groups);
            pass.dispatch_workgroups(x, y, 1);
        }
    }
}

impl ScanJob {
    /// Bytes of GPU memory the job holds besides its input and output.
    pub fn scratch_bytes(&self) -> u64 {
        self.params.size() + self.sums.size()
    }
}
