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

/// FLIP statistics of a test image against its reference.
#[derive(Clone, Copy, Debug)]
pub struct FlipStats {
    pub mean: f32,
    pub p99: f32,
}

/// Mean FLIP error allowed against a golden image (0 = identical, 1 = opposite).
pub const FLIP_MEAN_MAX: f32 = 0.005;
/// 99th-percentile FLIP error allowed.
pub const FLIP_P99_MAX: f32 = 0.05;

fn rgb8(img: &image::RgbaImage) -> nv_flip::FlipImageRgb8 {
    let rgb: Vec<u8> = img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    nv_flip::FlipImageRgb8::with_data(img.width(), img.height(), &rgb)
}

/// FLIP error map and its statistics.
pub fn flip_compare(reference: &image::RgbaImage, actual: &image::RgbaImage) -> (FlipStats, image::RgbImage) {
    let map = nv_flip::flip(rgb8(reference), rgb8(actual), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mut pool = nv_flip::FlipPool::from_image(&map);
    let stats = FlipStats { mean: pool.mean(), p99: pool.get_percentile(0.99, false) };
    let diff = map.apply_color_lut(&nv_flip::magma_lut());
    let diff = image::RgbImage::from_raw(diff.width(), diff.height(), diff.to_vec()).expect("flip map size");
    (stats, diff)
}

pub fn flip_passes(s: &FlipStats) -> bool {
    s.mean <= FLIP_MEAN_MAX && s.p99 <= FLIP_P99_MAX
}

/// Compares `actual` with `tests/golden/NAME.png`. A missing reference fails
/// unless `TILELIGHT_BLESS=1`, which (re)writes it. On failure the actual and
/// difference images are written next to the test's temporary directory.
pub fn check_golden(name: &str, actual: &image::RgbaImage) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let path = dir.join(format!("{name}.png"));
    let bless = std::env::var("TILELIGHT_BLESS").is_ok_and(|v| v == "1");
    if bless {
        std::fs::create_dir_all(&dir).unwrap();
        actual.save(&path).unwrap();
        println!("blessed {}", path.display());
        return;
    }
    let reference = match image::open(&path) {
        Ok(img) => img.to_rgba8(),
        Err(e) => panic!(
            "golden image {} is missing or unreadable ({e}); run the test with TILELIGHT_BLESS=1 to create it, \
             look at it, and commit it",
            path.display()
        ),
    };
    assert_eq!(reference.dimensions(), actual.dimensions(), "{name}: size differs from the golden image");
    let (stats, diff) = flip_compare(&reference, actual);
    println!("{name}: FLIP mean {:.5}, p99 {:.5} (limits {FLIP_MEAN_MAX}, {FLIP_P99_MAX})", stats.mean, stats.p99);
    if !flip_passes(&stats) {
        let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("golden");
        std::fs::create_dir_all(&out).unwrap();
        let a = out.join(format!("{name}-actual.png"));
        let d = out.join(format!("{name}-difference.png"));
        actual.save(&a).unwrap();
        diff.save(&d).unwrap();
        panic!(
            "{name}: FLIP mean {:.5} / p99 {:.5} exceed {FLIP_MEAN_MAX} / {FLIP_P99_MAX}; wrote {} and {}",
            stats.mean,
            stats.p99,
            a.display(),
            d.display()
        );
    }
}

/// The glTF sample files: $TILELIGHT_GLTF_SAMPLES, or ../shared/gltf-samples beside the crate (where CI puts them).
pub fn samples_dir() -> std::path::PathBuf {
    match std::env::var_os("TILELIGHT_GLTF_SAMPLES") {
        Some(d) => d.into(),
        None => std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/gltf-samples"),
    }
}
