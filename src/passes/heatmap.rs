//! Heatmap overlay: the lights-per-tile (or per-cluster) heatmap drawn on the GPU over the
//! host's view from the lists where the binning left them, no readback
//! (shaders/heatmap_longest.wgsl, then shaders/heatmap.wgsl). For a live host (the
//! viewer's M key); src/heatmap.rs is its CPU twin on read-back lists, and
//! tests/culling.rs checks the two agree. Its variants: the view's format
//! (sRGB or not) and the G-buffer layout.

use super::{
    bind_group, compute_pipeline, grid_1d, pipeline_layout, shader_module, storage_entry, storage_rw_entry,
    texture_entry, uniform_entry, PipelineCache,
};
use crate::error::Result;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Key {
    format: wgpu::TextureFormat,
    compact: bool,
}

pub struct HeatmapPass {
    longest_layout: wgpu::BindGroupLayout,
    longest_pipeline: wgpu::ComputePipeline,
    draw_layout: wgpu::BindGroupLayout,
    draw_pipeline_layout: wgpu::PipelineLayout,
    pipelines: PipelineCache<Key, wgpu::RenderPipeline>,
    longest: wgpu::Buffer,
    params: wgpu::Buffer,
    groups: Option<Groups>,
}

/// The bind groups of the resources they were made for: made again only when the
/// renderer replaced one (a list buffer grew, the targets were resized).
struct Groups {
    bin_params: wgpu::Buffer,
    lists: wgpu::Buffer,
    position: wgpu::TextureView,
    longest: wgpu::BindGroup,
    draw: wgpu::BindGroup,
}

/// What one overlay reads and where it draws.
pub struct HeatmapDraw<'a> {
    pub bin_params: &'a wgpu::Buffer,
    pub lists: &'a wgpu::Buffer,
    pub position: &'a wgpu::TextureView,
    pub compact: bool,
    pub cells: u32,
    pub view: &'a wgpu::TextureView,
    pub format: wgpu::TextureFormat,
    /// x, y, width, height of the frame in the view.
    pub rect: [u32; 4],
}

impl HeatmapPass {
    pub fn new(device: &wgpu::Device) -> Result<Self> {
        let c = wgpu::ShaderStages::COMPUTE;
        let f = wgpu::ShaderStages::FRAGMENT;
        let longest_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("heatmap longest list layout"),
            entries: &[uniform_entry(0, c), storage_entry(1, c), storage_rw_entry(2, c)],
        });
        let module = shader_module(device, "heatmap_longest.wgsl", &[])?;
        let layout = pipeline_layout(device, "heatmap longest list pipeline layout", &longest_layout);
        let longest_pipeline = compute_pipeline(device, "heatmap longest list", &layout, &module, "longest_list");
        let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("heatmap overlay layout"),
            entries: &[
                uniform_entry(0, f),
                storage_entry(1, f),
                storage_entry(2, f),
                texture_entry(3, f, wgpu::TextureSampleType::Uint),
                uniform_entry(4, f),
            ],
        });
        let draw_pipeline_layout = pipeline_layout(device, "heatmap overlay pipeline layout", &draw_layout);
        let longest = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("heatmap longest list"),
            size: 4,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("heatmap overlay params"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(HeatmapPass {
            longest_layout,
            longest_pipeline,
            draw_layout,
            draw_pipeline_layout,
            pipelines: PipelineCache::default(),
            longest,
            params,
            groups: None,
        })
    }

    /// Records the overlay (the frame's commands must come first in the same or an earlier
    /// submission); compiles its variant on first use.
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        d: &HeatmapDraw,
    ) -> Result<()> {
        let key = Key { format: d.format, compact: d.compact };
        let layout = &self.draw_pipeline_layout;
        self.pipelines.prepare(device, "HeatmapPass::record", key, || {
            let mut defines = Vec::new();
            if d.compact {
                defines.push("COMPACT");
            }
            if d.format.is_srgb() {
                defines.push("SRGB");
            }
            let module = shader_module(device, "heatmap.wgsl", &defines)?;
            let blend = wgpu::ColorTargetState {
                format: d.format,
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                write_mask: wgpu::ColorWrites::ALL,
            };
            Ok(super::fullscreen_pipeline(device, "heatmap overlay", layout, &module, "fs_main", &[Some(blend)], None))
        })?;
        let [x, y, w, h] = d.rect;
        queue.write_buffer(&self.params, 0, bytemuck::cast_slice(&[x, y, 0u32, 0u32]));
        let current = self
            .groups
            .as_ref()
            .is_some_and(|g| g.bin_params == *d.bin_params && g.lists == *d.lists && g.position == *d.position);
        if !current {
            let longest = bind_group(
                device,
                "heatmap longest list",
                &self.longest_layout,
                &[
                    (0, d.bin_params.as_entire_binding()),
                    (1, d.lists.as_entire_binding()),
                    (2, self.longest.as_entire_binding()),
                ],
            );
            let draw = bind_group(
                device,
                "heatmap overlay",
                &self.draw_layout,
                &[
                    (0, d.bin_params.as_entire_binding()),
                    (1, d.lists.as_entire_binding()),
                    (2, self.longest.as_entire_binding()),
                    (3, wgpu::BindingResource::TextureView(d.position)),
                    (4, self.params.as_entire_binding()),
                ],
            );
            self.groups = Some(Groups {
                bin_params: d.bin_params.clone(),
                lists: d.lists.clone(),
                position: d.position.clone(),
                longest,
                draw,
            });
        }
        let groups = self.groups.as_ref().expect("made above");
        encoder.clear_buffer(&self.longest, 0, None);
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("heatmap longest list"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.longest_pipeline);
            pass.set_bind_group(0, &groups.longest, &[]);
            let (gx, gy) = grid_1d(d.cells.div_ceil(64));
            pass.dispatch_workgroups(gx, gy, 1);
        }
        let mut pass = super::overlay_pass(encoder, "heatmap overlay", d.view);
        pass.set_pipeline(self.pipelines.get(&key));
        pass.set_bind_group(0, &groups.draw, &[]);
        pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
        pass.draw(0..3, 0..1);
        Ok(())
    }
}
