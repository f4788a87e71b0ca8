//! The engine-module contract: the host's device, queue and view, frame
//! after frame, with no pipeline creation per frame, resizes, several target
//! formats, and errors instead of panics.

mod common;

use common::gpu;
use glam::DVec3;
use tilelight::headless::Offscreen;
use tilelight::{builtin, Error, RenderSettings, RenderTarget, Renderer};

fn renderer() -> Renderer {
    let ctx = gpu();
    Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap()
}

#[test]
fn frames_reuse_pipelines_and_buffers() {
    let ctx = gpu();
    let mut scene = builtin::lab();
    let mut r = renderer();
    r.load_scene(&scene).unwrap();
    let target = Offscreen::new(&ctx.device, 64, 36, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &target.target()).unwrap();
    let after_first = r.stats();
    let mut images = Vec::new();
    for frame in 0..5 {
        scene.camera.eye.x = frame as f64 * 0.3;
        if let tilelight::LightKind::Point { position, .. } = &mut scene.lights[1].kind {
            position.y = 0.5 + 0.1 * frame as f64;
        }
        r.render(&scene, &target.target()).unwrap();
        images.push(target.read_rgba8(&ctx.device, &ctx.queue).unwrap());
    }
    let s = r.stats();
    assert_eq!(s.frames, 6);
    assert_eq!(s.pipelines_created, after_first.pipelines_created, "frames created pipelines");
    assert_eq!(s.bind_groups_created, after_first.bind_groups_created, "frames created bind groups");
    assert_eq!(s.target_resizes, 1);
    assert_ne!(images[0], images[4], "camera and light updates must show");
}

#[test]
fn resize_and_formats() {
    let ctx = gpu();
    let scene = builtin::lab();
    let mut r = renderer();
    r.load_scene(&scene).unwrap();
    for (w, h) in [(1, 1), (17, 9), (64, 36), (17, 9)] {
        let t = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
        r.render(&scene, &t.target()).unwrap();
        let hdr = r.read_hdr().unwrap();
        assert_eq!((hdr.width, hdr.height), (w, h));
        assert!(hdr.pixels.iter().all(|p| p.iter().all(|c| c.is_finite())));
    }
    // gpu::target::target_capacity: 1×1 exactly, then 17×9 gets 64×64 (headroom), which every later size fits.
    assert_eq!(r.stats().target_resizes, 2);

    // The same frame in an sRGB, a linear unorm (shader-encoded sRGB) and a
    // BGRA target gives the same 8-bit values, ±1 for rounding.
    let srgb = Offscreen::new(&ctx.device, 48, 27, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &srgb.target()).unwrap();
    let a = srgb.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    for format in [wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureFormat::Bgra8UnormSrgb] {
        let t = Offscreen::new(&ctx.device, 48, 27, format);
        r.render(&scene, &t.target()).unwrap();
        let b = t.read_rgba8(&ctx.device, &ctx.queue).unwrap();
        let max = a.as_raw().iter().zip(b.as_raw()).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
        assert!(max <= 1, "{format:?} differs from Rgba8UnormSrgb by {max}");
    }
    // A float target takes linear tonemapped values: compare with the CPU mirror.
    let f = Offscreen::new(&ctx.device, 48, 27, wgpu::TextureFormat::Rgba16Float);
    r.render(&scene, &f.target()).unwrap();
    let hdr = r.read_hdr().unwrap();
    let bytes = tilelight::low_level::gpu::readback::read_texture(&ctx.device, &ctx.queue, &f.texture, 8).unwrap();
    let halves: Vec<u16> = bytemuck::pod_collect_to_vec(&bytes);
    for (i, px) in hdr.pixels.iter().enumerate().step_by(37) {
        let want = tilelight::Tonemap::Aces.apply(px[0] as f64);
        let got = half_to_f32(halves[i * 4]) as f64;
        assert!((want - got).abs() < 2e-3, "pixel {i}: float target {got} vs tonemap {want}");
    }
}

fn half_to_f32(h: u16) -> f32 {
    let s = if h >> 15 == 1 { -1.0 } else { 1.0 };
    let e = ((h >> 10) & 0x1f) as i32;
    let m = (h & 0x3ff) as f32;
    match e {
        0 => s * m * 2f32.powi(-24),
        31 => f32::NAN,
        _ => s * (1.0 + m / 1024.0) * 2f32.powi(e - 15),
    }
}

#[test]
fn same_frame_twice_is_bit_identical() {
    let ctx = gpu();
    let scene = builtin::stress(builtin::StressParams { lights: 200, ..Default::default() });
    let mut r = renderer();
    r.load_scene(&scene).unwrap();
    let t = Offscreen::new(&ctx.device, 80, 45, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &t.target()).unwrap();
    let a = r.read_hdr().unwrap();
    r.render(&scene, &t.target()).unwrap();
    let b = r.read_hdr().unwrap();
    let bits = |h: &tilelight::HdrImage| h.pixels.iter().flat_map(|p| p.map(f32::to_bits)).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
}

/// Every key the scene can derive, tiled and brute force, each against the
/// general pipeline of the same lighting mode. Light kinds compiled out leave
/// the arithmetic as it was: bit-identical. A specular or per-light ambient
/// term compiled out is an exact zero in the general variant, but the shader
/// compiler then fuses the remaining multiply-adds differently (measured: one
/// ulp, 2.3e-7 relative, on llvmpipe): within 1e-5 relative.
#[test]
fn specialized_pipelines_equal_the_general_one() {
    let ctx = gpu();
    let mut variants = Vec::new();
    let full = builtin::lab();
    let mut none = full.clone();
    none.lights.clear();
    let mut dir_only = full.clone();
    dir_only.lights.retain(|l| l.kind_name() == "directional");
    let mut points = full.clone();
    points.lights.retain(|l| l.kind_name() == "point");
    let mut spots = full.clone();
    spots.lights.retain(|l| l.kind_name() == "spot");
    let mut local = full.clone();
    local.lights.retain(|l| l.kind_name() != "directional");
    let mut matte = full.clone();
    for m in &mut matte.materials {
        m.specular = DVec3::ZERO;
    }
    let mut no_light_ambient = full.clone();
    for l in &mut no_light_ambient.lights {
        l.ambient = DVec3::ZERO;
    }
    let mut matte_points = points.clone();
    matte_points.materials = matte.materials.clone();
    for l in &mut matte_points.lights {
        l.ambient = DVec3::ZERO;
    }
    // (name, scene, relative tolerance)
    let scenes = [
        ("none", none, 0.0),
        ("directional", dir_only, 0.0),
        ("points", points, 0.0),
        ("spots", spots, 0.0),
        ("local", local, 0.0),
        ("no specular", matte, 1e-5),
        ("no light ambient", no_light_ambient, 1e-5),
        ("matte points, no light ambient", matte_points, 1e-5),
        ("all", full, 0.0),
    ];
    for lighting in [tilelight::LightingMode::Tiled, tilelight::LightingMode::BruteForce] {
        for (name, scene, tolerance) in &scenes {
            let mut hdrs = Vec::new();
            for general in [false, true] {
                let settings = RenderSettings { general_pipeline: general, lighting, ..Default::default() };
                let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
                r.load_scene(scene).unwrap();
                let t = Offscreen::new(&ctx.device, 64, 36, wgpu::TextureFormat::Rgba8UnormSrgb);
                let info = r.render(scene, &t.target()).unwrap();
                if !general {
                    variants.push(info.key);
                } else {
                    assert!(info.key.has_specular && info.key.has_light_ambient && info.key.has_spot);
                }
                hdrs.push(r.read_hdr().unwrap().pixels);
            }
            let differing = hdrs[0].iter().zip(&hdrs[1]).filter(|(a, b)| a != b).count();
            let worst = hdrs[0]
                .iter()
                .zip(&hdrs[1])
                .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs() as f64 / (b[c].abs() as f64).max(1e-30)))
                .fold(0.0f64, f64::max);
            println!("{name} ({lighting:?}): {differing} pixels differ, max relative {worst:.2e}");
            assert!(
                worst <= *tolerance,
                "{name} ({lighting:?}): {differing} pixels of the specialized output differ from the general \
                 pipeline's (max relative {worst:.2e}, allowed {tolerance:.0e})"
            );
        }
    }
    let n = variants.len();
    variants.sort_by_key(|k| format!("{k:?}"));
    variants.dedup();
    // Scenes without point/spot lights run no binning, so tiled and brute force share their variants.
    assert_eq!(variants.len(), n - 2, "each scene gets its own variant: {variants:?}");
}

#[test]
fn switched_off_light_equals_removed_light() {
    let ctx = gpu();
    let mut off = builtin::lab();
    off.lights[3].on = false;
    let mut removed = builtin::lab();
    removed.lights.remove(3);
    let mut out = Vec::new();
    for scene in [&off, &removed] {
        let mut r = renderer();
        r.load_scene(scene).unwrap();
        let t = Offscreen::new(&ctx.device, 64, 36, wgpu::TextureFormat::Rgba8UnormSrgb);
        r.render(scene, &t.target()).unwrap();
        out.push(r.read_hdr().unwrap().pixels);
    }
    assert_eq!(out[0], out[1]);
}

/// Directional and switched-off lights among 40,000: the frame must equal a
/// compact scene's (the off lights removed, the directional ones last), with
/// or without the f64 lights kept, and with the same lights fed by handles
/// (empty slots where the gaps are); the first bad light must be named as
/// `Scene::validate_frame` names it, and the renderer keep what it had.
#[test]
fn gaps_and_handles_equal_a_compact_scene() {
    let ctx = gpu();
    let mut gaps = builtin::stress(builtin::StressParams { lights: 40_000, radius: 0.6, ..Default::default() });
    for (i, l) in gaps.lights.iter_mut().enumerate() {
        l.on = i % 5 != 2;
    }
    for at in [7, 19_999, 20_001, 39_000] {
        let sun = tilelight::Light::directional(
            "sun",
            DVec3::new(0.2, -1.0, 0.1),
            DVec3::splat(0.01),
            DVec3::splat(0.05),
            DVec3::ZERO,
        );
        gaps.lights.insert(at, sun);
    }
    let mut compact = gaps.clone();
    compact.lights.retain(|l| l.on);
    let (local, directional): (Vec<_>, Vec<_>) =
        compact.lights.drain(..).partition(|l| !matches!(l.kind, tilelight::LightKind::Directional { .. }));
    compact.lights = local.into_iter().chain(directional).collect();
    let t = Offscreen::new(&ctx.device, 64, 36, wgpu::TextureFormat::Rgba8UnormSrgb);
    let mut frames = Vec::new();
    for (scene, handles, keep) in
        [(&compact, false, true), (&gaps, false, true), (&gaps, false, false), (&gaps, true, true)]
    {
        let mut r = renderer();
        r.keep_lights = keep;
        r.load_scene(scene).unwrap();
        let mut fed = scene.clone();
        let mut ids = Vec::new();
        if handles {
            // The same lights by handles, in slot order: the scene's order with its gaps left empty.
            ids = fed.lights.drain(..).map(|l| r.lights_mut().add(l).unwrap()).collect();
        }
        let info = r.render(&fed, &t.target()).unwrap();
        assert_eq!(info.local_lights, 32_000);
        assert_eq!(info.directional_lights, 4);
        // One f64 light per place: with handles the switched-off lights' and the suns' slots stay, empty.
        let places = if handles { scene.lights.len() } else { 32_000 };
        assert_eq!(r.last_view_lights().local.len(), if keep { places } else { 0 });
        frames.push(r.read_hdr().unwrap().pixels);
        // A bad light after good frames: the same error as validation alone, and nothing changed.
        let mut bad = scene.clone();
        bad.lights[30_123].diffuse.y = f64::NAN;
        let want = Error::from(bad.validate_frame().unwrap_err()).to_string();
        if handles {
            let e = r.lights_mut().update(ids[30_123], bad.lights[30_123].clone()).unwrap_err();
            assert_eq!(Error::from(e).to_string(), want);
            assert_eq!(r.lights().get(ids[30_123]), Some(&scene.lights[30_123]));
        } else {
            let e = r.render(&bad, &t.target()).unwrap_err();
            assert_eq!(e.to_string(), want);
            assert!(r.last_frame().is_none());
        }
    }
    for (k, f) in frames.iter().enumerate().skip(1) {
        assert!(f == &frames[0], "frame {k} differs from the compact scene's");
    }
}

/// A 32×18 texture with exactly the given usage (Offscreen always adds RENDER_ATTACHMENT).
fn texture(format: wgpu::TextureFormat, usage: wgpu::TextureUsages) -> wgpu::Texture {
    gpu().device.create_texture(&wgpu::TextureDescriptor {
        label: Some("test texture"),
        size: wgpu::Extent3d { width: 32, height: 18, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

#[test]
fn errors_not_panics() {
    let ctx = gpu();
    let mut scene = builtin::lab();
    let mut r = renderer();
    let t = Offscreen::new(&ctx.device, 32, 18, wgpu::TextureFormat::Rgba8UnormSrgb);
    // Not loaded yet.
    assert!(matches!(r.render(&scene, &t.target()), Err(Error::GeometryNotLoaded(_))));
    r.load_scene(&scene).unwrap();
    // Invalid scene: nothing rendered, the error names the light and field.
    scene.lights[2].diffuse = DVec3::new(f64::NAN, 0.0, 0.0);
    let e = r.render(&scene, &t.target()).unwrap_err();
    assert!(e.to_string().contains("light 2") && e.to_string().contains("diffuse"), "{e}");
    assert_eq!(r.stats().frames, 0);
    scene = builtin::lab();
    // A target whose size does not match its view.
    let bad = RenderTarget { width: 64, height: 64, ..t.target() };
    let e = r.render(&scene, &bad).unwrap_err();
    assert!(matches!(e, Error::Target(_)), "{e}");
    // A view without RENDER_ATTACHMENT usage.
    let tex = texture(wgpu::TextureFormat::Rgba8UnormSrgb, wgpu::TextureUsages::TEXTURE_BINDING);
    let view = tex.create_view(&Default::default());
    let e = r.render(&scene, &RenderTarget::from_view(&view)).unwrap_err();
    assert!(matches!(e, Error::Gpu { .. }), "{e}");
    // Zero size and integer formats are refused before any GPU work.
    let e = r.render(&scene, &RenderTarget { width: 0, height: 18, ..t.target() }).unwrap_err();
    assert!(matches!(e, Error::Target(_)), "{e}");
    let int_target = texture(wgpu::TextureFormat::R32Uint, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let int_view = int_target.create_view(&Default::default());
    let e = r.render(&scene, &RenderTarget::from_view(&int_view)).unwrap_err();
    assert!(matches!(e, Error::Target(_)), "{e}");
    // Changed meshes without load_scene.
    scene.meshes[1].indices.truncate(6);
    assert!(matches!(r.render(&scene, &t.target()), Err(Error::GeometryNotLoaded(_))));
    // And the renderer still works afterwards.
    let scene = builtin::lab();
    r.render(&scene, &t.target()).unwrap();
}

#[test]
fn empty_scene_renders_background() {
    let ctx = gpu();
    let mut scene = builtin::lab();
    scene.instances.clear();
    scene.lights.clear();
    let mut r = renderer();
    r.load_scene(&scene).unwrap();
    let t = Offscreen::new(&ctx.device, 16, 16, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &t.target()).unwrap();
    let bg = scene.background.as_vec3();
    assert!(r.read_hdr().unwrap().pixels.iter().all(|p| p[0] == bg.x && p[1] == bg.y && p[2] == bg.z));
}

/// A host device with nothing but what tilelight requires (no timestamps, no
/// f16, downlevel limits) still renders the same image; pass times are None.
#[test]
fn minimal_host_device_works() {
    let ctx = gpu();
    let (device, queue) = pollster::block_on(ctx.adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("minimal host device"),
        required_features: tilelight::required_features(),
        required_limits: tilelight::required_limits(),
        ..Default::default()
    }))
    .unwrap();
    assert!(!device.features().contains(wgpu::Features::TIMESTAMP_QUERY));
    let scene = builtin::lab();
    let mut images = Vec::new();
    // A device without SHADER_F64 runs the light transform in f32 pairs: the full device, told to, gives the same.
    let pairs = RenderSettings { light_transform: tilelight::settings::LightTransform::F32Pairs, ..Default::default() };
    for (device, queue) in [(&device, &queue), (&ctx.device, &ctx.queue)] {
        let mut r = Renderer::new(device, queue, pairs).unwrap();
        r.load_scene(&scene).unwrap();
        let t = Offscreen::new(device, 64, 36, wgpu::TextureFormat::Rgba8UnormSrgb);
        r.render(&scene, &t.target()).unwrap();
        images.push(r.read_hdr().unwrap().pixels);
    }
    let mut r = Renderer::new(&device, &queue, RenderSettings::default()).unwrap();
    assert!(!r.has_timestamps());
    r.load_scene(&scene).unwrap();
    let t = Offscreen::new(&device, 8, 8, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &t.target()).unwrap();
    assert_eq!(r.read_pass_times().unwrap(), None);
    assert_eq!(images[0], images[1]);
}

/// Variants are compiled on first use and cached: after every key and size
/// has been seen once, frames and resizes create no pipelines.
#[test]
fn pipeline_count_stays_flat_across_frames_and_resizes() {
    let ctx = gpu();
    let lab = builtin::lab();
    let mut matte = lab.clone();
    for m in &mut matte.materials {
        m.specular = DVec3::ZERO;
    }
    let mut r = renderer();
    r.load_scene(&lab).unwrap();
    let sizes = [(64, 36), (17, 9), (128, 72)];
    let mut after_warm_up = None;
    for round in 0..3 {
        for (w, h) in sizes {
            let t = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
            for scene in [&lab, &matte] {
                r.render(scene, &t.target()).unwrap();
            }
        }
        if round == 0 {
            after_warm_up = Some(r.stats().pipelines_created);
        }
    }
    let s = r.stats();
    assert_eq!(s.pipelines_created, after_warm_up.unwrap(), "frames or resizes created pipelines");
    // gpu::target::target_capacity: 64×36 exactly, 128×72 outgrows it once (with headroom, 192×128);
    // no frame runs under a quarter of the pixels for 60 frames in a row, so nothing shrinks.
    assert_eq!(s.target_resizes, 2);
}
