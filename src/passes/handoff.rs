//! Handoff passes (raster): the HDR image and the depth a host asked for,
//! written into its own views at the frame's rectangle; see shaders/handoff.wgsl.
//!
//! Raster passes, not copies: the host's HDR view is a float colour format
//! (Rgba16Float or Rgba32Float, not tilelight's Rgba32Uint bit pattern) and
//! its depth view takes depth only as a depth attachment, in the camera's own
//! convention rather than the G-buffer pass's internal reversed Z.

use super::{fullscreen_pipeline, shader_module, texture_entry, uniform_entry, PipelineCache};
use crate::error::Result;
use crate::shader::HandoffKey;

/// The HDR formats a host may ask for: f16 (≈ 3 significant digits, 65504 at
/// most) or the f32 values exactly.
pub const HDR_FORMATS: [wgpu::TextureFormat; 2] = [wgpu::TextureFormat::Rgba16Float, wgpu::TextureFormat::Rgba32Float];

/// The depth formats a host may ask for.
pub const DEPTH_FORMATS: [wgpu::TextureFormat; 3] =
    [wgpu::TextureFormat::Depth32Float, wgpu::TextureFormat::Depth24Plus, wgpu::TextureFormat::Depth16Unorm];

pub struct HandoffPass {
    pub bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pipelines: PipelineCache<HandoffKey, wgpu::RenderPipeline>,
    /// bind_groups[k] reads HDR image k (and the G-buffer's positions and materials).
    bind_groups: Vec<wgpu::BindGroup>,
}

impl HandoffPass {
    pub fn new(device: &wgpu::Device) -> Self {
        let f = wgpu::ShaderStages::FRAGMENT;
        let uint = wgpu::TextureSampleType::Uint;
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("handoff bind group layout"),
            entries: &[
                uniform_entry(0, f),
                texture_entry(1, f, uint),
                texture_entry(2, f, uint),
                texture_entry(3, f, uint),
            ],
        });
        let layout = super::pipeline_layout(device, "handoff pipeline layout", &bind_group_layout);
        HandoffPass { bind_group_layout, layout, pipelines: PipelineCache::default(), bind_groups: Vec::new() }
    }

    /// Compiles the pipeline for `key` unless cached; returns whether it compiled one.
    pub fn prepare(&mut self, device: &wgpu::Device, key: HandoffKey) -> Result<bool> {
        let layout = &self.layout;
        self.pipelines.prepare(device, "handoff pipeline", key, || {
            let module = shader_module(device, "handoff.wgsl", &key.defines())?;
            let label = format!("handoff pipeline {key:?}");
            let depth = key.is_depth();
            let colour = [Some(wgpu::ColorTargetState::from(key.format))];
            let depth_state = depth.then(|| wgpu::DepthStencilState {
                format: key.format,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: Default::default(),
                bias: Default::default(),
            });
            let (fs, targets) = if depth { ("fs_depth", &[][..]) } else { ("fs_hdr", &colour[..]) };
            Ok(fullscreen_pipeline(device, &label, layout, &module, fs, targets, depth_state))
        })
    }

    /// Remakes the bind groups (one per HDR image); returns how many it made.
    pub fn bind(
        &mut self,
        device: &wgpu::Device,
        frame: &wgpu::Buffer,
        hdr: [&wgpu::TextureView; 2],
        position: &wgpu::TextureView,
        normal: &wgpu::TextureView,
    ) -> u64 {
        self.bind_groups = hdr
            .iter()
            .map(|view| {
                super::bind_group(
                    device,
                    "handoff bind group",
                    &self.bind_group_layout,
                    &[
                        (0, frame.as_entire_binding()),
                        (1, wgpu::BindingResource::TextureView(view)),
                        (2, wgpu::BindingResource::TextureView(position)),
                        (3, wgpu::BindingResource::TextureView(normal)),
                    ],
                )
            })
            .collect();
        2
    }

    /// Records the pass into `view` at `rect` (x, y, width, height), reading HDR image `hdr`.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        key: HandoffKey,
        hdr: usize,
        view: &wgpu::TextureView,
        rect: [u32; 4],
    ) {
        let load = wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store };
        let colour = [Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
        })];
        let depth = key.is_depth();
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(if depth { "handoff depth pass" } else { "handoff hdr pass" }),
            color_attachments: if depth { &[] } else { &colour },
            depth_stencil_attachment: depth.then_some(wgpu::RenderPassDepthStencilAttachment {
                view,
                depth_ops: Some(load),
                stencil_ops: None,
            }),
            timestamp_writes: None,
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
