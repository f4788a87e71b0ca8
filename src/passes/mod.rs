//! One file per pass. Each pass is a plain struct built in `new(device)`,
//! holding its bind-group layout and its pipelines; specialized pipelines are
//! compiled on first use and cached by key.
//!
//! A frame is, in order:
//! 1. [`gbuffer`] (raster): view-space position, normal, material index and
//!    (textured frames) colour per pixel; with emission, a second raster pass
//!    writes each pixel's emitted radiance;
//! 2. [`tile_bounds`] (compute): the view-space box of each tile's covered pixels;
//! 3. [`binning`] (compute, with [`scan`]): each point/spot light into the
//!    tiles it can reach — ascending lists, no cap (see `crate::binning`);
//! 4. [`lighting`] (compute): each pixel's tile list (or every light, brute
//!    force) into the f32 HDR target;
//! 5. [`output`] (raster): exposure + tonemap into the host's view.
//!
//! Passes 2 and 3 run only for tiled frames with point or spot lights; 3 and 4
//! repeat per batch of lights when the lists would outgrow a storage binding.

pub mod bare;
pub mod binning;
pub mod gbuffer;
pub mod gouraud;
pub mod gpu_lights;
pub mod handoff;
pub mod heatmap;
pub mod layers;
pub mod light_transform;
pub mod lighting;
pub mod output;
pub mod scan;
pub mod tile_bounds;

use crate::error::Result;

pub(crate) fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A read-only storage buffer bound a window at a time: each dispatch names the window's offset.
pub(crate) fn storage_window_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: true,
            min_binding_size: None,
        },
        count: None,
    }
}

/// `size` bytes from the start of `buffer` (a window moved by dynamic offsets), or all of it.
pub(crate) fn window(buffer: &wgpu::Buffer, size: Option<u64>) -> wgpu::BindingResource<'_> {
    match size {
        None => buffer.as_entire_binding(),
        Some(s) => wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer,
            offset: 0,
            size: std::num::NonZeroU64::new(s.min(buffer.size())),
        }),
    }
}

pub(crate) fn storage_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

pub(crate) fn storage_rw_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: false },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// Workgroups for `n` linear work items in a 2D grid: one dispatch dimension
/// holds at most 65535 workgroups (the shaders rebuild the linear index).
pub(crate) fn grid_1d(n: u32) -> (u32, u32) {
    const X: u32 = 32768;
    if n <= X {
        (n.max(1), 1)
    } else {
        (X, n.div_ceil(X))
    }
}

pub(crate) fn compute_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    entry: &str,
) -> wgpu::ComputePipeline {
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    })
}

pub(crate) fn pipeline_layout(device: &wgpu::Device, label: &str, bgl: &wgpu::BindGroupLayout) -> wgpu::PipelineLayout {
    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(bgl)],
        immediate_size: 0,
    })
}

pub(crate) fn bind_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    resources: &[(u32, wgpu::BindingResource<'_>)],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry<'_>> = resources
        .iter()
        .map(|(binding, resource)| wgpu::BindGroupEntry { binding: *binding, resource: resource.clone() })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries })
}

pub(crate) fn texture_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    sample_type: wgpu::TextureSampleType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A write-only 2D storage texture of `format` (the HDR image the compute passes store).
pub(crate) fn storage_write_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    format: wgpu::TextureFormat,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::WriteOnly,
            format,
            view_dimension: wgpu::TextureViewDimension::D2,
        },
        count: None,
    }
}

/// A pipeline drawing shaders/shared/fullscreen.wgsl's triangle (`vs_main`)
/// with fragment entry `fs` into `targets` (and `depth`): the output and
/// handoff passes over the frame's rectangle.
pub(crate) fn fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    fs: &str,
    targets: &[Option<wgpu::ColorTargetState>],
    depth: Option<wgpu::DepthStencilState>,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: depth,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fs),
            compilation_options: Default::default(),
            targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A render pass drawing over what `view` holds (loaded, stored): the overlays a live
/// host adds after the output pass (the heatmap here, the viewer's help).
pub fn overlay_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    view: &wgpu::TextureView,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// Composes a shader file with defines and hands it to the device.
pub(crate) fn shader_module(device: &wgpu::Device, file: &str, defines: &[&str]) -> Result<wgpu::ShaderModule> {
    let source = crate::shader::compose(file, defines)?;
    let label = if defines.is_empty() { file.to_string() } else { format!("{file} [{}]", defines.join(" ")) };
    Ok(device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(&label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    }))
}

/// Pipelines by specialization key, compiled on first use. Creation runs in
/// a validation error scope, and a pipeline wgpu reported an error for is
/// not kept: an invalid pipeline cached under its key would fail every later
/// frame with that key, far from the cause.
pub struct PipelineCache<K, P> {
    map: std::collections::HashMap<K, P>,
}

impl<K: std::hash::Hash + Eq + std::fmt::Debug, P> Default for PipelineCache<K, P> {
    fn default() -> Self {
        PipelineCache { map: std::collections::HashMap::new() }
    }
}

impl<K: std::hash::Hash + Eq + std::fmt::Debug, P> PipelineCache<K, P> {
    /// Makes the pipeline(s) for `key` unless cached; returns whether it made them.
    /// An error (composition, or one wgpu reports while `make` runs) caches nothing.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        context: &'static str,
        key: K,
        make: impl FnOnce() -> Result<P>,
    ) -> Result<bool> {
        if self.map.contains_key(&key) {
            return Ok(false);
        }
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let made = make();
        let error = crate::gpu::scope::pop_now(scope);
        let pipeline = made?;
        if let Some(e) = error {
            return Err(crate::error::Error::Gpu { context, message: format!("{key:?}: {e}") });
        }
        self.map.insert(key, pipeline);
        Ok(true)
    }

    pub fn contains(&self, key: &K) -> bool {
        self.map.contains_key(key)
    }

    pub fn len(&self) -> usize {
        self.map.len()
    }

    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }

    /// The pipeline(s) of a key that `prepare` made (a bug otherwise).
    pub fn get(&self, key: &K) -> &P {
        self.map.get(key).unwrap_or_else(|| panic!("pipeline {key:?} was not prepared"))
    }
}
