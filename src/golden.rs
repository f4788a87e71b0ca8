//! Golden images for a user's own scenes: compare a rendered PNG with a
//! reference by FLIP (what people see), an HDR EXR by absolute error and
//! PSNR, and keep references up to date with an explicit bless. The
//! project's own golden tests, `tilelight diff` and `tilelight render
//! --expect` all use these, so a user's CI applies the same rules.
//!
//! The rules: a PNG matches when mean FLIP ≤ [`Tolerance::flip_mean`] and its
//! 99th percentile ≤ [`Tolerance::flip_p99`] (0.005 and 0.05 by default, the
//! project's); a missing reference fails unless blessing (`TILELIGHT_BLESS=1`
//! or `--bless`) writes it; a mismatch writes `NAME-actual.png` and
//! `NAME-difference.png` (FLIP's magma map) beside the reference.
//!
//! Behind the `golden` feature (on with `cli`): it pulls in `nv-flip`.

use std::path::{Path, PathBuf};

use crate::gpu::context::{AdapterRequest, GpuContext};
use crate::headless::Offscreen;
use crate::renderer::Renderer;
use crate::scene::Scene;
use crate::settings::RenderSettings;

/// How close a PNG must be to its reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Mean FLIP (0 identical, 1 opposite).
    pub flip_mean: f32,
    /// 99th-percentile FLIP.
    pub flip_p99: f32,
}

impl Default for Tolerance {
    /// The project's own goldens' tolerance.
    fn default() -> Self {
        Tolerance { flip_mean: 0.005, flip_p99: 0.05 }
    }
}

/// FLIP between two PNGs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlipStats {
    /// Mean FLIP over the pixels.
    pub mean: f32,
    /// 99th-percentile FLIP.
    pub p99: f32,
}

impl FlipStats {
    /// Within both limits.
    pub fn within(&self, t: &Tolerance) -> bool {
        self.mean <= t.flip_mean && self.p99 <= t.flip_p99
    }
}

/// How two HDR images differ (linear RGB, alpha ignored).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HdrStats {
    /// The largest |a − b| over pixels and channels (finite values).
    pub max_abs: f64,
    /// The largest |a − b| / (1 + |reference|): relative for bright values,
    /// absolute near 0 (the measure tests/backends.rs holds Vulkan and GL to).
    pub max_rel: f64,
    /// 10·log10(peak² / mean squared error), peak = the largest |reference|; ∞ when identical.
    pub psnr: f64,
    /// The first pixel (x, y) of the largest |a − b|, or of the first non-finite value.
    pub worst: (u32, u32),
    /// Pixels where either image holds a NaN or an infinity: never within any tolerance.
    pub non_finite: u64,
}

impl HdrStats {
    /// Within an absolute and a relative (to 1 + |reference|) bound, and all finite.
    pub fn within(&self, max_abs: f64, max_rel: f64) -> bool {
        self.non_finite == 0 && self.max_abs <= max_abs && self.max_rel <= max_rel
    }
}

/// What went wrong with a comparison.
#[derive(Debug, thiserror::Error)]
#[allow(missing_docs)] // the fields are what the messages name
pub enum GoldenError {
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Unreadable { path: PathBuf, reason: String },
    /// The two images differ in size (`check` writes the actual image beside the golden).
    #[error("{a} is {}×{} but {b} is {}×{}", .a_size.0, .a_size.1, .b_size.0, .b_size.1)]
    SizeMismatch { a: PathBuf, a_size: (u32, u32), b: PathBuf, b_size: (u32, u32) },
    /// No reference, and no bless asked for.
    #[error(
        "golden image {path} is missing; bless it (TILELIGHT_BLESS=1 or --bless) to write it, look at it, and commit it"
    )]
    Missing { path: PathBuf },
    /// Outside the tolerance: the actual and difference images were written beside the reference.
    #[error(
        "{golden}: FLIP mean {:.5} / p99 {:.5} exceed {:.5} / {:.5}; wrote {actual} and {difference}",
        .stats.mean, .stats.p99, .tolerance.flip_mean, .tolerance.flip_p99
    )]
    Mismatch { golden: PathBuf, stats: FlipStats, tolerance: Tolerance, actual: PathBuf, difference: PathBuf },
    /// The frame could not be rendered.
    #[error("{0}")]
    Render(#[from] crate::error::Error),
}

/// What [`check`] found.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Within the tolerance.
    Matched(FlipStats),
    /// The reference was (re)written from the actual image.
    Blessed(PathBuf),
}

fn rgb8(img: &image::RgbaImage) -> nv_flip::FlipImageRgb8 {
    let rgb: Vec<u8> = img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    nv_flip::FlipImageRgb8::with_data(img.width(), img.height(), &rgb)
}

/// FLIP of `actual` against `reference` (same size: the caller checks) and its difference image.
pub fn flip(reference: &image::RgbaImage, actual: &image::RgbaImage) -> (FlipStats, image::RgbImage) {
    assert_eq!(reference.dimensions(), actual.dimensions(), "flip: images of different sizes");
    let map = nv_flip::flip(rgb8(reference), rgb8(actual), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mut pool = nv_flip::FlipPool::from_image(&map);
    let stats = FlipStats { mean: pool.mean(), p99: pool.get_percentile(0.99, false) };
    let diff = map.apply_color_lut(&nv_flip::magma_lut());
    let diff = image::RgbImage::from_raw(diff.width(), diff.height(), diff.to_vec()).expect("flip map size");
    (stats, diff)
}

/// The error statistics of `actual` against `reference` (same size: the
/// caller checks) and a difference image: |a − b| summed over the channels,
/// black at 0 and white at the largest finite difference; red where either
/// image is not finite.
pub fn hdr_diff(reference: &image::Rgba32FImage, actual: &image::Rgba32FImage) -> (HdrStats, image::RgbImage) {
    assert_eq!(reference.dimensions(), actual.dimensions(), "hdr_diff: images of different sizes");
    let (mut max_abs, mut max_rel, mut sq, mut peak) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut worst, mut non_finite) = (None, 0u64);
    // Per pixel: the summed difference, or None where a value is not finite.
    let mut per_pixel = Vec::with_capacity((reference.width() * reference.height()) as usize);
    for ((x, y, b), a) in reference.enumerate_pixels().zip(actual.pixels()) {
        if !(0..3).all(|c| a[c].is_finite() && b[c].is_finite()) {
            non_finite += 1;
            if non_finite == 1 {
                worst = Some((x, y));
            }
            per_pixel.push(None);
            continue;
        }
        let mut sum = 0.0;
        for c in 0..3 {
            let (a, b) = (a[c] as f64, b[c] as f64);
            let d = (a - b).abs();
            if d > max_abs && non_finite == 0 {
                max_abs = d;
                worst = Some((x, y));
            }
            max_abs = max_abs.max(d);
            max_rel = max_rel.max(d / (1.0 + b.abs()));
            sq += d * d;
            peak = peak.max(b.abs());
            sum += d;
        }
        per_pixel.push(Some(sum));
    }
    let n = (reference.width() as f64 * reference.height() as f64 * 3.0).max(1.0);
    let psnr = if sq == 0.0 { f64::INFINITY } else { 10.0 * (peak * peak / (sq / n)).log10() };
    let top = per_pixel.iter().flatten().cloned().fold(0.0f64, f64::max);
    let diff = image::RgbImage::from_fn(reference.width(), reference.height(), |x, y| {
        match per_pixel[(y * reference.width() + x) as usize] {
            None => image::Rgb([255, 0, 0]),
            Some(v) => {
                let g = if top > 0.0 { (v / top * 255.0).round() as u8 } else { 0 };
                image::Rgb([g, g, g])
            }
        }
    });
    (HdrStats { max_abs, max_rel, psnr, worst: worst.unwrap_or((0, 0)), non_finite }, diff)
}

/// Whether `TILELIGHT_BLESS=1` asks for references to be (re)written.
pub fn bless_from_env() -> bool {
    std::env::var("TILELIGHT_BLESS").is_ok_and(|v| v == "1")
}

/// `dir/NAME-suffix.png` for a reference `dir/NAME.png`.
fn beside(golden: &Path, suffix: &str) -> PathBuf {
    let stem = golden.file_stem().map_or_else(|| "golden".into(), |s| s.to_string_lossy().into_owned());
    golden.with_file_name(format!("{stem}-{suffix}.png"))
}

/// An earlier mismatch's images, gone once the golden matches or is blessed.
fn remove_stale(golden: &Path) {
    for suffix in ["actual", "difference"] {
        let _ = std::fs::remove_file(beside(golden, suffix));
    }
}

/// Compares `actual` with the PNG at `golden`. With `bless` the reference is
/// written (its folder made) and the outcome is [`Outcome::Blessed`];
/// without, a missing reference is [`GoldenError::Missing`], a mismatch
/// writes `-actual.png` and `-difference.png` beside it and is
/// [`GoldenError::Mismatch`] (a size mismatch writes `-actual.png`); a match
/// or a bless removes an earlier mismatch's two images.
pub fn check(
    golden: &Path,
    actual: &image::RgbaImage,
    tolerance: Tolerance,
    bless: bool,
) -> Result<Outcome, GoldenError> {
    let io =
        |path: &Path, e: &dyn std::fmt::Display| GoldenError::Unreadable { path: path.into(), reason: e.to_string() };
    if bless {
        if let Some(dir) = golden.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| io(dir, &e))?;
        }
        actual.save(golden).map_err(|e| io(golden, &e))?;
        remove_stale(golden);
        return Ok(Outcome::Blessed(golden.into()));
    }
    if !golden.exists() {
        return Err(GoldenError::Missing { path: golden.into() });
    }
    let reference = image::open(golden).map_err(|e| io(golden, &e))?.to_rgba8();
    let (a, d) = (beside(golden, "actual"), beside(golden, "difference"));
    if reference.dimensions() != actual.dimensions() {
        actual.save(&a).map_err(|e| io(&a, &e))?;
        return Err(GoldenError::SizeMismatch {
            a: golden.into(),
            a_size: reference.dimensions(),
            b: "the rendered image".into(),
            b_size: actual.dimensions(),
        });
    }
    let (stats, diff) = flip(&reference, actual);
    if stats.within(&tolerance) {
        remove_stale(golden);
        return Ok(Outcome::Matched(stats));
    }
    actual.save(&a).map_err(|e| io(&a, &e))?;
    diff.save(&d).map_err(|e| io(&d, &e))?;
    Err(GoldenError::Mismatch { golden: golden.into(), stats, tolerance, actual: a, difference: d })
}

/// One frame of `scene` at `width`×`height` into an sRGB PNG, on the adapter
/// `TILELIGHT_BACKEND` / `TILELIGHT_ADAPTER` name (the software one in CI).
pub fn render_png(
    scene: &Scene,
    settings: RenderSettings,
    width: u32,
    height: u32,
) -> Result<image::RgbaImage, GoldenError> {
    let ctx = GpuContext::new(&AdapterRequest::from_env())?;
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings)?;
    r.load_scene(scene)?;
    let target = Offscreen::try_new(&ctx.device, width, height, wgpu::TextureFormat::Rgba8UnormSrgb)?;
    r.render(scene, &target.target())?;
    Ok(target.read_rgba8(&ctx.device, &ctx.queue)?)
}

/// For a test: renders `scene` and asserts it against the PNG at `golden`
/// with the default [`Tolerance`], blessing under `TILELIGHT_BLESS=1`.
/// Panics with the reason (and the paths of the images it wrote) otherwise.
pub fn assert_golden(scene: &Scene, settings: RenderSettings, width: u32, height: u32, golden: impl AsRef<Path>) {
    let golden = golden.as_ref();
    let actual = render_png(scene, settings, width, height).unwrap_or_else(|e| panic!("{}: {e}", golden.display()));
    match check(golden, &actual, Tolerance::default(), bless_from_env()) {
        Ok(Outcome::Matched(s)) => println!("{}: FLIP mean {:.5}, p99 {:.5}", golden.display(), s.mean, s.p99),
        Ok(Outcome::Blessed(p)) => println!("blessed {}", p.display()),
        Err(e) => panic!("{e}"),
    }
}
