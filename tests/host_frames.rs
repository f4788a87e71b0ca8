//! A host's frame loop: two views (two eyes) recorded into one encoder, each
//! equal to its frame alone; a window dragged through ten sizes allocating
//! only a few textures, each frame equal to a fresh renderer's; and pipelines
//! compiled ahead so that the first frame compiles none.

mod common;

use common::gpu;
use glam::{DMat4, DVec3, DVec4};
use tilelight::builtin;
use tilelight::headless::Offscreen;
use tilelight::settings::{GBufferPrecision, Shading};
use tilelight::{Camera, DepthConvention, LightingMode, RenderSettings, RenderTarget, Renderer, Scene};

fn renderer(scene: &Scene, settings: RenderSettings) -> Renderer {
    let ctx = gpu();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
    r.load_scene(scene).unwrap();
    r
}

/// A VR-style eye: the lab's view moved sideways by `shift`, an asymmetric frustum leaning the other way.
fn eye(shift: f64, aspect: f64) -> Camera {
    let lab = builtin::lab();
    let view = DMat4::from_translation(DVec3::new(-shift, 0.0, 0.0)) * lab.camera.view_matrix();
    let (n, f, t) = (0.1, 80.0, 0.045);
    let (l, r) = (-t * aspect - shift * 0.02, t * aspect - shift * 0.02);
    let proj = DMat4::from_cols(
        DVec4::new(2.0 * n / (r - l), 0.0, 0.0, 0.0),
        DVec4::new(0.0, n / t, 0.0, 0.0),
        DVec4::new((r + l) / (r - l), 0.0, f / (n - f), -1.0),
        DVec4::new(0.0, 0.0, n * f / (n - f), 0.0),
    );
    Camera::from_matrices(view, proj, DepthConvention::Standard)
}

#[test]
fn two_views_in_one_encoder_each_equal_their_frame_alone() {
    let ctx = gpu();
    let (w, h) = (96u32, 48u32);
    // Two eyes of unequal size (the right one 40×36 at (48, 6)): the targets switch views within a frame.
    let rects = [[0u32, 0, 48, 48], [48, 6, 40, 36]];
    let mut scene = builtin::lab();
    let eyes = [eye(-0.3, 1.0), eye(0.3, 40.0 / 36.0)];
    // Alone: each eye in its own renderer, into a target of the eye's size.
    let alone: Vec<_> = eyes
        .iter()
        .zip(rects)
        .map(|(cam, [_, _, ew, eh])| {
            scene.camera = *cam;
            let mut r = renderer(&scene, RenderSettings::default());
            let t = Offscreen::new(&ctx.device, ew, eh, wgpu::TextureFormat::Rgba8UnormSrgb);
            r.render(&scene, &t.target()).unwrap();
            (t.read_rgba8(&ctx.device, &ctx.queue).unwrap(), r.read_hdr().unwrap())
        })
        .collect();
    // Together: two rectangles of one target and of one HDR image, one encoder, one submit, three frames.
    let mut r = renderer(&scene, RenderSettings::default());
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    let hdr = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba32Float);
    for _ in 0..3 {
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        for (cam, [x, y, ew, eh]) in eyes.iter().zip(rects) {
            scene.camera = *cam;
            let view = target.target().viewport(x, y, ew, eh).with_hdr(&hdr.view);
            r.prepare(&scene, &view).unwrap();
            r.encode(&mut encoder, &view).unwrap();
        }
        ctx.queue.submit([encoder.finish()]);
    }
    let both = target.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    let bytes = tilelight::low_level::gpu::readback::read_texture(&ctx.device, &ctx.queue, &hdr.texture, 16).unwrap();
    let both_hdr: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes);
    for (k, ((png, want_hdr), [rx, ry, ew, _])) in alone.iter().zip(rects).enumerate() {
        for (x, y, p) in png.enumerate_pixels() {
            assert_eq!(both.get_pixel(x + rx, y + ry), p, "eye {k}: pixel ({x}, {y})");
            let got = both_hdr[((y + ry) * w + x + rx) as usize];
            assert_eq!(got, want_hdr.pixels[(y * ew + x) as usize], "eye {k}: HDR pixel ({x}, {y})");
        }
    }
    assert_eq!(r.stats().frames, 6);
    // Views of mixed sizes do not remake the targets frame after frame.
    assert_eq!(r.stats().target_resizes, 1, "the targets were remade between views");
}

#[test]
fn ten_sizes_allocate_a_few_textures_and_each_frame_equals_a_fresh_renderers() {
    let ctx = gpu();
    let scene = builtin::lab();
    // Small frames keep the test fast on llvmpipe: a window dragged between 640×360 and 1280×720, at 1/8 scale.
    let sizes =
        [(80, 45), (96, 50), (120, 70), (160, 90), (150, 84), (110, 60), (136, 77), (90, 80), (160, 45), (100, 60)];
    let layout = |compact: bool| RenderSettings {
        gbuffer: if compact { GBufferPrecision::Compact } else { GBufferPrecision::Full },
        ..Default::default()
    };
    let mut dragged = [renderer(&scene, layout(false)), renderer(&scene, layout(true))];
    for &(w, h) in &sizes {
        // One fresh renderer a size, for both layouts (a layout change remakes its targets at this size).
        let mut fresh = renderer(&scene, layout(false));
        for (compact, dragged) in [false, true].into_iter().zip(dragged.iter_mut()) {
            let t = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
            let hdr = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba32Float);
            dragged.render(&scene, &t.target().with_hdr(&hdr.view)).unwrap();
            let got = t.read_rgba8(&ctx.device, &ctx.queue).unwrap();
            let got_hdr = dragged.read_hdr().unwrap();
            fresh.settings = layout(compact);
            let t2 = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
            fresh.render(&scene, &t2.target()).unwrap();
            let name = format!("{w}×{h}, compact {compact}");
            assert!(got == t2.read_rgba8(&ctx.device, &ctx.queue).unwrap(), "{name}: the image differs");
            assert!(got_hdr.pixels == fresh.read_hdr().unwrap().pixels, "{name}: the HDR image differs");
            let bytes =
                tilelight::low_level::gpu::readback::read_texture(&ctx.device, &ctx.queue, &hdr.texture, 16).unwrap();
            let handed: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes);
            assert!(handed == got_hdr.pixels, "{name}: the HDR handed back differs");
        }
    }
    for (compact, r) in [false, true].into_iter().zip(&dragged) {
        let s = r.stats();
        println!(
            "compact {compact}: {} sizes, {} reallocations, {} textures",
            sizes.len(),
            s.target_resizes,
            s.textures_created
        );
        assert!(
            s.target_resizes <= 3,
            "compact {compact}: {} reallocations for {} sizes",
            s.target_resizes,
            sizes.len()
        );
        assert!(s.textures_created <= 18, "compact {compact}: {} textures", s.textures_created);
    }
    // A window made small for long gives its memory back: after 60 frames under a quarter of the pixels.
    let r = &mut dragged[0];
    let full = Offscreen::new(&ctx.device, 160, 90, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &full.target()).unwrap(); // uses the targets: the count starts again
    let before = r.stats().target_resizes;
    let t = Offscreen::new(&ctx.device, 40, 24, wgpu::TextureFormat::Rgba8UnormSrgb);
    for frame in 1..=60 {
        r.render(&scene, &t.target()).unwrap();
        let shrunk = r.stats().target_resizes - before;
        assert_eq!(shrunk, (frame == 60) as u64, "frame {frame} under a quarter: {shrunk} reallocations");
    }
}

#[test]
fn after_prepare_pipelines_the_first_frame_compiles_none() {
    let ctx = gpu();
    let (w, h) = (64, 40);
    let lab = builtin::lab();
    let mut textured = builtin::lab();
    // An emissive material: the G-buffer's emission pipeline too.
    textured.materials[0].emissive = DVec3::new(0.2, 0.1, 0.0);
    let cases = [
        ("tiled", lab.clone(), RenderSettings::default()),
        ("compact", lab.clone(), RenderSettings { gbuffer: GBufferPrecision::Compact, ..Default::default() }),
        ("brute force", lab.clone(), RenderSettings { lighting: LightingMode::BruteForce, ..Default::default() }),
        ("gouraud", lab.clone(), RenderSettings { shading: Shading::Gouraud, ..Default::default() }),
        ("emissive", textured, RenderSettings::default()),
    ];
    for (name, scene, settings) in cases {
        let mut r = renderer(&scene, settings);
        let colour = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Bgra8Unorm);
        let hdr = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba16Float);
        let depth = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Depth32Float);
        let target = colour.target().keeping_background().with_hdr(&hdr.view).with_depth(&depth.view);
        let compiled = r.prepare_pipelines(&scene, &target).unwrap();
        let before = r.stats();
        assert!(compiled > 0, "{name}: nothing compiled ahead");
        let info = r.render(&scene, &target).unwrap();
        let after = r.stats();
        assert_eq!(after.pipelines_created, before.pipelines_created, "{name}: the first frame compiled pipelines");
        assert_eq!(after.textures_created, before.textures_created, "{name}: the first frame made textures");
        assert_eq!(info.frame, 1, "{name}: prepare_pipelines counts no frame");
        assert_eq!(after.frames, 1);
        // Without it, the same first frame compiles.
        let mut cold = renderer(&scene, settings);
        let start = cold.stats().pipelines_created;
        cold.render(&scene, &RenderTarget { ..target }).unwrap();
        assert_eq!(
            cold.stats().pipelines_created - start,
            compiled,
            "{name}: prepare_pipelines compiled what a frame does"
        );
    }
}
