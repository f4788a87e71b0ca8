//! G-buffer pass (raster): see shaders/gbuffer.wgsl for what each target holds.
//!
//! Untextured frames draw with the pipeline of before textures existed (one
//! vertex stream, one bind group). The texture path ([`GBufferKey::textured`])
//! adds a second vertex stream (texture coordinates, vertex colour), the
//! materials' surface records and, per draw, the material's bind group 1 (its
//! base colour and emissive textures and samplers; a white 1×1 texture stands in
//! for a missing one). One bind group per material rather than a texture array
//! or atlas: any number of textures of any sizes, each with its own sampler,
//! within WebGPU's downlevel limits (2 sampled textures and 2 samplers per draw).
//!
//! With [`GBufferKey::emissive`] a second raster pass follows: the same vertex
//! shader with depth test EQUAL against the first pass's depth writes each
//! pixel's emission into its own target (rgba32uint holding f32 bits). Why not a third target
//! of the first pass: positions and normals fill the 32 bytes per sample the
//! downlevel limits allow, and emission needs UVs that the G-buffer does not keep.

use std::collections::HashMap;

use super::{shader_module, storage_entry, uniform_entry};
use crate::error::Result;
use crate::geometry::Geometry;
use crate::gpu::budget::{Budget, Charge};
use crate::gpu::types::{GpuVertex, GpuVertexExtra, BACKGROUND};
use crate::scene::{Material, Sampler, TextureRef};
use crate::shader::GBufferKey;
use crate::texture::Textures;

pub const POSITION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
pub const NORMAL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
/// Both targets of the compact layout (shaders/shared/gbuffer_compact.wgsl): 8 bytes each.
pub const COMPACT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Emission as f32 bits: integer targets are renderable on every backend (GL's
/// downlevel limits refuse rgba32float attachments).
pub const EMISSIVE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;

/// The G-buffer textures, made at a capacity (`gpu::target::target_capacity`)
/// of which a frame uses the top-left `width`×`height` pixels.
pub struct GBufferTargets {
    /// The frame's size: every pass draws and reads only these pixels.
    pub width: u32,
    pub height: u32,
    /// The compact layout's formats ([`COMPACT_FORMAT`]) instead of the full ones.
    pub compact: bool,
    pub position: wgpu::Texture,
    pub position_view: wgpu::TextureView,
    pub normal: wgpu::Texture,
    pub normal_view: wgpu::TextureView,
    pub depth_view: wgpu::TextureView,
    /// Emitted radiance per pixel: full size once a frame has emission, 1×1 (and never written) before.
    pub emissive: wgpu::Texture,
    pub emissive_view: wgpu::TextureView,
    /// The full-size emission's bytes on the renderer's budget.
    emissive_charge: Option<Charge>,
}

fn target(
    device: &wgpu::Device,
    label: &str,
    format: wgpu::TextureFormat,
    w: u32,
    h: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// Bytes a pixel of the G-buffer's position, normal and depth take (the emission apart).
pub fn bytes_per_pixel(compact: bool) -> u64 {
    let size = |f: wgpu::TextureFormat| f.block_copy_size(None).unwrap_or(4) as u64;
    let (p, n) = if compact { (COMPACT_FORMAT, COMPACT_FORMAT) } else { (POSITION_FORMAT, NORMAL_FORMAT) };
    size(p) + size(n) + 4
}

fn emissive_target(device: &wgpu::Device, w: u32, h: u32) -> wgpu::Texture {
    use wgpu::TextureUsages as U;
    let usage = U::RENDER_ATTACHMENT | U::TEXTURE_BINDING | U::COPY_SRC;
    target(device, "gbuffer emission", EMISSIVE_FORMAT, w, h, usage)
}

impl GBufferTargets {
    /// Textures of `capacity` pixels, used at that size until [`Self::width`] and `height` are set.
    pub fn new(device: &wgpu::Device, capacity: [u32; 2], compact: bool) -> Self {
        let [width, height] = capacity;
        use wgpu::TextureUsages as U;
        let usage = U::RENDER_ATTACHMENT | U::TEXTURE_BINDING | U::COPY_SRC;
        let (pf, nf) = if compact { (COMPACT_FORMAT, COMPACT_FORMAT) } else { (POSITION_FORMAT, NORMAL_FORMAT) };
        let position = target(device, "gbuffer position", pf, width, height, usage);
        let normal = target(device, "gbuffer normal+material", nf, width, height, usage);
        let depth = target(device, "gbuffer depth", DEPTH_FORMAT, width, height, U::RENDER_ATTACHMENT);
        let emissive = emissive_target(device, 1, 1);
        GBufferTargets {
            width,
            height,
            compact,
            position_view: position.create_view(&Default::default()),
            normal_view: normal.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            emissive_view: emissive.create_view(&Default::default()),
            emissive_charge: None,
            position,
            normal,
            emissive,
        }
    }

    /// The textures' size (at least the frame's).
    pub fn capacity(&self) -> [u32; 2] {
        [self.position.width(), self.position.height()]
    }

    /// Whether the emission target has the other targets' size.
    pub fn has_emissive(&self) -> bool {
        [self.emissive.width(), self.emissive.height()] == self.capacity()
    }

    /// Gives the emission target the other targets' size; returns true when it was remade.
    pub fn ensure_emissive(&mut self, device: &wgpu::Device, budget: &Budget) -> Result<bool> {
        if self.has_emissive() {
            return Ok(false);
        }
        let [w, h] = self.capacity();
        let bytes = w as u64 * h as u64 * EMISSIVE_FORMAT.block_copy_size(None).unwrap_or(8) as u64;
        budget.check("gbuffer emission", 0, bytes)?;
        self.emissive_charge = Some(budget.charge("gbuffer emission", bytes));
        self.emissive = emissive_target(device, w, h);
        self.emissive_view = self.emissive.create_view(&Default::default());
        Ok(true)
    }

    /// Bytes of its textures (the emission's included once it is full size).
    pub fn bytes(&self) -> u64 {
        let depth = self.depth_view.texture();
        [&self.position, &self.normal, depth, &self.emissive]
            .iter()
            .map(|t| t.width() as u64 * t.height() as u64 * t.format().block_copy_size(None).unwrap_or(4) as u64)
            .sum()
    }
}

const PLAIN_ATTRIBUTES: [wgpu::VertexAttribute; 2] = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
const EXTRA_ATTRIBUTES: [wgpu::VertexAttribute; 3] =
    wgpu::vertex_attr_array![2 => Float32x2, 3 => Float32x2, 4 => Float32x4];

/// The vertex streams of shaders/shared/surface.wgsl: position and normal, and
/// (textured) texture coordinates and vertex colour from [`Geometry::extras`].
pub(crate) fn vertex_buffers(textured: bool) -> Vec<Option<wgpu::VertexBufferLayout<'static>>> {
    let plain = Some(wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<GpuVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &PLAIN_ATTRIBUTES,
    });
    let extra = Some(wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<GpuVertexExtra>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &EXTRA_ATTRIBUTES,
    });
    if textured {
        vec![plain, extra]
    } else {
        vec![plain]
    }
}

/// The scene's instances as the raster passes draw them: instance i's mesh,
/// (textured frames) its material's bind group 1, and whether it is a BLEND
/// layer, which the G-buffer and Gouraud passes leave to the layers' pass.
#[derive(Clone, Copy, Debug)]
pub struct Draws<'a> {
    pub meshes: &'a [usize],
    pub groups: &'a [usize],
    /// Empty, or one entry per instance.
    pub layers: &'a [bool],
}

impl Draws<'_> {
    /// The instances drawn as layers (`layers`) or into the G-buffer, with their meshes.
    pub fn selected(&self, layers: bool) -> impl Iterator<Item = (usize, usize)> + '_ {
        let flags = self.layers;
        self.meshes.iter().copied().enumerate().filter(move |(i, _)| flags.get(*i).copied().unwrap_or(false) == layers)
    }

    pub fn any(&self, layers: bool) -> bool {
        self.selected(layers).next().is_some()
    }
}

/// Which images and samplers a material's bind group holds.
type MaterialGroupKey = (Option<(usize, Sampler)>, Option<(usize, Sampler)>);

struct Pipelines {
    main: wgpu::RenderPipeline,
    emissive: Option<wgpu::RenderPipeline>,
}

pub struct GBufferPass {
    pub bind_group_layout: wgpu::BindGroupLayout,
    material_layout: wgpu::BindGroupLayout,
    plain_layout: wgpu::PipelineLayout,
    textured_layout: wgpu::PipelineLayout,
    pipelines: HashMap<GBufferKey, Pipelines>,
    bind_group: Option<wgpu::BindGroup>,
    material_groups: Vec<wgpu::BindGroup>,
    material_group_index: HashMap<MaterialGroupKey, usize>,
}

impl GBufferPass {
    pub fn new(device: &wgpu::Device) -> Result<Self> {
        let vis = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let frag = wgpu::ShaderStages::FRAGMENT;
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gbuffer bind group layout"),
            entries: &[uniform_entry(0, vis), storage_entry(1, wgpu::ShaderStages::VERTEX), storage_entry(2, vis)],
        });
        let float = wgpu::TextureSampleType::Float { filterable: true };
        let sampler = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: frag,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        };
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gbuffer material textures layout"),
            entries: &[
                super::texture_entry(0, frag, float),
                sampler(1),
                super::texture_entry(2, frag, float),
                sampler(3),
            ],
        });
        let plain_layout = super::pipeline_layout(device, "gbuffer pipeline layout", &bind_group_layout);
        let textured_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("gbuffer textured pipeline layout"),
            bind_group_layouts: &[Some(&bind_group_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let mut pass = GBufferPass {
            bind_group_layout,
            material_layout,
            plain_layout,
            textured_layout,
            pipelines: HashMap::new(),
            bind_group: None,
            material_groups: Vec::new(),
            material_group_index: HashMap::new(),
        };
        pass.prepare(device, GBufferKey::default())?;
        Ok(pass)
    }

    /// Compiles the pipelines of `key` unless cached; returns how many it made.
    pub fn prepare(&mut self, device: &wgpu::Device, key: GBufferKey) -> Result<u64> {
        if self.pipelines.contains_key(&key) {
            return Ok(0);
        }
        let module = shader_module(device, "gbuffer.wgsl", &key.defines())?;
        let buffers = vertex_buffers(key.textured);
        let layout = if key.textured { &self.textured_layout } else { &self.plain_layout };
        let make =
            |label: &str, entry: &str, targets: &[Option<wgpu::ColorTargetState>], depth: wgpu::DepthStencilState| {
                device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(label),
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
                        // Two-sided: back faces are drawn and get flipped normals.
                        cull_mode: None,
                        ..Default::default()
                    },
                    depth_stencil: Some(depth),
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some(entry),
                        compilation_options: Default::default(),
                        targets,
                    }),
                    multiview_mask: None,
                    cache: None,
                })
            };
        let formats = if key.compact { [COMPACT_FORMAT; 2] } else { [POSITION_FORMAT, NORMAL_FORMAT] };
        let main = make(
            &format!("gbuffer pipeline {key:?}"),
            "fs_main",
            &[Some(formats[0].into()), Some(formats[1].into())],
            wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                // Reversed Z: nearer is greater.
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            },
        );
        let emissive = (key.textured && key.emissive).then(|| {
            make(
                &format!("gbuffer emission pipeline {key:?}"),
                "fs_emissive",
                &[Some(EMISSIVE_FORMAT.into())],
                wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(false),
                    // Only the surface the first pass kept at each pixel.
                    depth_compare: Some(wgpu::CompareFunction::Equal),
                    stencil: Default::default(),
                    bias: Default::default(),
                },
            )
        });
        let made = 1 + emissive.is_some() as u64;
        self.pipelines.insert(key, Pipelines { main, emissive });
        Ok(made)
    }

    /// Remakes the bind group; returns how many it made.
    pub fn bind(
        &mut self,
        device: &wgpu::Device,
        frame: &wgpu::Buffer,
        instances: &wgpu::Buffer,
        surfaces: &wgpu::Buffer,
    ) -> u64 {
        self.bind_group = Some(super::bind_group(
            device,
            "gbuffer bind group",
            &self.bind_group_layout,
            &[(0, frame.as_entire_binding()), (1, instances.as_entire_binding()), (2, surfaces.as_entire_binding())],
        ));
        1
    }

    /// Forgets the materials' bind groups (the textures they hold were replaced).
    pub fn clear_material_groups(&mut self) {
        self.material_groups.clear();
        self.material_group_index.clear();
    }

    /// The index of `material`'s bind group 1, made on first use of its
    /// images and samplers; the second value is how many were made (0 or 1).
    pub fn material_group(
        &mut self,
        device: &wgpu::Device,
        textures: &mut Textures,
        material: &Material,
    ) -> (usize, u64) {
        let part = |t: &Option<TextureRef>| t.map(|t| (t.image, t.sampler));
        let key = (part(&material.base_color_texture), part(&material.emissive_texture));
        if let Some(&i) = self.material_group_index.get(&key) {
            return (i, 0);
        }
        let sampler = |textures: &mut Textures, s: Option<(usize, Sampler)>| {
            textures.sampler(device, s.map_or(Sampler::default(), |(_, s)| s)).clone()
        };
        let (base_sampler, emissive_sampler) = (sampler(textures, key.0), sampler(textures, key.1));
        let view = |s: Option<(usize, Sampler)>| s.map_or(&textures.white, |(i, _)| &textures.views[i]);
        let group = super::bind_group(
            device,
            "gbuffer material textures",
            &self.material_layout,
            &[
                (0, wgpu::BindingResource::TextureView(view(key.0))),
                (1, wgpu::BindingResource::Sampler(&base_sampler)),
                (2, wgpu::BindingResource::TextureView(view(key.1))),
                (3, wgpu::BindingResource::Sampler(&emissive_sampler)),
            ],
        );
        self.material_groups.push(group);
        let i = self.material_groups.len() - 1;
        self.material_group_index.insert(key, i);
        (i, 1)
    }

    /// Clears the G-buffer and draws every instance; with emission, the second
    /// pass follows. `instance_groups[i]` is instance i's material bind group
    /// (textured keys only). `prepare(key)` and `bind` must have run.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        key: GBufferKey,
        targets: &GBufferTargets,
        geometry: &Geometry,
        draws: Draws<'_>,
        keep_depth: bool,
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let pipelines = &self.pipelines[&key];
        let emissive = pipelines.emissive.as_ref().filter(|_| draws.any(false));
        // The emission pass tests against the depth (and the layers' pass reads it).
        let keep = emissive.is_some() || keep_depth;
        let mut pass = begin_gbuffer_pass(encoder, "gbuffer pass", targets, keep, timestamp_writes);
        if draws.any(false) {
            self.draw(&mut pass, &pipelines.main, key, geometry, draws, false);
        }
        drop(pass);
        if key.emissive {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("gbuffer emission pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &targets.emissive_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &targets.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: if emissive.is_some() { wgpu::LoadOp::Load } else { wgpu::LoadOp::Clear(0.0) },
                        store: if keep_depth { wgpu::StoreOp::Store } else { wgpu::StoreOp::Discard },
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            frame_viewport(&mut pass, targets);
            if let Some(p) = emissive {
                self.draw(&mut pass, p, key, geometry, draws, false);
            }
        }
    }

    fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        pipeline: &wgpu::RenderPipeline,
        key: GBufferKey,
        geometry: &Geometry,
        draws: Draws<'_>,
        layers: bool,
    ) {
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, self.bind_group.as_ref().expect("GBufferPass::bind ran"), &[]);
        self.draw_surfaces(pass, key.textured, geometry, draws, layers);
    }

    /// Draws the selected instances (`layers`: the BLEND ones, else the others) with
    /// the pipeline and bind group 0 already set; textured, each with its material's group 1.
    pub(crate) fn draw_surfaces(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        textured: bool,
        geometry: &Geometry,
        draws: Draws<'_>,
        layers: bool,
    ) {
        pass.set_vertex_buffer(0, geometry.vertices.slice(..));
        if textured {
            pass.set_vertex_buffer(1, geometry.extras.slice(..));
        }
        pass.set_index_buffer(geometry.indices.slice(..), wgpu::IndexFormat::Uint32);
        for (i, mesh) in draws.selected(layers) {
            let r = &geometry.ranges[mesh];
            if r.index_count == 0 {
                continue;
            }
            if textured {
                pass.set_bind_group(1, &self.material_groups[draws.groups[i]], &[]);
            }
            let i = i as u32;
            pass.draw_indexed(r.first_index..r.first_index + r.index_count, r.base_vertex, i..i + 1);
        }
    }

    /// The layout of a material's bind group 1 (its textures and samplers).
    pub(crate) fn material_layout(&self) -> &wgpu::BindGroupLayout {
        &self.material_layout
    }
}

/// The normal target's clear value: the material slot (w, or y in the compact layout) says BACKGROUND.
fn normal_clear(targets: &GBufferTargets) -> wgpu::Color {
    let bg = BACKGROUND as f64;
    if targets.compact {
        wgpu::Color { r: 0.0, g: bg, b: 0.0, a: 0.0 }
    } else {
        wgpu::Color { r: 0.0, g: 0.0, b: 0.0, a: bg }
    }
}

/// A render pass into the G-buffer's position and normal targets, cleared
/// (the G-buffer and the Gouraud pass write the same targets); `keep_depth`
/// stores the depth for a later pass.
pub(crate) fn begin_gbuffer_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    targets: &GBufferTargets,
    keep_depth: bool,
    timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
) -> wgpu::RenderPass<'e> {
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[
            Some(wgpu::RenderPassColorAttachment {
                view: &targets.position_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            }),
            Some(wgpu::RenderPassColorAttachment {
                view: &targets.normal_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(normal_clear(targets)), store: wgpu::StoreOp::Store },
            }),
        ],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &targets.depth_view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(0.0),
                store: if keep_depth { wgpu::StoreOp::Store } else { wgpu::StoreOp::Discard },
            }),
            stencil_ops: None,
        }),
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    frame_viewport(&mut pass, targets);
    pass
}

/// Draws into the frame's top-left `width`×`height` pixels of the (larger) targets.
fn frame_viewport(pass: &mut wgpu::RenderPass<'_>, targets: &GBufferTargets) {
    let (w, h) = (targets.width, targets.height);
    pass.set_viewport(0.0, 0.0, w as f32, h as f32, 0.0, 1.0);
    pass.set_scissor_rect(0, 0, w, h);
}

/// Draws the opaque instances' meshes from the plain vertex buffer (position, normal).
pub(crate) fn draw_instances(pass: &mut wgpu::RenderPass<'_>, geometry: &Geometry, draws: Draws<'_>) {
    pass.set_vertex_buffer(0, geometry.vertices.slice(..));
    pass.set_index_buffer(geometry.indices.slice(..), wgpu::IndexFormat::Uint32);
    for (i, mesh) in draws.selected(false) {
        let r = &geometry.ranges[mesh];
        if r.index_count == 0 {
            continue;
        }
        let i = i as u32;
        pass.draw_indexed(r.first_index..r.first_index + r.index_count, r.base_vertex, i..i + 1);
    }
}
