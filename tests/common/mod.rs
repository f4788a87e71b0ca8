//! Shared by the GPU tests: one device per test binary, and a helper that
//! renders a scene and reads everything back.
#![allow(dead_code)]

pub mod binning_check;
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

/// The culling records the light transform made on the GPU against the CPU
/// twin's (f64, binning/radius.rs): bit for bit where the transform ran in
/// f64; in f32 pairs, the centre within 2⁻²¹ of its distance, the radius
/// never smaller (it must cover the centre's extra rounding), the cone equal.
pub fn assert_records_match(
    name: &str,
    gpu: &[tilelight::low_level::gpu::types::GpuCullLight],
    cpu: &[tilelight::low_level::gpu::types::GpuCullLight],
    f64_transform: bool,
) {
    assert_eq!(gpu.len(), cpu.len(), "{name}: record count");
    let bits = |c: &tilelight::low_level::gpu::types::GpuCullLight| -> Vec<u32> {
        bytemuck::cast_slice::<_, u32>(std::slice::from_ref(c)).to_vec()
    };
    for (i, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        if f64_transform || c.radius < 0.0 {
            assert_eq!(bits(g), bits(c), "{name}: culling record {i}: GPU {g:?}, CPU {c:?}");
            continue;
        }
        let (gc, cc) = (glam::Vec3::from(g.center).as_dvec3(), glam::Vec3::from(c.center).as_dvec3());
        let d = (gc - cc).length();
        assert!(d <= cc.length() * 2f64.powi(-21) + 1e-30, "{name}: record {i}'s centre {gc} vs {cc}");
        assert!(g.radius >= c.radius, "{name}: record {i}'s radius {} < the CPU's {}", g.radius, c.radius);
        assert!(g.ambient_radius >= c.ambient_radius, "{name}: record {i}'s ambient radius");
        let axis = (glam::Vec3::from(g.axis) - glam::Vec3::from(c.axis)).length();
        assert!(axis <= 2e-6, "{name}: record {i}'s axis {:?} vs {:?}", g.axis, c.axis);
        assert_eq!((g.cos_outer, g.sin_outer, g.kind), (c.cos_outer, c.sin_outer, c.kind), "{name}: record {i}");
    }
}
