//! `tilelight info`: the adapters and the chosen one's limits, or what a glTF file holds.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use tilelight::gltf::{load as load_gltf, LoadOptions};
use tilelight::low_level::gpu::context::{describe, list_adapters};
use tilelight::{AdapterRequest, GpuContext};

#[derive(clap::Args)]
pub struct InfoArgs {
    /// A .gltf or .glb file.
    file: Option<PathBuf>,
}

pub fn run(request: &AdapterRequest, args: &InfoArgs) -> Result<()> {
    match &args.file {
        None => adapters(request),
        Some(file) => gltf_file(file),
    }
}

fn adapters(request: &AdapterRequest) -> Result<()> {
    let (_, adapters) = list_adapters(request)?;
    if adapters.is_empty() {
        bail!("{}", tilelight::low_level::gpu::context::INSTALL_HINT);
    }
    println!("adapters (best first):");
    for a in &adapters {
        let i = a.get_info();
        println!("  {}  driver: {} {}", describe(&i), i.driver, i.driver_info);
    }
    let ctx = GpuContext::new(request)?;
    let info = ctx.adapter.get_info();
    println!("\nchosen: {}", describe(&info));
    println!("backend: {:?}", info.backend);
    println!("device features: {:?}", ctx.device.features());
    println!(
        "optional features tilelight uses: timestamps {}, f16 {}",
        ctx.device.features().contains(wgpu::Features::TIMESTAMP_QUERY),
        ctx.device.features().contains(wgpu::Features::SHADER_F16)
    );
    let l = ctx.device.limits();
    println!("limits:");
    println!("  max_texture_dimension_2d: {}", l.max_texture_dimension_2d);
    println!("  max_storage_buffer_binding_size: {}", l.max_storage_buffer_binding_size);
    println!("  max_buffer_size: {}", l.max_buffer_size);
    println!("  max_storage_buffers_per_shader_stage: {}", l.max_storage_buffers_per_shader_stage);
    println!("  max_color_attachment_bytes_per_sample: {}", l.max_color_attachment_bytes_per_sample);
    println!(
        "  max_compute_workgroup_size: {}×{}×{}",
        l.max_compute_workgroup_size_x, l.max_compute_workgroup_size_y, l.max_compute_workgroup_size_z
    );
    println!("  max_compute_invocations_per_workgroup: {}", l.max_compute_invocations_per_workgroup);
    Ok(())
}

/// What the file holds, what the loader made of it, and what it skipped.
fn gltf_file(path: &Path) -> Result<()> {
    let loaded = load_gltf(path, &LoadOptions::default()).context("cannot load the glTF file")?;
    let c = &loaded.contents;
    println!("{}", path.display());
    for (title, lines) in [
        ("meshes", &c.meshes),
        ("materials (as Blinn-Phong)", &c.materials),
        ("textures", &c.textures),
        ("lights", &c.lights),
        ("cameras", &c.cameras),
        ("other", &c.other),
    ] {
        println!("{title}: {}", lines.len());
        for l in lines {
            println!("  {l}");
        }
    }
    let s = &loaded.scene;
    println!(
        "scene: {} meshes, {} instances, {} materials, {} lights",
        s.meshes.len(),
        s.instances.len(),
        s.materials.len(),
        s.lights.len()
    );
    match loaded.bounds {
        Some((lo, hi)) => println!("bounds: {:?} .. {:?}", lo.to_array(), hi.to_array()),
        None => println!("bounds: none (no geometry)"),
    }
    println!("skipped or substituted: {}", if loaded.warnings.is_empty() { "nothing" } else { "" });
    for w in &loaded.warnings {
        println!("  {w}");
    }
    for n in &loaded.notes {
        println!("note: {n}");
    }
    Ok(())
}
