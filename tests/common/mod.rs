//! Shared by the GPU tests: one device per test binary, and a helper that
//! renders a scene and reads everything back.
#![allow(dead_code)]

pub mod gltf_writer;

use std::sync::OnceLock;

use tilelight::headless::Offscreen;
use tilelight::low_level::reference::{compare, shade_gbuffer, ErrorStats};
use tilelight::{AdapterRequest, GBufferImage, GpuContext, HdrImage, RenderSettings, Renderer, Scene};

/// The test device. A GPU test never passes by skipping: with no adapter
/// this panics with the install hint.
pub fn gpu() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| match GpuContext::new(&AdapterRequest::from_env()) {
        Ok(ctx) => {
            eprintln!("test adapter: {}", ctx.adapter_name());
            ctx
        }
        Err(e) => panic!("GPU tests need an adapter: {e}"),
    })
}

pub struct Rendered {
    pub hdr: HdrImage,
    pub gbuffer: GBufferImage,
    pub png: image::RgbaImage,
    pub stats: ErrorStats,
}

/// Renders one frame into an sRGB offscreen target and compares it with the f64 reference.
pub fn render(scene: &Scene, settings: RenderSettings, width: u32, height: u32) -> Rendered {
    let ctx = gpu();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).expect("renderer");
    r.load_scene(scene).expect("load");
    let target = Offscreen::new(&ctx.device, width, height, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(scene, &target.target()).expect("render");
    let hdr = r.read_hdr().expect("hdr");
    let gbuffer = r.read_gbuffer().expect("gbuffer");
    let png = target.read_rgba8(&ctx.device, &ctx.queue).expect("png");
    let reference =
        shade_gbuffer(scene, r.last_view_lights(), settings.specular, &gbuffer, frame_cutoff(&r, &settings));
    let stats = compare(&reference, &hdr, scene.background);
    Rendered { hdr, gbuffer, png, stats }
}

/// The cutoff the last frame binned with (0 for a brute-force frame).
pub fn frame_cutoff(r: &Renderer, settings: &RenderSettings) -> f64 {
    match r.last_frame() {
        Some(info) if info.lighting == tilelight::LightingMode::Tiled => settings.cutoff,
        _ => 0.0,
    }
}

/// Asserts a frame is finite, matches the reference within the stated bound,
/// and has `min_covered` pixels or more of geometry.
pub fn assert_matches(name: &str, r: &Rendered, min_covered: usize) {
    let s = &r.stats;
    println!(
        "{name}: {} px compared, max abs error {:.3e}, max error/bound {:.3}",
        s.pixels, s.max_abs, s.max_bound_ratio
    );
    assert_eq!(s.non_finite, 0, "{name}: non-finite pixels");
    assert_eq!(s.background_mismatch, 0, "{name}: background pixels differ from the scene background");
    assert!(s.pixels >= min_covered, "{name}: only {} covered pixels", s.pixels);
    assert!(
        s.max_bound_ratio <= 1.0,
        "{name}: error {:.3e} exceeds the bound at pixel {} (ratio {:.3})",
        s.max_abs,
        s.worst_pixel,
        s.max_bound_ratio
    );
}

/// The glTF sample files: $TILELIGHT_GLTF_SAMPLES, or ../shared/gltf-samples beside the crate (where CI puts them).
pub fn samples_dir() -> std::path::PathBuf {
    match std::env::var_os("TILELIGHT_GLTF_SAMPLES") {
        Some(d) => d.into(),
        None => std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/gltf-samples"),
    }
}
