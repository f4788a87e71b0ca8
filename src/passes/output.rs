//! Output pass (raster): exposure + tonemap into the host's view; see shaders/output.wgsl.
//! A raster pass because an sRGB view cannot be a storage texture.

use super::{fullscreen_pipeline, shader_module, texture_entry, uniform_entry, PipelineCache};
use crate::error::Result;
use crate::shader::OutputKey;

pub struct OutputPass {
    pub bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pipelines: PipelineCache<OutputKey, wgpu::RenderPipeline>,
    /// bind_groups[k] reads HDR image k.
    bind_groups: Vec<wgpu::BindGroup>,
}

impl OutputPass {
    pub fn new(device: &wgpu::Device) -> Self {
        let f = wgpu::ShaderStages::FRAGMENT;
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("output bind group layout"),
            entries: &[uniform_entry(0, f), texture_entry(1, f, wgpu::TextureSampleType::Uint)],
        });
        let layout = super::pipeline_layout(device, "output pipeline layout", &bind_group_layout);
        OutputPass { bind_group_layout, layout, pipelines: PipelineCache::default(), bind_groups: Vec::new() }
    }

    /// Compiles the pipeline for the target format unless cached; returns whether it compiled one.
    pub fn prepare(&mut self, device: &wgpu::Device, key: OutputKey) -> Result<bool> {
        let layout = &self.layout;
        self.pipelines.prepare(device, "output pipeline", key, || {
            let module = shader_module(device, "output.wgsl", &key.defines())?;
            let label = format!("output pipeline {:?}", key.format);
            let targets = [Some(key.format.into())];
            Ok(fullscreen_pipeline(device, &label, layout, &module, "fs_main", &targets, None))
        })
    }

    /// Remakes the bind groups (one per HDR image); returns how many it made.
    pub fn bind(&mut self, device: &wgpu::Device, frame: &wgpu::Buffer, hdr: [&wgpu::TextureView; 2]) -> u64 {
        self.bind_groups = hdr
            .iter()
            .map(|view| {
                super::bind_group(
                    device,
                    "output bind group",
                    &self.bind_group_layout,
                    &[(0, frame.as_entire_binding()), (1, wgpu::BindingResource::TextureView(view))],
                )
            })
            .collect();
        2
    }

    /// Records the pass reading HDR image `hdr` into `rect` (x, y, width,
    /// height) of `target`; `clear`: the rectangle is the whole target and
    /// every pixel is written, so it is cleared rather than loaded.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        key: OutputKey,
        hdr: usize,
        target: &wgpu::TextureView,
        rect: [u32; 4],
        clear: bool,
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let load = if clear { wgpu::LoadOp::Clear(wgpu::Color::BLACK) } else { wgpu::LoadOp::Load };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("output pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load, store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let [x, y, w, h] = rect;
        pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
        pass.set_scissor_rect(x, y, w, h);
        pass.set_pipeline(self.pipelines.get(&key));
        pass.set_bind_group(0, &self.bind_groups[hdr], &[]);
        pass.draw(0..3, 0..1);
    }
}
