//! A host that owns its device, queue and target, driving tilelight as an
//! engine module for several frames: camera orbit, a light switched off,
//! a resize, an sRGB swapchain-like target. Every frame it records
//! tilelight and a pass of its own (a UI-like strip copied over the top rows)
//! into one encoder and submits once; it never waits for the GPU between
//! frames and reads nothing back until the end. Writes the last frame to PNG.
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
    println!("host adapter: {}", tilelight::low_level::gpu::context::describe(&adapter.get_info()));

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
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        })
    };
    // The host's own pass: a strip it clears to its UI colour, copied over the frame's top rows.
    let strip = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("host UI strip"),
        size: wgpu::Extent3d { width: 320, height: 6, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let strip_view = strip.create_view(&Default::default());
    let mut texture = make_target(320, 180);
    let frames = 8;
    let start = std::time::Instant::now();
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
        let target = RenderTarget::from_view(&view);
        let t0 = std::time::Instant::now();
        let info = renderer.prepare(&scene, &target)?;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("host frame") });
        renderer.encode(&mut encoder, &target)?;
        drop(encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("host UI pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &strip_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::WHITE), store: wgpu::StoreOp::Store },
            })],
            ..Default::default()
        }));
        encoder.copy_texture_to_texture(strip.as_image_copy(), texture.as_image_copy(), strip.size());
        let in_tilelight = t0.elapsed();
        queue.submit([encoder.finish()]);
        println!(
            "frame {frame}: {}×{}, {} + {} lights, {:.2} ms from prepare to the end of encode (the host's submit after it)",
            texture.width(),
            texture.height(),
            info.directional_lights,
            info.local_lights,
            in_tilelight.as_secs_f64() * 1e3
        );
    }
    println!("{frames} frames recorded and submitted in {:.1} ms, no waits", start.elapsed().as_secs_f64() * 1e3);
    // Only now does the host read anything back (this waits for the GPU).
    let times = renderer.read_pass_times()?;
    println!("last frame GPU {}", times.map_or("n/a".into(), |t| format!("{:.2} ms", t.total_ms())));
    let stats = renderer.stats();
    println!(
        "{} frames, {} pipelines created, {} bind groups created, {} target sizes",
        stats.frames, stats.pipelines_created, stats.bind_groups_created, stats.target_resizes
    );
    let out = std::env::args().nth(1).unwrap_or_else(|| "host.png".into());
    if let Some(dir) = std::path::Path::new(&out).parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let img = tilelight::headless::read_rgba8(&device, &queue, &texture)?;
    img.save(&out)?;
    println!("wrote {out}");
    Ok(())
}
