//! The bare pass (shaders/bare.wgsl): the G-buffer loaded and the HDR image
//! stored at every pixel, nothing computed. A reference for the lighting
//! pass's fixed cost (`Renderer::time_bare_pass`, the bench's `bare_pass_ms`),
//! timed on its own with two timestamp queries; never part of a frame.

use super::{shader_module, texture_entry, uniform_entry};
use crate::error::{Error, Result};

pub struct BarePass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    size: wgpu::Buffer,
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
}

impl BarePass {
    /// None without TIMESTAMP_QUERY (nothing to time it with).
    pub fn new(device: &wgpu::Device) -> Result<Option<Self>> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return Ok(None);
        }
        let c = wgpu::ShaderStages::COMPUTE;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bare pass layout"),
            entries: &[
                texture_entry(0, c, wgpu::TextureSampleType::Uint),
                texture_entry(1, c, wgpu::TextureSampleType::Uint),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: c,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: super::lighting::HDR_FORMAT,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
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
        let queries = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("bare pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: 2,
        });
        let resolve = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bare pass timestamps"),
            size: 16,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Ok(Some(BarePass { layout, pipeline, size, queries, resolve }))
    }

    /// Runs the pass over `width`×`height` pixels of the G-buffer into `hdr` and
    /// returns its GPU time in ms (waits for the GPU: a measurement, not a frame).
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
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("bare pass") });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("bare pass"),
                timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                    query_set: &self.queries,
                    beginning_of_pass_write_index: Some(0),
                    end_of_pass_write_index: Some(1),
                }),
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(width.div_ceil(8), height.div_ceil(8), 1);
        }
        encoder.resolve_query_set(&self.queries, 0..2, &self.resolve, 0);
        queue.submit([encoder.finish()]);
        let bytes = crate::gpu::readback::read_buffer(device, queue, &self.resolve, 16)?;
        let ts: Vec<u64> = bytemuck::pod_collect_to_vec(&bytes);
        if ts[1] < ts[0] {
            return Err(Error::Readback("the bare pass's timestamps went backwards".into()));
        }
        Ok((ts[1] - ts[0]) as f64 * queue.get_timestamp_period() as f64 / 1e6)
    }
}
