//! A host that owns its device, queue and targets, driving tilelight as an
//! engine module for several frames: two eyes side by side from its own
//! view and projection matrices (an asymmetric frustum each, a TAA sub-pixel
//! jitter every frame), the depth handed back into its depth texture, a
//! marker of its own drawn after tilelight with depth testing (hidden where
//! the scene is nearer), a light switched off, a resize, an sRGB
//! swapchain-like target. Every frame goes into one encoder with one submit;
//! it never waits for the GPU between frames and reads nothing back until
//! the end. Writes the last frame to PNG.
//!
//!     cargo run --release --example host -- [out.png]

use anyhow::{Context, Result};
use glam::{DMat4, DVec3, DVec4};
use tilelight::{builtin, Camera, DepthConvention, RenderSettings, RenderTarget, Renderer};

const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Bgra8UnormSrgb;
const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// An eye's off-centre frustum (l, r, b, t at the near plane), standard depth (near 0, far 1).
fn frustum(l: f64, r: f64, b: f64, t: f64, n: f64, f: f64) -> DMat4 {
    DMat4::from_cols(
        DVec4::new(2.0 * n / (r - l), 0.0, 0.0, 0.0),
        DVec4::new(0.0, 2.0 * n / (t - b), 0.0, 0.0),
        DVec4::new((r + l) / (r - l), (t + b) / (t - b), f / (n - f), -1.0),
        DVec4::new(0.0, 0.0, n * f / (n - f), 0.0),
    )
}

/// The Halton sequence in base `b` (TAA's sub-pixel offsets).
fn halton(mut i: u64, b: u64) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// The host's marker: a yellow triangle at NDC depth `z` in each eye (instance 0 left, 1
/// right), depth-tested (LESS) against the depth tilelight handed back.
fn marker_pipeline(device: &wgpu::Device, z: f32) -> wgpu::RenderPipeline {
    let source = format!(
        "@vertex fn vs(@builtin(vertex_index) i: u32, @builtin(instance_index) eye: u32) -> @builtin(position) vec4<f32> {{
             let p = array(vec2<f32>(-0.35, -0.5), vec2<f32>(0.35, -0.5), vec2<f32>(0.0, 0.45));
             return vec4<f32>(p[i].x * 0.5 + select(-0.5, 0.5, eye == 1u), p[i].y, {z:.9}, 1.0);
         }}
         @fragment fn fs() -> @location(0) vec4<f32> {{ return vec4<f32>(1.0, 0.85, 0.1, 1.0); }}"
    );
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("host marker"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("host marker"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(FORMAT.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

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

    let make = |w: u32, h: u32, format: wgpu::TextureFormat| {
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
    let (near, far) = (0.1, 100.0);
    let t = near * 0.4f64.tan();
    // The marker at view depth 11.5 (the orbit's centre), in the eyes' standard depth.
    let marker_z = {
        let c = frustum(-t, t, -t, t, near, far) * DVec4::new(0.0, 0.0, -11.5, 1.0);
        (c.z / c.w) as f32
    };
    let marker = marker_pipeline(&device, marker_z);
    let (mut colour, mut depth) = (make(480, 180, FORMAT), make(480, 180, DEPTH));
    let frames = 8;
    let start = std::time::Instant::now();
    for frame in 0..frames {
        if frame == 4 {
            // The host's window was resized.
            (colour, depth) = (make(640, 240, FORMAT), make(640, 240, DEPTH));
        }
        if frame == 6 {
            scene.lights[1].on = false; // switched off, not removed
        }
        let (w, h) = (colour.width() / 2, colour.height());
        let colour_view = colour.create_view(&Default::default());
        let depth_view = depth.create_view(&Default::default());
        let target = |k: u32| RenderTarget::from_view(&colour_view).viewport(k * w, 0, w, h).with_depth(&depth_view);
        if frame == 0 || frame == 4 {
            // Compiles the frame's pipelines and makes its targets now, not inside a frame.
            renderer.prepare_pipelines(&scene, &target(0))?;
        }
        // The head orbits; each eye is 6.4 cm to its side with a frustum leaning inwards, jittered for TAA.
        let a = 0.15 * frame as f64;
        let head = Camera::look_at(
            DVec3::new(11.5 * a.sin(), 6.0, 11.5 * a.cos()),
            DVec3::ZERO,
            DVec3::Y,
            scene.camera.projection,
        );
        let (jx, jy) = (halton(frame + 1, 2) - 0.5, halton(frame + 1, 3) - 0.5);
        let jitter = DMat4::from_translation(DVec3::new(2.0 * jx / w as f64, 2.0 * jy / h as f64, 0.0));
        let aspect = w as f64 / h as f64;
        let t0 = std::time::Instant::now();
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("host frame") });
        let mut info = None;
        for (k, shift) in [(0u32, -0.032f64), (1, 0.032)] {
            let view = DMat4::from_translation(DVec3::new(-shift, 0.0, 0.0)) * head.view_matrix();
            let lean = shift * 0.3 * t;
            let proj = frustum(-t * aspect - lean, t * aspect - lean, -t, t, near, far);
            scene.camera = Camera::from_matrices(view, jitter * proj, DepthConvention::Standard);
            info = Some(renderer.prepare(&scene, &target(k))?);
            renderer.encode(&mut encoder, &target(k))?;
        }
        // The host's marker: hidden where the scene is nearer.
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("host marker pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &colour_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_pipeline(&marker);
            pass.draw(0..3, 0..2);
        }
        let in_tilelight = t0.elapsed();
        queue.submit([encoder.finish()]);
        let info = info.expect("two eyes");
        println!(
            "frame {frame}: two {w}×{h} eyes, {} + {} lights, {:.2} ms from the first prepare to the end of the host's pass \
             (its submit after it)",
            info.directional_lights,
            info.local_lights,
            in_tilelight.as_secs_f64() * 1e3
        );
    }
    println!("{frames} frames recorded and submitted in {:.1} ms, no waits", start.elapsed().as_secs_f64() * 1e3);
    // Only now does the host read anything back (this waits for the GPU).
    let times = renderer.read_pass_times()?;
    println!("last view GPU {}", times.map_or("n/a".into(), |t| format!("{:.2} ms", t.total_ms())));
    let stats = renderer.stats();
    println!(
        "{} views, {} pipelines created, {} bind groups created, {} target allocations",
        stats.frames, stats.pipelines_created, stats.bind_groups_created, stats.target_resizes
    );
    let out = std::env::args().nth(1).unwrap_or_else(|| "host.png".into());
    if let Some(dir) = std::path::Path::new(&out).parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let img = tilelight::headless::read_rgba8(&device, &queue, &colour)?;
    img.save(&out)?;
    println!("wrote {out}");
    Ok(())
}
