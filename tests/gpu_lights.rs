//! Lights written by a compute shader (src/light_set/gpu.rs): the frame equals
//! the frame of the same lights given through the CPU path (bit for bit
//! where the validation runs in f64, within the ε bound of the f64 reference
//! in f32), bad records are skipped or capped and counted as the CPU twin
//! says, and the count changes on the GPU with nothing from the CPU.

mod common;

use glam::DVec3;
use tilelight::builtin::{self, StressParams};
use tilelight::headless::Offscreen;
use tilelight::low_level::gpu::readback::read_buffer;
use tilelight::low_level::reference::{compare, shade_gbuffer};
use tilelight::scene::*;
use tilelight::settings::LightTransform;
use tilelight::{
    light_set::gpu::{classify, intensity_cap, record_light},
    GpuLightRecord, HdrImage, LightingMode, RenderSettings, Renderer, SkipReason, GPU_LIGHT_HEADER_BYTES,
    GPU_LIGHT_WGSL,
};

use common::{frame_cutoff, gpu};

const W: u32 = 96;
const H: u32 = 54;

/// The test's "particle system": `advance` moves the count on by `step`
/// (mod capacity + step) in a buffer of its own, `write` fills every record from
/// a hash of its index (stress-like lights: a quarter spots, range 1.5).
const WRITER: &str = r#"
struct Writer { count: u32, step: u32, capacity: u32, seed: u32 }
@group(0) @binding(0) var<storage, read_write> tl: TilelightLights;
@group(0) @binding(1) var<storage, read_write> state: Writer;

fn pcg(v: u32) -> u32 {
    let s = v * 747796405u + 2891336453u;
    let w = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return (w >> 22u) ^ w;
}

fn unit(h: u32) -> f32 {
    return f32(h >> 8u) / 16777216.0;
}

@compute @workgroup_size(1)
fn advance() {
    state.count = (state.count + state.step) % (state.capacity + state.step);
    tl.count = state.count;
}

@compute @workgroup_size(64)
fn write(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x + id.y * 65535u * 64u;
    if (i >= state.capacity) {
        return;
    }
    var h = pcg(i ^ state.seed);
    var r = array<f32, 8>();
    for (var k = 0u; k < 8u; k++) {
        h = pcg(h);
        r[k] = unit(h);
    }
    var l: TilelightLight;
    l.position = vec3<f32>(-20.0 + 40.0 * r[0], 0.15 + 1.35 * r[1], -20.0 + 40.0 * r[2]);
    let color = vec3<f32>(0.3 + r[3], 0.3 + r[4], 0.3 + r[5]);
    l.diffuse = color;
    l.specular = color;
    l.ambient = color * 0.01;
    l.c0 = 1.0;
    l.c1 = 0.0;
    l.c2 = 12.0 / (1.5 * 1.5);
    l.range = 1.5;
    if (r[6] < 0.25) {
        l.kind = 2u;
        l.direction = vec3<f32>(r[7] - 0.5, -1.0, 0.3 * r[6]);
        l.cos_inner = 0.82 + 0.15 * r[7];
        l.cos_outer = l.cos_inner - 0.03 - 0.17 * r[5];
        l.diffuse = color * 2.0;
        l.specular = color * 2.0;
    } else {
        l.kind = 1u;
    }
    tl.lights[i] = l;
}
"#;

struct Writer {
    _state: wgpu::Buffer,
    advance: wgpu::ComputePipeline,
    write: wgpu::ComputePipeline,
    group: wgpu::BindGroup,
    capacity: u32,
}

impl Writer {
    fn new(r: &Renderer, step: u32, seed: u32) -> Self {
        let device = r.device();
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("test light writer"),
            source: wgpu::ShaderSource::Wgsl(format!("{GPU_LIGHT_WGSL}\n{WRITER}").into()),
        });
        let entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: false },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("test light writer"),
            entries: &[entry(0), entry(1)],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("test light writer"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let (advance, write) = (pipeline("advance"), pipeline("write"));
        let capacity = r.gpu_light_capacity();
        let state = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("writer state"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        r.queue().write_buffer(&state, 0, bytemuck::cast_slice(&[0u32, step, capacity, seed]));
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: r.gpu_lights_buffer().unwrap().as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: state.as_entire_binding() },
            ],
        });
        Writer { _state: state, advance, write, group, capacity }
    }

    /// The host's own pass, recorded before tilelight's into the same encoder.
    fn record(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_bind_group(0, &self.group, &[]);
        pass.set_pipeline(&self.advance);
        pass.dispatch_workgroups(1, 1, 1);
        drop(pass);
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_bind_group(0, &self.group, &[]);
        pass.set_pipeline(&self.write);
        pass.dispatch_workgroups(self.capacity.div_ceil(64), 1, 1);
    }
}

fn settings_both() -> [RenderSettings; 2] {
    [RenderSettings::default(), RenderSettings { light_transform: LightTransform::F32Pairs, ..Default::default() }]
}

fn scene(cpu_lights: usize) -> Scene {
    builtin::stress(StressParams { lights: cpu_lights, radius: 1.5, ..Default::default() })
}

/// One frame: the writer's pass (if any), then tilelight's, in one encoder, one submit.
fn frame(r: &mut Renderer, scene: &Scene, writer: Option<&Writer>) -> HdrImage {
    let ctx = gpu();
    let t = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
    let target = t.target();
    r.prepare(scene, &target).expect("prepare");
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    if let Some(w) = writer {
        w.record(&mut encoder);
    }
    r.encode(&mut encoder, &target).expect("encode");
    ctx.queue.submit([encoder.finish()]);
    r.read_hdr().expect("hdr")
}

/// The records as the host's shader left them (count, records).
fn read_records(r: &Renderer) -> (u32, Vec<GpuLightRecord>) {
    let b = r.gpu_lights_buffer().unwrap();
    let bytes = read_buffer(r.device(), r.queue(), b, b.size()).unwrap();
    let count = u32::from_le_bytes(bytes[..4].try_into().unwrap());
    (count, bytemuck::pod_collect_to_vec(&bytes[GPU_LIGHT_HEADER_BYTES as usize..]))
}

/// The scene the CPU path gets for the same frame: the CPU lights, then the first
/// `count` records' lights (off and skipped ones as switched-off lights, so
/// every light keeps its index), capped as the GPU capped them.
fn cpu_twin(scene: &Scene, count: u32, records: &[GpuLightRecord], cap: f32) -> Scene {
    let eye = scene.camera.eye;
    let mut twin = scene.clone();
    for (i, rec) in records.iter().take(count as usize).enumerate() {
        let name = format!("gpu {i}");
        twin.lights.push(record_light(rec, &name, eye, cap).unwrap_or_else(|| {
            let mut off = Light::point(&name, DVec3::ZERO, DVec3::ZERO, Attenuation::NONE);
            off.on = false;
            off
        }));
    }
    twin
}

fn assert_bits_equal(name: &str, a: &HdrImage, b: &HdrImage) {
    assert_eq!(a.pixels.len(), b.pixels.len());
    let differ = a.pixels.iter().zip(&b.pixels).filter(|(x, y)| x.map(f32::to_bits) != y.map(f32::to_bits)).count();
    assert_eq!(differ, 0, "{name}: {differ} pixels differ from the CPU path's frame");
}

/// The frame against the f64 reference of `twin`'s lights, within the stated bound.
fn assert_within_bound(name: &str, r: &mut Renderer, twin_r: &Renderer, twin: &Scene, hdr: &HdrImage) {
    let settings = r.settings;
    let gbuffer = r.read_gbuffer().expect("gbuffer");
    let reference =
        shade_gbuffer(twin, twin_r.last_view_lights(), settings.specular, &gbuffer, frame_cutoff(r, &settings));
    let s = compare(&reference, hdr, twin.background);
    println!("{name}: {} px, max error/bound {:.3}", s.pixels, s.max_bound_ratio);
    assert_eq!(s.non_finite, 0, "{name}: non-finite pixels");
    assert!(s.pixels > 1000, "{name}: {} covered pixels", s.pixels);
    assert!(s.max_bound_ratio <= 1.0, "{name}: error/bound {:.3} at pixel {}", s.max_bound_ratio, s.worst_pixel);
}

#[test]
fn a_compute_shader_writes_ten_thousand_lights() {
    let ctx = gpu();
    for settings in settings_both() {
        let scene = scene(8);
        let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
        r.load_scene(&scene).unwrap();
        r.enable_gpu_lights(10_000).unwrap();
        let writer = Writer::new(&r, 10_000, 7);
        let hdr = frame(&mut r, &scene, Some(&writer));
        let name = if r.lights_are_f64() { "f64" } else { "f32" };
        let (count, records) = read_records(&r);
        assert_eq!(count, 10_000);
        let report = r.read_gpu_light_report().unwrap();
        assert_eq!((report.count, report.lit, report.skipped_total(), report.capped), (10_000, 10_000, 0, 0));

        let twin = cpu_twin(&scene, count, &records, f32::MAX);
        let mut cpu = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
        cpu.load_scene(&twin).unwrap();
        let cpu_hdr = frame(&mut cpu, &twin, None);
        assert_eq!(r.last_frame().unwrap().grid, cpu.last_frame().unwrap().grid);
        let (gpu_lights, gpu_cull) = r.read_light_records().unwrap();
        let (cpu_lights, cpu_cull) = cpu.read_light_records().unwrap();
        assert_eq!(gpu_cull.len(), 10_008);
        if r.lights_are_f64() {
            // The same records, bit for bit, so the same lists and the same sums in the same order.
            assert_eq!(gpu_lights, cpu_lights, "{name}: shading records");
            let bits =
                |c: &[tilelight::low_level::gpu::types::GpuCullLight]| -> Vec<u32> { bytemuck::cast_slice(c).to_vec() };
            assert_eq!(bits(&gpu_cull), bits(&cpu_cull), "{name}: culling records");
            assert_bits_equal(name, &hdr, &cpu_hdr);
        } else {
            // Never tighter than the CPU's: binning keeps every light of the exact set.
            for (i, (g, c)) in gpu_cull.iter().zip(&cpu_cull).enumerate() {
                assert!(g.radius >= c.radius && g.ambient_radius >= c.ambient_radius, "{name}: light {i} radius");
                assert!(g.cos_outer <= c.cos_outer && g.sin_outer >= c.sin_outer, "{name}: light {i} cone");
            }
        }
        assert_within_bound(name, &mut r, &cpu, &twin, &hdr);

        // Brute force over the same places (the records stay where the shader wrote them): the f64
        // reference with no cutoff.
        r.settings.lighting = LightingMode::BruteForce;
        let brute = frame(&mut r, &scene, None);
        assert_within_bound(&format!("{name} brute force"), &mut r, &cpu, &twin, &brute);
    }
}

fn record(kind: u32, position: [f32; 3], diffuse: f32) -> GpuLightRecord {
    GpuLightRecord {
        position,
        kind,
        direction: [0.1, -1.0, 0.0],
        range: 3.0,
        ambient: [0.01; 3],
        c0: 1.0,
        c2: 1.0,
        diffuse: [diffuse; 3],
        specular: [diffuse; 3],
        cos_inner: 0.9,
        cos_outer: 0.8,
        ..Default::default()
    }
}

#[test]
fn bad_records_are_skipped_capped_and_counted() {
    let ctx = gpu();
    let scene = scene(4);
    let eye = scene.camera.eye;
    let mut recs = vec![
        record(1, [0.0, 1.0, 0.0], 1.0),
        record(2, [2.0, 1.0, 1.0], 2.0),
        record(1, [f32::NAN, 1.0, 0.0], 1.0),
        record(1, [1.0, 1.0, 1.0], 1.0),
        record(1, [-1.0, 1.0, 2.0], 1.0),
        record(1, [3.0, 1.0, -2.0], 1.0),
        record(1, [1e30, 1.0, 0.0], 1.0),
        record(9, [0.0, 1.0, 0.0], 1.0),
        record(2, [0.0, 1.0, 3.0], 1.0),
        record(2, [1.0, 1.0, 3.0], 1.0),
        record(0, [f32::NAN; 3], 1.0),
        record(1, [-3.0, 0.5, -3.0], 1e38),
        record(1, [4.0, 1.0, 4.0], 1.0),
    ];
    recs[3].range = -2.0;
    recs[4].specular[1] = f32::INFINITY;
    recs[5].c1 = -0.5;
    recs[8].direction = [0.0; 3];
    recs[9].cos_outer = 0.95;
    // Past the count: never read, whatever it holds.
    recs[12].diffuse = [f32::NAN; 3];
    let count = 12u32;
    let mut bytes = vec![0u8; GPU_LIGHT_HEADER_BYTES as usize];
    bytes[..4].copy_from_slice(&count.to_le_bytes());
    bytes.extend_from_slice(bytemuck::cast_slice(&recs));

    for settings in settings_both() {
        for lighting in [LightingMode::Tiled, LightingMode::BruteForce] {
            let settings = RenderSettings { lighting, ..settings };
            let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
            r.load_scene(&scene).unwrap();
            r.enable_gpu_lights(recs.len() as u32).unwrap();
            ctx.queue.write_buffer(r.gpu_lights_buffer().unwrap(), 0, &bytes);
            let hdr = frame(&mut r, &scene, None);
            let name = format!("{} {lighting:?}", if r.lights_are_f64() { "f64" } else { "f32" });
            assert!(hdr.pixels.iter().flatten().all(|v| v.is_finite()), "{name}: a non-finite pixel");
            let report = r.read_gpu_light_report().unwrap();
            // The CPU twin's verdicts, counted.
            let mut expect = [0u32; 7];
            for rec in recs.iter().take(count as usize).filter(|r| r.kind != 0) {
                if let Err(reason) = classify(rec, eye) {
                    expect[reason as usize] += 1;
                }
            }
            assert_eq!(report.skipped, expect, "{name}: skipped per rule");
            // The NaN position and the Inf intensity; one record for each other rule.
            assert_eq!(report.skipped_for(SkipReason::NonFinite), 2, "{name}");
            for reason in &SkipReason::ALL[1..] {
                assert_eq!(report.skipped_for(*reason), 1, "{name}: one record breaks {reason:?}");
            }
            assert_eq!((report.count, report.lit, report.off, report.capped), (12, 3, 1, 1), "{name}: {report:?}");

            // The CPU path with the lights the GPU let through, the huge one capped.
            let cap = report.cap;
            // The CPU lights' bound is small: the cap is about the budget over 13 lights and K_a + K_d + K_s.
            let k = [0.8, 0.8, 0.6];
            assert!(cap <= intensity_cap(0.0, 13, k) && cap > intensity_cap(1e30, 13, k) / 2.0, "{name}: cap {cap:e}");
            let twin = cpu_twin(&scene, count, &recs, cap);
            let mut cpu = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
            cpu.load_scene(&twin).unwrap();
            let cpu_hdr = frame(&mut cpu, &twin, None);
            if r.lights_are_f64() {
                assert_bits_equal(&name, &hdr, &cpu_hdr);
            }
            assert_within_bound(&name, &mut r, &cpu, &twin, &hdr);
        }
    }
}

#[test]
fn the_count_changes_on_the_gpu_with_nothing_from_the_cpu() {
    let ctx = gpu();
    let scene = scene(8);
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&scene).unwrap();
    r.enable_gpu_lights(300).unwrap();
    r.keep_lights = false;
    let writer = Writer::new(&r, 100, 3);
    let mut uploads = Vec::new();
    let mut twin_r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    twin_r.load_scene(&scene).unwrap();
    // Counts 100, 200, 300, 0, 100: the writer's own buffer moves them on.
    for (f, want) in [100u32, 200, 300, 0, 100].into_iter().enumerate() {
        let hdr = frame(&mut r, &scene, Some(&writer));
        uploads.push(r.last_timing().upload_bytes);
        let (count, records) = read_records(&r);
        assert_eq!(count, want, "frame {f}");
        let report = r.read_gpu_light_report().unwrap();
        assert_eq!((report.count, report.lit), (want, want), "frame {f}: {report:?}");
        let twin = cpu_twin(&scene, count, &records, f32::MAX);
        let cpu_hdr = frame(&mut twin_r, &twin, None);
        assert_within_bound(&format!("frame {f}"), &mut r, &twin_r, &twin, &hdr);
        if r.lights_are_f64() && count == 300 {
            assert_bits_equal(&format!("frame {f}"), &hdr, &cpu_hdr);
        }
    }
    // The CPU did the same work every frame after the first: N never reached it.
    assert!(uploads[1..].iter().all(|&u| u == uploads[1]), "uploads per frame: {uploads:?}");
    // And the report came back without a wait too.
    let _ = ctx.device.poll(wgpu::PollType::wait_indefinitely());
    assert!(r.gpu_light_report().is_some_and(|rep| rep.frame >= 1));
}

/// The f32 validation against the CPU path on the hard shapes: cones from 90° to a
/// hair, attenuations that overflow c1² + 4·c2·q or make the root tiny, ranges that cut
/// it. Every culling record is at least the CPU's (radius, ambient radius, cone).
#[test]
fn f32_radii_and_cones_are_never_tighter_than_the_cpus() {
    let ctx = gpu();
    let scene = scene(0);
    let mut recs = Vec::new();
    for (k, cos_outer) in [0.0f32, 1e-6, 1e-4, 0.01, 0.3, 0.7, 0.999, 0.99999, 1.0].into_iter().enumerate() {
        let mut r = record(2, [-6.0 + 1.5 * k as f32, 1.0, 0.0], 1.0);
        r.cos_outer = cos_outer;
        r.cos_inner = (cos_outer + 0.001).min(1.0);
        recs.push(r);
    }
    for (k, (c0, c1, c2, range)) in [
        (1.0f32, 0.0f32, 1.0f32, 0.0f32),
        (1.0, 3e19, 1e-3, 0.0),
        (0.0, 1e30, 0.0, 0.0),
        (0.5, 0.0, 1e-30, 5.0),
        (1.0, 1e-20, 1e20, 0.0),
        (0.0, 0.0, 0.0, 2.0),
        (2.0, 0.0, 1.0, 0.0),
    ]
    .into_iter()
    .enumerate()
    {
        let mut r = record(1, [-5.0 + 1.5 * k as f32, 0.8, 3.0], 1.0);
        (r.c0, r.c1, r.c2, r.range) = (c0, c1, c2, range);
        recs.push(r);
    }
    let settings = RenderSettings { light_transform: LightTransform::F32Pairs, ..Default::default() };
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
    r.load_scene(&scene).unwrap();
    r.enable_gpu_lights(recs.len() as u32).unwrap();
    let mut bytes = vec![0u8; GPU_LIGHT_HEADER_BYTES as usize];
    bytes[..4].copy_from_slice(&(recs.len() as u32).to_le_bytes());
    bytes.extend_from_slice(bytemuck::cast_slice(&recs));
    ctx.queue.write_buffer(r.gpu_lights_buffer().unwrap(), 0, &bytes);
    let hdr = frame(&mut r, &scene, None);
    assert!(hdr.pixels.iter().flatten().all(|v| v.is_finite()));
    assert_eq!(r.read_gpu_light_report().unwrap().lit, recs.len() as u32);
    let twin = cpu_twin(&scene, recs.len() as u32, &recs, f32::MAX);
    let mut cpu = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
    cpu.load_scene(&twin).unwrap();
    frame(&mut cpu, &twin, None);
    let (_, gpu_cull) = r.read_light_records().unwrap();
    let (_, cpu_cull) = cpu.read_light_records().unwrap();
    assert_eq!(gpu_cull.len(), cpu_cull.len());
    for (i, (g, c)) in gpu_cull.iter().zip(&cpu_cull).enumerate() {
        assert!(g.radius >= c.radius, "record {i}: radius {} < the CPU's {}", g.radius, c.radius);
        assert!(g.ambient_radius >= c.ambient_radius, "record {i}: ambient radius");
        assert!(g.cos_outer <= c.cos_outer, "record {i}: cone cos {} > the CPU's {}", g.cos_outer, c.cos_outer);
        assert!(g.sin_outer >= c.sin_outer, "record {i}: cone sin {} < the CPU's {}", g.sin_outer, c.sin_outer);
    }
}
