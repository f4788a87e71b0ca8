//! The bare pass (shaders/bare.wgsl): the G-buffer loaded and the HDR image
//! stored at every pixel, nothing computed. A reference for the lighting
//! pass's fixed cost (`Renderer::time_bare_pass`, the bench's `bare_pass_ms`);
//! never part of a frame.
//!
//! Timed by the wall clock around a submission of [`REPEATS`] passes, after one
//! untimed: on lavapipe a lone compute pass's timestamps are written late (the
//! begin query waits in the rasterizer's queue until the end query flushes it,
//! after the dispatch ran), and one measured 0.10 ms against the 15 ms the same
//! pass took in another row of the same run (sphere scene, 1280×720, 2026-12-18).

use super::{shader_module, storage_write_entry, texture_entry, uniform_entry};
use crate::error::Result;

/// Passes in the timed submission (their mean is the figure).
pub const REPEATS: u32 = 4;

pub struct BarePass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    size: wgpu::Buffer,
}

impl BarePass {
    pub fn new(device: &wgpu::Device) -> Result<Self> {
        let c = wgpu::ShaderStages::COMPUTE;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bare pass layout"),
            entries: &[
                texture_entry(0, c, wgpu::TextureSampleType::Uint),
                texture_entry(1, c, wgpu::TextureSampleType::Uint),
                storage_write_entry(2, c, super::lighting::HDR_FORMAT),
                uniform_entry(3, c),
            ],
        });
        let module = shader_module(device, "bare.wgsl", &[])?;
        let pipeline_layout = super::pipeline_layout(device, "bare pass pipeline layout", &layout);
        let pipeline = super::compute_pipeline(device, "bare pass pipeline", &pipeline_layout, &module, "main");
        let size = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bare pass size"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(BarePass { layout, pipeline, size })
    }

    /// Runs the pass over `width`×`height` pixels of the G-buffer into `hdr` and
    /// returns its time in ms (waits for the GPU: a measurement, not a frame).
    #[allow(clippy::too_many_arguments)]
    pub fn time(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        position: &wgpu::TextureView,
        normal: &wgpu::TextureView,
        hdr: &wgpu::TextureView,
        width: u32,
        height: u32,
    ) -> Result<f64> {
        queue.write_buffer(&self.size, 0, bytemuck::cast_slice(&[width, height, 0, 0]));
        let group = super::bind_group(
            device,
            "bare pass bind group",
            &self.layout,
            &[
                (0, wgpu::BindingResource::TextureView(position)),
                (1, wgpu::BindingResource::TextureView(normal)),
                (2, wgpu::BindingResource::TextureView(hdr)),
                (3, self.size.as_entire_binding()),
            ],
        );
        let submit = |passes: u32| -> Result<std::time::Duration> {
            let mut encoder =
                device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("bare pass") });
            for _ in 0..passes {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("bare pass"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &group, &[]);
                pass.dispatch_workgroups(width.div_ceil(8), height.div_ceil(8), 1);
            }
            let start = web_time::Instant::now();
            queue.submit([encoder.finish()]);
            crate::gpu::readback::wait_for_gpu(device)?;
            Ok(start.elapsed())
        };
        submit(1)?;
        Ok(submit(REPEATS)?.as_secs_f64() * 1e3 / REPEATS as f64)
    }
}
