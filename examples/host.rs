//! A host that owns its device, queue and target, driving tilelight as an
//! engine module for several frames: camera orbit, a light switched off,
//! a resize, an sRGB swapchain-like target. Writes the last frame to PNG.
//!
//!     cargo run --release --example host -- [out.png]

use anyhow::{Context, Result};
use tilelight::{builtin, RenderSettings, RenderTarget, Renderer};

fn main() -> Result<()> {
    // The host's own device setup: tilelight only states what it needs.
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
        .context("no adapter: install mesa-vulkan-drivers on a machine without a GPU driver")?;
    let features = tilelight::required_features() | (tilelight::optional_features() & adapter.features());
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("host device"),
        required_features: features,
        required_limits: tilelight::required_limits().using_resolution(adapter.limits()),
        ..Default::default()
    }))?;
    println!("host adapter: {}", tilelight::gpu::context::describe(&adapter.get_info()));

    let mut scene = builtin::lab();
    let mut renderer = Renderer::new(&device, &queue, RenderSettings::default())?;
    renderer.load_scene(&scene)?;

    let format = wgpu::TextureFormat::Bgra8UnormSrgb;
    let make_target = |w: u32, h: u32| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("host target"),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    };
    let mut texture = make_target(320, 180);
    let frames = 8;
    for frame in 0..frames {
        if frame == 4 {
            texture = make_target(480, 270); // the host's window was resized
        }
        if frame == 6 {
            scene.lights[1].on = false; // switched off, not removed
        }
        let a = 0.15 * frame as f64;
        scene.camera.eye = glam::DVec3::new(11.5 * a.sin(), 6.0, 11.5 * a.cos());
        let view = texture.create_view(&Default::default());
        let info = renderer.render(&scene, &RenderTarget::from_view(&view))?;
        let times = renderer.read_pass_times()?;
        println!(
            "frame {frame}: {}×{}, {} + {} lights, GPU {}",
            texture.width(),
            texture.height(),
            info.directional_lights,
            info.local_lights,
            times.map_or("n/a".into(), |t| format!("{:.2} ms", t.total_ms()))
        );
    }
    let stats = renderer.stats();
    println!(
        "{} frames, {} pipelines created, {} bind groups created, {} target sizes",
        stats.frames, stats.pipelines_created, stats.bind_groups_created, stats.target_resizes
    );
    let out = std::env::args().nth(1).unwrap_or_else(|| "host.png".into());
    let bytes = tilelight::gpu::readback::read_texture(&device, &queue, &texture, 4)?;
    let mut img = image::RgbaImage::from_raw(texture.width(), texture.height(), bytes).context("size")?;
    for p in img.pixels_mut() {
        p.0.swap(0, 2); // BGRA → RGBA
    }
    img.save(&out)?;
    println!("wrote {out}");
    Ok(())
}
