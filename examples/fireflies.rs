//! 10,000 fireflies moved by the host's own compute shader every frame and lit
//! by tilelight with no CPU round trip: the shader writes the light records
//! (and their count) straight into the renderer's GPU-written light buffer,
//! in the same encoder as tilelight's passes; the CPU uploads one float (the
//! time) a frame, whatever the number of fireflies. A dim moon is a CPU light
//! beside them. Fireflies blink: a dark one is written as kind 0 (off), not
//! skipped. Writes the last frame to PNG and prints the validation report.
//!
//!     cargo run --release --example fireflies -- [out.png] [--frames N] [--width W --height H]

use anyhow::{Context, Result};
use glam::DVec3;
use tilelight::{builtin, headless::Offscreen, Light, RenderSettings, Renderer, GPU_LIGHT_WGSL};

const FIREFLIES: u32 = 10_000;

/// The host's particle system: each firefly wanders on a loop of its own above
/// the floor, and glows (a warm green, range 0.6) except while it blinks.
const SHADER: &str = r#"
struct Sim { time: f32, count: u32, _pad0: u32, _pad1: u32 }
@group(0) @binding(0) var<storage, read_write> tl: TilelightLights;
@group(0) @binding(1) var<uniform> sim: Sim;

fn hash(v: u32) -> f32 {
    var s = v * 747796405u + 2891336453u;
    s = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return f32(((s >> 22u) ^ s) >> 8u) / 16777216.0;
}

@compute @workgroup_size(64)
fn fly(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (i == 0u) {
        tl.count = sim.count;
    }
    if (i >= sim.count) {
        return;
    }
    let home = vec3<f32>(-18.0 + 36.0 * hash(3u * i), 0.15 + 0.6 * hash(3u * i + 1u), -18.0 + 36.0 * hash(3u * i + 2u));
    let speed = 0.3 + 0.7 * hash(i ^ 0x5bd1e995u);
    let phase = 6.2831853 * hash(i ^ 0x68e31da4u);
    let t = sim.time * speed + phase;
    var l: TilelightLight;
    l.position = home + vec3<f32>(1.5 * sin(t), 0.25 * sin(2.3 * t), 1.5 * cos(0.7 * t));
    // A blink: dark for a tenth of each cycle.
    let glow = fract(0.5 * t / 3.14159265);
    l.kind = select(1u, 0u, glow < 0.1);
    let warm = vec3<f32>(0.55 + 0.3 * hash(i ^ 0x1b873593u), 1.0, 0.25);
    l.diffuse = warm * (0.35 + 0.25 * sin(5.0 * t));
    l.specular = l.diffuse;
    l.ambient = l.diffuse * 0.02;
    l.c0 = 1.0;
    l.c2 = 12.0 / (0.6 * 0.6);
    l.range = 0.6;
    tl.lights[i] = l;
}
"#;

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1).cloned())
}

fn main() -> Result<()> {
    let frames: u32 = arg("--frames").map_or(Ok(24), |v| v.parse()).context("--frames")?;
    let width: u32 = arg("--width").map_or(Ok(640), |v| v.parse()).context("--width")?;
    let height: u32 = arg("--height").map_or(Ok(360), |v| v.parse()).context("--height")?;
    let out = std::env::args().nth(1).filter(|a| !a.starts_with("--")).unwrap_or_else(|| "fireflies.png".into());

    let ctx = tilelight::GpuContext::new(&tilelight::AdapterRequest::from_env())?;
    println!("adapter: {}", ctx.adapter_name());
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut scene = builtin::stress(builtin::StressParams { lights: 0, ..Default::default() });
    scene.ambient = DVec3::splat(0.005);
    let moon = DVec3::new(0.05, 0.06, 0.1);
    scene.lights.push(Light::directional("moon", DVec3::new(0.3, -1.0, 0.5), DVec3::ZERO, moon, moon * 0.5));
    let mut renderer = Renderer::new(device, queue, RenderSettings::default())?;
    renderer.load_scene(&scene)?;
    renderer.enable_gpu_lights(FIREFLIES)?;

    // The host's pipeline, bound to tilelight's buffer: its WGSL starts with tilelight's record layout.
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("fireflies"),
        source: wgpu::ShaderSource::Wgsl(format!("{GPU_LIGHT_WGSL}\n{SHADER}").into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("fireflies"),
        layout: None,
        module: &module,
        entry_point: Some("fly"),
        compilation_options: Default::default(),
        cache: None,
    });
    let sim = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("firefly clock"),
        size: 16,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("fireflies"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: renderer.gpu_lights_buffer().expect("enabled").as_entire_binding(),
            },
            wgpu::BindGroupEntry { binding: 1, resource: sim.as_entire_binding() },
        ],
    });

    let target = Offscreen::new(device, width, height, wgpu::TextureFormat::Rgba8UnormSrgb);
    renderer.prepare_pipelines(&scene, &target.target())?;
    let start = std::time::Instant::now();
    for frame in 0..frames {
        let time = frame as f32 / 24.0;
        queue.write_buffer(&sim, 0, bytemuck::cast_slice(&[time.to_bits(), FIREFLIES, 0, 0]));
        renderer.prepare(&scene, &target.target())?;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        {
            let mut pass = encoder
                .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("fireflies"), ..Default::default() });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(FIREFLIES.div_ceil(64), 1, 1);
        }
        renderer.encode(&mut encoder, &target.target())?;
        queue.submit([encoder.finish()]);
        let timing = renderer.last_timing();
        // Never waits: the newest report that has come back, a frame or more late.
        let report = renderer.gpu_light_report();
        println!(
            "frame {frame}: CPU {:.2} ms, {} bytes uploaded; report of frame {}",
            timing.cpu.as_secs_f64() * 1e3,
            timing.upload_bytes,
            report.map_or("none yet".into(), |r| format!("{}: {} lit, {} dark", r.frame, r.lit, r.off))
        );
    }
    println!("{frames} frames submitted in {:.1} s", start.elapsed().as_secs_f64());
    // Only now does the host wait for the GPU.
    let report = renderer.read_gpu_light_report()?;
    println!(
        "last frame: {} fireflies written, {} lit, {} dark, {} skipped, {} capped",
        report.count,
        report.lit,
        report.off,
        report.skipped_total(),
        report.capped
    );
    if let Some(t) = renderer.read_pass_times()? {
        println!(
            "GPU: validation {:.2} ms, transform {:.2} ms, binning {:.2} ms, lighting {:.2} ms, frame {:.2} ms",
            t.gpu_lights_ms,
            t.transform_ms,
            t.binning_ms,
            t.lighting_ms,
            t.total_ms()
        );
    }
    anyhow::ensure!(report.skipped_total() == 0, "the fireflies' records should all be valid");
    if let Some(dir) = std::path::Path::new(&out).parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    target.read_rgba8(device, queue)?.save(&out)?;
    println!("wrote {out}");
    Ok(())
}
