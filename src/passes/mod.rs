//! One file per pass. Each pass is a plain struct built in `new(device)`,
//! holding its bind-group layout and its pipelines; specialized pipelines are
//! compiled on first use and cached by key.
//!
//! A frame is, in order:
//! 1. [`gbuffer`] (raster): view-space position, normal, material index per pixel;
//! 2. [`lighting`] (compute): every light at every pixel into the f32 HDR target;
//! 3. [`output`] (raster): exposure + tonemap into the host's view.
//!
//! A tiled light-binning pass slots in between 1 and 2 and hands the lighting
//! pass per-tile light lists; the brute-force lighting stays as ground truth.

pub mod gbuffer;
pub mod lighting;
pub mod output;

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

/// Composes a shader file with defines and hands it to the device.
pub(crate) fn shader_module(device: &wgpu::Device, file: &str, defines: &[&str]) -> Result<wgpu::ShaderModule> {
    let source = crate::shader::compose(file, defines)?;
    let label = if defines.is_empty() { file.to_string() } else { format!("{file} [{}]", defines.join(" ")) };
    Ok(device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(&label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    }))
}
