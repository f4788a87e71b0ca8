//! Transparent layers (glTF's BLEND): per-pixel lists of fragments, lit from
//! the cluster lists and composited in f32 over the opaque image in depth
//! order. Three passes, each in its own shader:
//! 1. raster (shaders/layers.wgsl): every BLEND fragment in front of the
//!    G-buffer's surface is appended to its pixel's list in one storage buffer,
//!    lit by the ambient and directional lights;
//! 2. lighting (shaders/layer_lighting.wgsl, compute, once per batch of
//!    lights): each node adds the batch's point and spot lights from its cluster's list;
//! 3. composite (shaders/layer_composite.wgsl, compute): each pixel's nearest
//!    [`MAX_LAYERS`] nodes sorted by depth and blended farthest first.
//!
//! Why not fixed-function blending: the HDR image is f32 bits in `Rgba32Uint`
//! (which blending cannot touch); `Rgba32Float` blending needs a feature
//! outside the downlevel limits and GL refuses the attachment; `Rgba16Float`
//! would lose 2⁻¹¹ of each layer. Why the lighting is split: the fragment
//! stage may bind four storage buffers (materials, surfaces, directional
//! lights, the layers), so the point and spot lights and their lists are a
//! compute pass's (materials, lights, lists, layers). docs/transparency.md
//! states the bound and the limits.

use super::gbuffer::{Draws, GBufferTargets, DEPTH_FORMAT};
use super::{
    shader_module, storage_entry, storage_rw_entry, storage_window_entry, storage_write_entry, texture_entry,
    uniform_entry,
};
use super::{window, PipelineCache};
use crate::error::Result;
use crate::geometry::Geometry;
use crate::shader::{GBufferKey, LightingKey};

/// Words before the heads (shaders/shared/layers.wgsl: fragments, dropped, most at a pixel, unused).
pub const LAYER_HEADER: u32 = 4;
/// Words of one node.
pub const LAYER_WORDS: u32 = 17;
/// Layers one pixel composites: its nearest, the rest counted.
pub const MAX_LAYERS: u32 = 8;
/// Nodes a pixel's composite walks at most.
pub const MAX_WALK: u32 = 1024;
/// Nodes the buffer is first made for, per pixel of the frame: it grows from
/// what frames read back (a frame or more late), and fragments past it are dropped and counted.
pub const INITIAL_NODES_PER_PIXEL: u64 = 2;
const COMPOSITE_WORKGROUP: u32 = 8;

/// Bytes of a layer buffer for a `width`×`height` frame with room for `nodes` nodes.
pub fn buffer_bytes(width: u32, height: u32, nodes: u64) -> u64 {
    (LAYER_HEADER as u64 + width as u64 * height as u64 + nodes * LAYER_WORDS as u64) * 4
}

/// Nodes a buffer of `bytes` bytes holds for a `width`×`height` frame (the shaders' `layer_capacity`).
pub fn capacity(bytes: u64, width: u32, height: u32) -> u64 {
    let used = LAYER_HEADER as u64 + width as u64 * height as u64;
    (bytes / 4).saturating_sub(used) / LAYER_WORDS as u64
}

/// The raster variant: the lighting key's model switches and the G-buffer's surface switches.
fn raster_key(key: LightingKey, g: GBufferKey) -> (LightingKey, GBufferKey) {
    let k = LightingKey {
        has_local: false,
        has_spot: false,
        tiled: false,
        accumulate: false,
        tile_size: 0,
        gouraud: false,
        textured: false,
        emissive: false,
        compact: false,
        short_lists: false,
        ..key
    };
    (k, g)
}

/// The lighting variant: the point/spot switches, tiled or not, textured or not.
fn lighting_key(key: LightingKey, textured: bool) -> LightingKey {
    LightingKey {
        has_directional: false,
        has_local: true,
        accumulate: false,
        gouraud: false,
        textured,
        emissive: false,
        compact: false,
        ..key
    }
}

/// What the passes read and write.
pub struct LayerResources<'a> {
    pub frame: &'a wgpu::Buffer,
    pub instances: &'a wgpu::Buffer,
    pub surfaces: &'a wgpu::Buffer,
    pub materials: &'a wgpu::Buffer,
    pub dir_lights: &'a wgpu::Buffer,
    pub local_lights: &'a wgpu::Buffer,
    /// Bytes of `local_lights` bound at a time (None: all of it), as the lighting pass.
    pub local_window: Option<u64>,
    pub batch: &'a wgpu::Buffer,
    pub tile_lists: &'a wgpu::Buffer,
    pub layers: &'a wgpu::Buffer,
    pub position: &'a wgpu::TextureView,
    pub hdr: [&'a wgpu::TextureView; 2],
    pub srgb_table: &'a wgpu::Buffer,
}

/// The raster pass's layouts: made on the first frame with layers, since a writable
/// storage buffer in the fragment stage needs `DownlevelFlags::FRAGMENT_WRITABLE_STORAGE`
/// (some GL devices lack it), which a renderer that never draws layers must not ask for.
struct RasterLayouts {
    bind: wgpu::BindGroupLayout,
    plain: wgpu::PipelineLayout,
    textured: wgpu::PipelineLayout,
}

pub struct LayersPass {
    material_layout: wgpu::BindGroupLayout,
    raster_layouts: Option<RasterLayouts>,
    lighting_layout: wgpu::BindGroupLayout,
    lighting_pipeline_layout: wgpu::PipelineLayout,
    composite_layout: wgpu::BindGroupLayout,
    composite_pipeline_layout: wgpu::PipelineLayout,
    raster: PipelineCache<(LightingKey, GBufferKey), wgpu::RenderPipeline>,
    lighting: PipelineCache<LightingKey, wgpu::ComputePipeline>,
    composite: Option<wgpu::ComputePipeline>,
    args_layout: wgpu::BindGroupLayout,
    args_pipeline_layout: wgpu::PipelineLayout,
    /// Made with the composite, on the first frame with layers.
    args_pipeline: Option<wgpu::ComputePipeline>,
    args_group: Option<wgpu::BindGroup>,
    /// The lighting pass's indirect dispatch size (shaders/layer_args.wgsl writes it).
    args: wgpu::Buffer,
    raster_group: Option<wgpu::BindGroup>,
    lighting_group: Option<wgpu::BindGroup>,
    /// composite_groups[k] writes HDR image k and reads the other.
    composite_groups: Vec<wgpu::BindGroup>,
}

impl LayersPass {
    /// `material_layout`: the G-buffer pass's bind group 1 (a material's textures), which layers share.
    pub fn new(device: &wgpu::Device, material_layout: &wgpu::BindGroupLayout) -> Self {
        let c = wgpu::ShaderStages::COMPUTE;
        let lighting_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("layers lighting bind group layout"),
            entries: &[
                uniform_entry(0, c),
                storage_entry(1, c),
                storage_window_entry(3, c),
                storage_entry(7, c),
                uniform_entry(10, c),
                uniform_entry(11, c),
                storage_rw_entry(12, c),
            ],
        });
        let lighting_pipeline_layout =
            super::pipeline_layout(device, "layers lighting pipeline layout", &lighting_layout);
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("layers composite bind group layout"),
            entries: &[
                uniform_entry(0, c),
                storage_rw_entry(1, c),
                texture_entry(2, c, wgpu::TextureSampleType::Uint),
                storage_write_entry(3, c, super::lighting::HDR_FORMAT),
            ],
        });
        let composite_pipeline_layout =
            super::pipeline_layout(device, "layers composite pipeline layout", &composite_layout);
        let args_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("layers dispatch size bind group layout"),
            entries: &[uniform_entry(0, c), storage_entry(1, c), storage_rw_entry(2, c)],
        });
        let args_pipeline_layout = super::pipeline_layout(device, "layers dispatch size pipeline layout", &args_layout);
        let args = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("layers lighting dispatch size"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT,
            mapped_at_creation: false,
        });
        LayersPass {
            material_layout: material_layout.clone(),
            raster_layouts: None,
            lighting_layout,
            lighting_pipeline_layout,
            composite_layout,
            composite_pipeline_layout,
            raster: PipelineCache::default(),
            lighting: PipelineCache::default(),
            composite: None,
            args_layout,
            args_pipeline_layout,
            args_pipeline: None,
            args_group: None,
            args,
            raster_group: None,
            lighting_group: None,
            composite_groups: Vec::new(),
        }
    }

    /// Compiles the frame's variants unless cached (the lighting one only with
    /// point or spot lights); returns how many it compiled.
    pub fn prepare(&mut self, device: &wgpu::Device, key: LightingKey, g: GBufferKey) -> Result<u64> {
        let mut made = 0;
        if self.raster_layouts.is_none() {
            self.raster_layouts = Some(self.raster_layouts(device)?);
        }
        let layouts = self.raster_layouts.as_ref().expect("made above");
        let rk = raster_key(key, g);
        let layout = if g.textured { &layouts.textured } else { &layouts.plain };
        made += self.raster.prepare(device, "layers raster pipeline", rk, || {
            // raster_key clears the lighting key's surface switches: those come from g.
            let raster = crate::shader::entry_defines("layers.wgsl");
            let mut defines: Vec<&str> = rk.0.defines().into_iter().filter(|d| raster.contains(d)).collect();
            defines.extend(g.defines());
            let module = shader_module(device, "layers.wgsl", &defines)?;
            let buffers = super::gbuffer::vertex_buffers(g.textured);
            Ok(device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(&format!("layers raster pipeline {rk:?}")),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    // Two-sided, as the G-buffer.
                    cull_mode: None,
                    ..Default::default()
                },
                // The G-buffer's depth, read only: the pass needs an attachment, and the
                // opaque test is the shader's (a fragment the depth test would reject
                // after the shader ran would still have appended itself).
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(wgpu::CompareFunction::Always),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_layer"),
                    compilation_options: Default::default(),
                    targets: &[],
                }),
                multiview_mask: None,
                cache: None,
            }))
        })? as u64;
        if key.has_local {
            let lk = lighting_key(key, g.textured);
            let layout = &self.lighting_pipeline_layout;
            made += self.lighting.prepare(device, "layers lighting pipeline", lk, || {
                let lighting = crate::shader::entry_defines("layer_lighting.wgsl");
                let defines: Vec<&str> = lk.defines().into_iter().filter(|d| lighting.contains(d)).collect();
                let module = shader_module(device, "layer_lighting.wgsl", &defines)?;
                let constants = lk.constants();
                Ok(device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(&format!("layers lighting pipeline {lk:?}")),
                    layout: Some(layout),
                    module: &module,
                    entry_point: Some("main"),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    cache: None,
                }))
            })? as u64;
        }
        if self.composite.is_none() {
            let module = shader_module(device, "layer_composite.wgsl", &[])?;
            self.composite = Some(super::compute_pipeline(
                device,
                "layers composite pipeline",
                &self.composite_pipeline_layout,
                &module,
                "main",
            ));
            let module = shader_module(device, "layer_args.wgsl", &[])?;
            self.args_pipeline = Some(super::compute_pipeline(
                device,
                "layers dispatch size pipeline",
                &self.args_pipeline_layout,
                &module,
                "main",
            ));
            made += 2;
        }
        Ok(made)
    }

    fn raster_layouts(&self, device: &wgpu::Device) -> Result<RasterLayouts> {
        let v = wgpu::ShaderStages::VERTEX;
        let f = wgpu::ShaderStages::FRAGMENT;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let bind = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("layers raster bind group layout"),
            entries: &[
                uniform_entry(0, v | f),
                storage_entry(1, v),
                // The fragment stage's four storage buffers: surfaces, materials, lights, layers.
                storage_entry(2, v | f),
                storage_entry(3, f),
                storage_entry(4, f),
                storage_rw_entry(5, f),
                texture_entry(6, f, wgpu::TextureSampleType::Uint),
                uniform_entry(7, f),
            ],
        });
        if let Some(e) = crate::gpu::scope::pop_now(scope) {
            return Err(crate::error::Error::Unsupported(format!(
                "transparent layers (BLEND materials) append fragments from the fragment stage, which needs \
                 storage writes there (DownlevelFlags::FRAGMENT_WRITABLE_STORAGE): {e}"
            )));
        }
        let plain = super::pipeline_layout(device, "layers raster pipeline layout", &bind);
        let textured = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("layers raster textured pipeline layout"),
            bind_group_layouts: &[Some(&bind), Some(&self.material_layout)],
            immediate_size: 0,
        });
        Ok(RasterLayouts { bind, plain, textured })
    }

    /// The raster layouts exist (a frame with layers was prepared) but no bind group uses them yet.
    pub fn needs_bind(&self) -> bool {
        self.raster_layouts.is_some() && self.raster_group.is_none()
    }

    /// Remakes the bind groups; returns how many it made.
    pub fn bind(&mut self, device: &wgpu::Device, r: &LayerResources) -> u64 {
        let Some(layouts) = self.raster_layouts.as_ref() else {
            // No frame with layers yet: nothing binds the layer buffer.
            return 0;
        };
        self.raster_group = Some(super::bind_group(
            device,
            "layers raster bind group",
            &layouts.bind,
            &[
                (0, r.frame.as_entire_binding()),
                (1, r.instances.as_entire_binding()),
                (2, r.surfaces.as_entire_binding()),
                (3, r.materials.as_entire_binding()),
                (4, r.dir_lights.as_entire_binding()),
                (5, r.layers.as_entire_binding()),
                (6, wgpu::BindingResource::TextureView(r.position)),
                (7, r.srgb_table.as_entire_binding()),
            ],
        ));
        self.lighting_group = Some(super::bind_group(
            device,
            "layers lighting bind group",
            &self.lighting_layout,
            &[
                (0, r.frame.as_entire_binding()),
                (1, r.materials.as_entire_binding()),
                (3, window(r.local_lights, r.local_window)),
                (7, r.tile_lists.as_entire_binding()),
                (10, r.batch.as_entire_binding()),
                (11, r.srgb_table.as_entire_binding()),
                (12, r.layers.as_entire_binding()),
            ],
        ));
        self.args_group = Some(super::bind_group(
            device,
            "layers dispatch size bind group",
            &self.args_layout,
            &[(0, r.frame.as_entire_binding()), (1, r.layers.as_entire_binding()), (2, self.args.as_entire_binding())],
        ));
        self.composite_groups = (0..2)
            .map(|k| {
                super::bind_group(
                    device,
                    "layers composite bind group",
                    &self.composite_layout,
                    &[
                        (0, r.frame.as_entire_binding()),
                        (1, r.layers.as_entire_binding()),
                        (2, wgpu::BindingResource::TextureView(r.hdr[1 - k])),
                        (3, wgpu::BindingResource::TextureView(r.hdr[k])),
                    ],
                )
            })
            .collect();
        5
    }

    /// Records the raster pass: the BLEND instances against the G-buffer's depth.
    /// The caller clears the layer buffer's header and heads first.
    #[allow(clippy::too_many_arguments)]
    pub fn record_raster(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        key: LightingKey,
        g: GBufferKey,
        targets: &GBufferTargets,
        geometry: &Geometry,
        draws: Draws<'_>,
        gbuffer: &super::gbuffer::GBufferPass,
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("layers raster pass"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth_view,
                depth_ops: None,
                stencil_ops: None,
            }),
            timestamp_writes,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let (w, h) = (targets.width, targets.height);
        pass.set_viewport(0.0, 0.0, w as f32, h as f32, 0.0, 1.0);
        pass.set_scissor_rect(0, 0, w, h);
        pass.set_pipeline(self.raster.get(&raster_key(key, g)));
        pass.set_bind_group(0, self.raster_group.as_ref().expect("LayersPass::bind ran"), &[]);
        gbuffer.draw_surfaces(&mut pass, g.textured, geometry, draws, true);
    }

    /// Records the lighting passes' dispatch size, from the nodes the raster pass appended.
    pub fn record_args(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("layers dispatch size pass"),
            timestamp_writes,
        });
        pass.set_pipeline(self.args_pipeline.as_ref().expect("LayersPass::prepare ran"));
        pass.set_bind_group(0, self.args_group.as_ref().expect("LayersPass::bind ran"), &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }

    /// Records one batch's point and spot lights into every node, in workgroups of
    /// 64 nodes as many as the raster pass appended (an indirect dispatch).
    pub fn record_lighting(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        key: LightingKey,
        textured: bool,
        light_offset: u32,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("layers lighting pass"), timestamp_writes });
        pass.set_pipeline(self.lighting.get(&lighting_key(key, textured)));
        pass.set_bind_group(0, self.lighting_group.as_ref().expect("LayersPass::bind ran"), &[light_offset]);
        pass.dispatch_workgroups_indirect(&self.args, 0);
    }

    /// Records the composite into HDR image `out` (reading the other).
    pub fn record_composite(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        out: usize,
        width: u32,
        height: u32,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("layers composite pass"),
            timestamp_writes,
        });
        pass.set_pipeline(self.composite.as_ref().expect("LayersPass::prepare ran"));
        pass.set_bind_group(0, &self.composite_groups[out], &[]);
        pass.dispatch_workgroups(width.div_ceil(COMPOSITE_WORKGROUP), height.div_ceil(COMPOSITE_WORKGROUP), 1);
    }
}
