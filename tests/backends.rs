//! The same picture on every backend: the lab and a stress scene rendered on
//! Vulkan (lavapipe) and GL (llvmpipe through EGL), each within the f64
//! reference's bound of its own G-buffer, and the two HDR images within
//! 1e-4 · (1 + |v|) of each other wherever both G-buffers show the same
//! material (silhouette pixels may differ in coverage between backends).
//! The test says which adapters it found; it fails when one is missing (a GPU
//! test never passes by skipping): `.ci/run` installs both drivers.

mod common;

use tilelight::headless::Offscreen;
use tilelight::low_level::gpu::context::list_adapters;
use tilelight::low_level::reference::{compare, shade_gbuffer};
use tilelight::{builtin, AdapterRequest, GBufferImage, GpuContext, HdrImage, RenderSettings, Renderer, Scene};

/// Largest |vulkan − gl| / (1 + |vulkan|) allowed per channel.
const BACKEND_TOL: f64 = 1e-4;

fn open(backend: &str) -> GpuContext {
    let request = AdapterRequest { backend: Some(backend.into()), adapter: None };
    let (_, adapters) = list_adapters(&request).unwrap();
    let names: Vec<String> =
        adapters.iter().map(|a| tilelight::low_level::gpu::context::describe(&a.get_info())).collect();
    println!("{backend}: found {names:?}");
    GpuContext::new(&request).unwrap_or_else(|e| {
        panic!(
            "no {backend} adapter ({e}). For GL, install Mesa's EGL and GL drivers: \
             `apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri` (.ci/run does)"
        )
    })
}

fn render(ctx: &GpuContext, scene: &Scene, w: u32, h: u32, name: &str) -> (HdrImage, GBufferImage, image::RgbaImage) {
    let settings = RenderSettings::default();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
    r.load_scene(scene).unwrap();
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(scene, &target.target()).unwrap();
    let hdr = r.read_hdr().unwrap();
    let gb = r.read_gbuffer().unwrap();
    let png = target.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    let cutoff = match r.last_frame() {
        Some(i) if i.lighting == tilelight::LightingMode::Tiled => settings.cutoff,
        _ => 0.0,
    };
    let reference = shade_gbuffer(scene, r.last_view_lights(), settings.specular, &gb, cutoff);
    let s = compare(&reference, &hdr, scene.background);
    println!(
        "{name} on {}: max abs error {:.2e}, max error/bound {:.3}",
        ctx.adapter_name(),
        s.max_abs,
        s.max_bound_ratio
    );
    assert_eq!(s.non_finite, 0, "{name} on {}", ctx.adapter_name());
    assert!(s.max_bound_ratio <= 1.0, "{name} on {}: error/bound {:.3}", ctx.adapter_name(), s.max_bound_ratio);
    (hdr, gb, png)
}

fn rgba32f(hdr: &HdrImage) -> image::Rgba32FImage {
    image::Rgba32FImage::from_raw(hdr.width, hdr.height, hdr.pixels.iter().flatten().copied().collect()).unwrap()
}

#[test]
fn vulkan_and_gl_draw_the_same_picture() {
    let vk = open("vulkan");
    let gl = open("gl");
    let stress = builtin::stress(builtin::StressParams { lights: 300, seed: 7, ..Default::default() });
    // The texture path and the emission pass: BoxTextured glowing with its own logo.
    let samples = common::samples_dir();
    let mut textured = tilelight::gltf::load(samples.join("BoxTextured.gltf"), &Default::default()).unwrap().scene;
    textured.materials[0].emissive = glam::DVec3::new(0.2, 0.1, 0.05);
    textured.materials[0].emissive_texture = textured.materials[0].base_color_texture;
    for (name, scene, w, h) in [
        ("lab", builtin::lab(), 160, 90),
        ("stress 300", stress, 160, 90),
        ("BoxTextured, emissive", textured, 160, 90),
    ] {
        let (a, ga, pa) = render(&vk, &scene, w, h, name);
        let (b, gb, pb) = render(&gl, &scene, w, h, name);
        // The whole images as `tilelight diff` compares them (docs/ci.md quotes these).
        let (hs, _) = tilelight::golden::hdr_diff(&rgba32f(&a), &rgba32f(&b));
        let (fs, _) = tilelight::golden::flip(&pa, &pb);
        println!(
            "{name}: Vulkan vs GL, whole image: HDR max abs {:.2e}, max |a − b|/(1 + |a|) {:.2e}; PNG FLIP mean {:.5}, \
             p99 {:.5}",
            hs.max_abs, hs.max_rel, fs.mean, fs.p99
        );
        assert!(hs.within(f64::INFINITY, BACKEND_TOL), "{name}: `tilelight diff` would fail the HDR: {hs:?}");
        assert!(
            fs.within(&tilelight::golden::Tolerance::default()),
            "{name}: `tilelight diff` would fail the PNG: {fs:?}"
        );
        let (mut worst, mut compared, mut coverage) = (0.0f64, 0, 0);
        for i in 0..a.pixels.len() {
            if ga.material(i) != gb.material(i) {
                coverage += 1;
                continue;
            }
            compared += 1;
            for c in 0..3 {
                let (x, y) = (a.pixels[i][c] as f64, b.pixels[i][c] as f64);
                worst = worst.max((x - y).abs() / (1.0 + x.abs()));
            }
        }
        println!(
            "{name}: Vulkan vs GL: {compared} px compared, {coverage} differ in coverage, max relative difference \
             {worst:.2e} (tolerance {BACKEND_TOL:e})"
        );
        assert!(coverage * 100 <= a.pixels.len(), "{name}: {coverage} pixels differ in coverage");
        assert!(worst <= BACKEND_TOL, "{name}: Vulkan and GL differ by {worst:.2e}");
    }
}
