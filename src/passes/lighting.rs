//! Lighting pass (compute): brute force or tiled, see shaders/lighting.wgsl.

use super::{
    shader_module, storage_entry, storage_window_entry, storage_write_entry, texture_entry, uniform_entry, window,
    PipelineCache,
};
use crate::error::Result;
use crate::shader::LightingKey;

/// The HDR image: linear RGBA as f32 bits in an integer format. llvmpipe
/// stores to an `rgba32float` storage image far more slowly: the lighting
/// pass of the sphere scene with one light at 1280×720 took 93–143 ms with
/// `Rgba32Float` and 68–70 ms with `Rgba32Uint` (same session, 2026-12-14).
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
pub use crate::gpu::types::LIGHTING_WORKGROUP as WORKGROUP;

/// Point/spot lights one lighting pass may shade at a pixel. llvmpipe
/// (lavapipe, Mesa 22.3) ends an invocation's loops after 65,535 iterations in
/// all and drops what is left, without an error; the shader shades eight
/// lights per iteration. The tiled overflow path (a tile whose list did not
/// fit walks its coarse mask) takes eight steps an iteration, a step being a
/// mask word or a light, so (448,000 + 448,000 / 32) / 8 = 57,750 iterations
/// for these and 4,096 for [`MAX_DIRECTIONAL_LIGHTS`] stay inside that. A
/// tiled frame with more lights runs in batches of at most this many; a
/// brute-force frame is refused.
pub const MAX_LIGHTS_PER_PASS: u32 = 8 * 56_000;
/// The longest list the [`LightingKey::short_lists`] loop walks at one light an
/// iteration, inside llvmpipe's 65,535 (60,000 + the directional loop's 4,096 for
/// [`MAX_DIRECTIONAL_LIGHTS`] + the tails). A batch with a longer list is shaded
/// again by the overflow fix-up, as one whose lists did not fit (shaders/bin_fine.wgsl
/// flags it; shaders/shared/types.wgsl has the same constant).
pub const SHORT_LIST_LIGHTS: u32 = 60_000;
/// Directional lights a frame may hold (every pass shades all of them).
pub const MAX_DIRECTIONAL_LIGHTS: u32 = 8 * 4096;

/// What the pass reads and writes; `hdr_out` and `hdr_prev` are the two HDR
/// images a frame of several light batches alternates between.
pub struct LightingResources<'a> {
    pub frame: &'a wgpu::Buffer,
    pub materials: &'a wgpu::Buffer,
    pub dir_lights: &'a wgpu::Buffer,
    pub local_lights: &'a wgpu::Buffer,
    /// Bytes of `local_lights` bound at a time (None: all of it); see shaders/lighting.wgsl.
    pub local_window: Option<u64>,
    /// The binning constants of the batch (its `light_base`).
    pub batch: &'a wgpu::Buffer,
    pub tile_lists: &'a wgpu::Buffer,
    pub position: &'a wgpu::TextureView,
    pub normal: &'a wgpu::TextureView,
    /// The G-buffer's emission (read by EMISSIVE variants only).
    pub emissive: &'a wgpu::TextureView,
    pub hdr: [&'a wgpu::TextureView; 2],
}

pub struct LightingPass {
    pub bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pipelines: PipelineCache<LightingKey, wgpu::ComputePipeline>,
    /// The overflow fix-up of each tiled key (OVERFLOW; see shaders/lighting.wgsl): a
    /// dispatch apart, so that frames whose lists fit pay only its early return.
    overflow_pipelines: PipelineCache<LightingKey, wgpu::ComputePipeline>,
    /// bind_groups[k] writes HDR image k and reads the other.
    bind_groups: Vec<wgpu::BindGroup>,
    /// [`crate::texture::srgb8_table_f32`] (1 KiB, read by TEXTURED variants only).
    srgb_table: wgpu::Buffer,
}

impl LightingPass {
    pub fn new(device: &wgpu::Device) -> Self {
        let c = wgpu::ShaderStages::COMPUTE;
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lighting bind group layout"),
            entries: &[
                uniform_entry(0, c),
                storage_entry(1, c),
                storage_entry(2, c),
                storage_window_entry(3, c),
                texture_entry(4, c, wgpu::TextureSampleType::Uint),
                texture_entry(5, c, wgpu::TextureSampleType::Uint),
                storage_write_entry(6, c, HDR_FORMAT),
                // The fourth storage buffer of the stage: WebGPU's downlevel limits allow four.
                storage_entry(7, c),
                texture_entry(8, c, wgpu::TextureSampleType::Uint),
                texture_entry(9, c, wgpu::TextureSampleType::Uint),
                uniform_entry(10, c),
                uniform_entry(11, c),
            ],
        });
        let table = crate::texture::srgb8_table_f32();
        let srgb_table = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("sRGB decode table"),
                contents: bytemuck::cast_slice(&table),
                usage: wgpu::BufferUsages::UNIFORM,
            },
        );
        let layout = super::pipeline_layout(device, "lighting pipeline layout", &bind_group_layout);
        LightingPass {
            bind_group_layout,
            layout,
            pipelines: PipelineCache::default(),
            overflow_pipelines: PipelineCache::default(),
            bind_groups: Vec::new(),
            srgb_table,
        }
    }

    /// Compiles the pipeline for `key` (and, tiled, its overflow fix-up) unless
    /// cached; returns how many it compiled.
    pub fn prepare(&mut self, device: &wgpu::Device, key: LightingKey) -> Result<u32> {
        let layout = &self.layout;
        let compile = |extra: Option<&'static str>| {
            let mut defines = key.defines();
            if extra.is_some() {
                // The overflow fix-up walks masks, not lists.
                defines.retain(|d| *d != "SHORT_LISTS");
            }
            defines.extend(extra);
            // tests/shaders.rs validates only the reachable variants: a key outside them is a bug here.
            debug_assert!(
                crate::shader::lighting_variant_reachable(&defines),
                "{key:?} → {defines:?} is not a variant tests/shaders.rs validates"
            );
            let module = shader_module(device, "lighting.wgsl", &defines)?;
            let constants = key.constants();
            Ok(device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(&format!("lighting pipeline {key:?}{}", if extra.is_some() { " overflow" } else { "" })),
                layout: Some(layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                cache: None,
            }))
        };
        let mut made = self.pipelines.prepare(device, "lighting pipeline", key, || compile(None))? as u32;
        if key.tiled {
            made += self
                .overflow_pipelines
                .prepare(device, "lighting overflow pipeline", key, || compile(Some("OVERFLOW")))?
                as u32;
        }
        Ok(made)
    }

    /// The sRGB decode table the TEXTURED variants read (the layers' passes share it).
    pub fn srgb_table(&self) -> &wgpu::Buffer {
        &self.srgb_table
    }

    /// Remakes both bind groups; returns how many it made.
    pub fn bind(&mut self, device: &wgpu::Device, r: &LightingResources) -> u64 {
        self.bind_groups = (0..2)
            .map(|k| {
                super::bind_group(
                    device,
                    "lighting bind group",
                    &self.bind_group_layout,
                    &[
                        (0, r.frame.as_entire_binding()),
                        (1, r.materials.as_entire_binding()),
                        (2, r.dir_lights.as_entire_binding()),
                        (3, window(r.local_lights, r.local_window)),
                        (4, wgpu::BindingResource::TextureView(r.position)),
                        (5, wgpu::BindingResource::TextureView(r.normal)),
                        (6, wgpu::BindingResource::TextureView(r.hdr[k])),
                        (7, r.tile_lists.as_entire_binding()),
                        (8, wgpu::BindingResource::TextureView(r.hdr[1 - k])),
                        (9, wgpu::BindingResource::TextureView(r.emissive)),
                        (10, r.batch.as_entire_binding()),
                        (11, self.srgb_table.as_entire_binding()),
                    ],
                )
            })
            .collect();
        2
    }

    /// Records the pass into HDR image `out`; `prepare(key)` and `bind` must have run.
    /// `light_offset`: where the batch's window of `local_lights` starts (bytes).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        key: LightingKey,
        out: usize,
        light_offset: u32,
        width: u32,
        height: u32,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("lighting pass"), timestamp_writes });
        pass.set_pipeline(self.pipelines.get(&key));
        pass.set_bind_group(0, &self.bind_groups[out], &[light_offset]);
        pass.dispatch_workgroups(width.div_ceil(WORKGROUP), height.div_ceil(WORKGROUP), 1);
    }

    /// Records a tiled key's overflow fix-up after its lighting pass (same image and
    /// window), in a pass of its own: the barrier after the lighting pass's writes.
    /// Its size is what binning wrote into `args`: none unless the batch's lists
    /// overflowed (llvmpipe spends some 150 ms on a 1280×720 dispatch that only
    /// returns, measured 2026-12-17).
    pub fn record_overflow(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        key: LightingKey,
        out: usize,
        light_offset: u32,
        args: &wgpu::Buffer,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lighting overflow pass"),
            timestamp_writes,
        });
        pass.set_pipeline(self.overflow_pipelines.get(&key));
        pass.set_bind_group(0, &self.bind_groups[out], &[light_offset]);
        pass.dispatch_workgroups_indirect(args, 0);
    }
}
