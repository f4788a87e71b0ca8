//! `tilelight accuracy`: the switch table, the renders, the metrics.
//!
//! For each row: render K + 1 frames with the row's settings (the first
//! compiles and warms up and is not timed), take the median GPU time of each
//! pass, read the HDR image back, and compare it with
//! (a) the exact model's f64 reference, shaded from a per-pixel, full-precision
//! frame of the same geometry (so raster coverage is never part of the error),
//! and (b) the row's own model's f64 reference with its stated bound.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use glam::DVec3;

use super::gouraud::shade_gouraud;
use crate::binning::{Culling, LightingMode};
use crate::headless::Offscreen;
use crate::reference::{compare, shade_gbuffer_with, Model, ReferenceImage};
use crate::renderer::{HdrImage, PassTimes};
use crate::settings::{Arithmetic, GBufferPrecision, RenderSettings, Shading, Viewer};
use crate::shader::SpecularModel;
use crate::{GpuContext, Renderer, Scene};

/// One row of the table: a point of the accuracy-cost curve.
#[derive(Clone, Debug)]
pub struct Switch {
    /// Short name (also the file name of its difference image).
    pub name: String,
    /// What differs from the exact model.
    pub what: String,
    pub settings: RenderSettings,
    /// The built-in spheres' subdivision (segments; rings = segments/2), None = the scene's own.
    pub sphere_segments: Option<u32>,
}

/// The settings of the exact model: Phong, per pixel, local viewer, ε = 0, f32.
pub fn exact_settings() -> RenderSettings {
    RenderSettings { specular: SpecularModel::Phong, cutoff: 0.0, ..Default::default() }
}

/// Every switch alone, then the combinations that matter (the engine's
/// default, and everything fast at once). `gouraud_segments` are the sphere
/// subdivisions the Gouraud rows use.
pub fn switches(gouraud_segments: &[u32]) -> Vec<Switch> {
    let exact = exact_settings();
    let row = |name: &str, what: &str, settings: RenderSettings| Switch {
        name: name.into(),
        what: what.into(),
        settings,
        sphere_segments: None,
    };
    let mut v = vec![
        row("exact", "Phong, per pixel, local viewer, ε = 0, f32", exact),
        row("blinn-phong", "Blinn-Phong, n as given", RenderSettings { specular: SpecularModel::BlinnPhong, ..exact }),
        row(
            "blinn-phong-4n",
            "Blinn-Phong, n × 4 (Phong-sized highlight)",
            RenderSettings { specular: SpecularModel::BlinnPhongMatched, ..exact },
        ),
        row("infinite-viewer", "V = camera −forward", RenderSettings { viewer: Viewer::Infinite, ..exact }),
    ];
    for &s in gouraud_segments {
        v.push(Switch {
            name: format!("gouraud-{s}"),
            what: format!("Gouraud, spheres {s}×{}, floor {}²", (s / 2).max(2), (s / 2).max(1)),
            settings: RenderSettings { shading: Shading::Gouraud, ..exact },
            sphere_segments: Some(s),
        });
    }
    for k in [16384u32, 4096, 1024, 256, 64] {
        v.push(row(
            &format!("cutoff-1/{k}"),
            &format!("cutoff ε = 1/{k}"),
            RenderSettings { cutoff: 1.0 / k as f64, ..exact },
        ));
    }
    v.push(row(
        "compact-gbuffer",
        "G-buffer: depth + octahedral normal (16 B/px)",
        RenderSettings { gbuffer: GBufferPrecision::Compact, ..exact },
    ));
    v.push(row("f16", "f16 light terms", RenderSettings { arithmetic: Arithmetic::F16, ..exact }));
    let default = RenderSettings { specular: SpecularModel::BlinnPhong, ..Default::default() };
    v.push(row("default", "engine default: Blinn-Phong, ε = 1/4096 (depth-mask culling)", default));
    // The culling strategies: lists that hold every light the cutoff keeps, so the same image within
    // the same ε bound; what differs is the cost (bench --culling counts the entries).
    for culling in [Culling::Tiles, Culling::Clusters] {
        v.push(row(
            &format!("default-{}", culling.name()),
            &format!("engine default, {} culling", culling.name()),
            RenderSettings { culling, ..default },
        ));
    }
    v.push(row(
        "fast",
        "Blinn-Phong 4n, infinite viewer, ε = 1/256, f16, compact G-buffer",
        RenderSettings {
            specular: SpecularModel::BlinnPhongMatched,
            viewer: Viewer::Infinite,
            cutoff: 1.0 / 256.0,
            arithmetic: Arithmetic::F16,
            gbuffer: GBufferPrecision::Compact,
            ..exact
        },
    ));
    v
}

/// Error of an image against a reference, over covered pixels.
#[derive(Clone, Copy, Debug, Default)]
pub struct Metrics {
    /// Largest |gpu − ref| over channels, linear HDR.
    pub max_abs: f64,
    /// Root mean square over channels, linear HDR.
    pub rmse: f64,
    /// 10·log10(1/MSE) of the displayed values (tonemapped, sRGB-encoded, in [0, 1]).
    pub psnr: f64,
    /// Share of pixels with a displayed channel off by more than 1/255.
    pub over_1_255: f64,
    /// Mean FLIP of the 8-bit sRGB images (0 = identical).
    pub flip_mean: f64,
}

/// The switch's output against its own model's reference.
#[derive(Clone, Copy, Debug, Default)]
pub struct OwnCheck {
    pub max_abs: f64,
    /// Largest error / stated bound: ≤ 1 means within the bound.
    pub max_bound_ratio: f64,
    pub non_finite: usize,
}

#[derive(Clone, Debug)]
pub struct Row {
    pub switch: Switch,
    /// Why the adapter cannot run it, if it cannot.
    pub unavailable: Option<String>,
    pub exact: Metrics,
    pub own: OwnCheck,
    /// Median over the timed frames, per pass.
    pub times: Option<PassTimes>,
    pub frames: usize,
}

pub struct Options {
    pub width: u32,
    pub height: u32,
    /// Timed frames per row (after one untimed).
    pub frames: usize,
    pub gouraud_segments: Vec<u32>,
    /// Where difference images go (None: none written).
    pub diff_dir: Option<PathBuf>,
    /// Prefix of the difference images' names (e.g. the scene).
    pub label: String,
}

fn display(c: f64, s: &RenderSettings) -> f64 {
    crate::tonemap::srgb_encode(s.tonemap.apply(c * s.exposure_ev.exp2()))
}

fn srgb8(reference: &ReferenceImage, fallback: &image::RgbaImage, s: &RenderSettings) -> image::RgbaImage {
    let mut img = fallback.clone();
    for (i, px) in reference.pixels.iter().enumerate() {
        if let Some(p) = px {
            let (x, y) = (i as u32 % reference.width, i as u32 / reference.width);
            let c = p.color.to_array().map(|c| (display(c, s) * 255.0).round().clamp(0.0, 255.0) as u8);
            img.put_pixel(x, y, image::Rgba([c[0], c[1], c[2], 255]));
        }
    }
    img
}

/// Mean FLIP of `actual` against `reference`, and the error map (magma): `golden::flip`'s.
pub fn flip(reference: &image::RgbaImage, actual: &image::RgbaImage) -> (f64, image::RgbImage) {
    let (stats, diff) = crate::golden::flip(reference, actual);
    (stats.mean as f64, diff)
}

/// Max abs, RMSE, PSNR and the share over 1/255 of `hdr` against `reference`.
pub fn metrics(reference: &ReferenceImage, hdr: &HdrImage, s: &RenderSettings) -> Metrics {
    let (mut n, mut sum2, mut max_abs, mut dsum2, mut over) = (0usize, 0.0, 0.0f64, 0.0, 0usize);
    for (r, g) in reference.pixels.iter().zip(&hdr.pixels) {
        let Some(r) = r else { continue };
        let g = DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64);
        let e = g - r.color;
        max_abs = max_abs.max(e.abs().max_element());
        sum2 += e.length_squared();
        let mut off = false;
        for k in 0..3 {
            let d = display(g[k], s) - display(r.color[k], s);
            dsum2 += d * d;
            off |= d.abs() > 1.0 / 255.0;
        }
        over += off as usize;
        n += 1;
    }
    let n3 = (3 * n.max(1)) as f64;
    let mse = dsum2 / n3;
    Metrics {
        max_abs,
        rmse: (sum2 / n3).sqrt(),
        psnr: if mse > 0.0 { 10.0 * (1.0 / mse).log10() } else { f64::INFINITY },
        over_1_255: over as f64 / n.max(1) as f64,
        flip_mean: 0.0,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    if v.is_empty() {
        0.0
    } else {
        v[v.len() / 2]
    }
}

struct Frame {
    hdr: HdrImage,
    gbuffer: crate::renderer::GBufferImage,
    png: image::RgbaImage,
    tiled: bool,
    times: Option<PassTimes>,
}

fn render_frames(r: &mut Renderer, scene: &Scene, opts: &Options, frames: usize) -> Result<Frame> {
    let (device, queue) = (r.device().clone(), r.queue().clone());
    let target = Offscreen::new(&device, opts.width, opts.height, wgpu::TextureFormat::Rgba8UnormSrgb);
    let mut all: Vec<PassTimes> = Vec::new();
    let mut info = None;
    for k in 0..=frames {
        info = Some(r.render(scene, &target.target())?);
        if k > 0 {
            if let Some(t) = r.read_pass_times()? {
                all.push(t);
            }
        }
    }
    let times = (!all.is_empty()).then(|| PassTimes {
        gpu_lights_ms: median(all.iter().map(|t| t.gpu_lights_ms).collect()),
        transform_ms: median(all.iter().map(|t| t.transform_ms).collect()),
        gbuffer_ms: median(all.iter().map(|t| t.gbuffer_ms).collect()),
        bounds_ms: median(all.iter().map(|t| t.bounds_ms).collect()),
        binning_ms: median(all.iter().map(|t| t.binning_ms).collect()),
        lighting_ms: median(all.iter().map(|t| t.lighting_ms).collect()),
        layers_ms: median(all.iter().map(|t| t.layers_ms).collect()),
        output_ms: median(all.iter().map(|t| t.output_ms).collect()),
    });
    Ok(Frame {
        hdr: r.read_hdr()?,
        gbuffer: r.read_gbuffer()?,
        png: target.read_rgba8(&device, &queue)?,
        tiled: info.is_some_and(|i| i.lighting == LightingMode::Tiled),
        times,
    })
}

/// Runs every switch on `scene`; rows come back in the order of `switches`.
pub fn run(ctx: &GpuContext, scene: &Scene, list: &[Switch], opts: &Options) -> Result<Vec<Row>> {
    let mut r = Renderer::new(&ctx.device, &ctx.queue, exact_settings())?;
    // The exact reference per geometry (sphere subdivision).
    let mut exact_refs: Vec<(Option<u32>, ReferenceImage, image::RgbaImage)> = Vec::new();
    let mut rows = Vec::new();
    if let Some(d) = &opts.diff_dir {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    // Warm-up: lavapipe's first frames of a process run slower (thread pool, caches).
    r.load_scene(scene)?;
    render_frames(&mut r, scene, opts, 2 * opts.frames)?;
    let mut loaded: Option<Option<u32>> = Some(None);
    for sw in list {
        let mut scene_v = scene.clone();
        if let Some(s) = sw.sphere_segments {
            crate::builtin::set_sphere_segments(&mut scene_v, s);
        }
        if loaded != Some(sw.sphere_segments) {
            r.load_scene(&scene_v)?;
            loaded = Some(sw.sphere_segments);
        }
        if !exact_refs.iter().any(|(s, _, _)| *s == sw.sphere_segments) {
            r.settings = exact_settings();
            let f = render_frames(&mut r, &scene_v, opts, 0)?;
            let reference = shade_gbuffer_with(&scene_v, r.last_view_lights(), &Model::EXACT, &f.gbuffer, 0.0);
            let img = srgb8(&reference, &f.png, &r.settings);
            exact_refs.push((sw.sphere_segments, reference, img));
        }
        let (_, exact_ref, exact_img) = exact_refs.iter().find(|(s, _, _)| *s == sw.sphere_segments).expect("made");
        if sw.settings.arithmetic == Arithmetic::F16 && !r.supports_f16() {
            rows.push(Row {
                switch: sw.clone(),
                unavailable: Some("the adapter has no SHADER_F16".into()),
                exact: Metrics::default(),
                own: OwnCheck::default(),
                times: None,
                frames: 0,
            });
            continue;
        }
        r.settings = sw.settings;
        let f = render_frames(&mut r, &scene_v, opts, opts.frames)?;
        let model = Model::from_settings(&sw.settings);
        let own_ref = if sw.settings.shading == Shading::Gouraud {
            shade_gouraud(&scene_v, r.last_view_lights(), &model, &f.gbuffer)
        } else {
            let cutoff = if f.tiled { sw.settings.cutoff } else { 0.0 };
            shade_gbuffer_with(&scene_v, r.last_view_lights(), &model, &f.gbuffer, cutoff)
        };
        let own = compare(&own_ref, &f.hdr, scene_v.background);
        if std::env::var("TL_DEBUG").is_ok() {
            let w = own.worst_pixel;
            eprintln!(
                "{}: worst px {} ({}, {}) ref {:?} gpu {:?}",
                sw.name,
                w,
                w as u32 % opts.width,
                w as u32 / opts.width,
                own_ref.pixels[w],
                f.hdr.pixels[w]
            );
        }
        let mut exact = metrics(exact_ref, &f.hdr, &sw.settings);
        let (flip_mean, map) = flip(exact_img, &f.png);
        exact.flip_mean = flip_mean;
        if let Some(d) = &opts.diff_dir {
            let path = d.join(format!("{}_{}_flip.png", opts.label, sw.name.replace('/', "_")));
            map.save(&path).with_context(|| format!("cannot write {}", path.display()))?;
        }
        rows.push(Row {
            switch: sw.clone(),
            unavailable: None,
            exact,
            own: OwnCheck { max_abs: own.max_abs, max_bound_ratio: own.max_bound_ratio, non_finite: own.non_finite },
            times: f.times,
            frames: opts.frames,
        });
    }
    Ok(rows)
}

fn ms(t: &Option<PassTimes>, f: impl Fn(&PassTimes) -> f64) -> String {
    t.as_ref().map_or("–".into(), |t| format!("{:.2}", f(t)))
}

/// The markdown table.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::new();
    s.push_str(
        "| switch | what | max abs | RMSE | PSNR dB | > 1/255 | FLIP | own max abs | own err/bound | \
         G-buffer ms | bounds ms | binning ms | lighting ms | output ms | total ms |\n",
    );
    s.push_str("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in rows {
        if let Some(why) = &r.unavailable {
            s.push_str(&format!("| {} | {} | unavailable: {why} |||||||||||||\n", r.switch.name, r.switch.what));
            continue;
        }
        let e = &r.exact;
        let t = &r.times;
        s.push_str(&format!(
            "| {} | {} | {:.2e} | {:.2e} | {} | {:.2} % | {:.4} | {:.1e} | {:.3} | {} | {} | {} | {} | {} | {} |\n",
            r.switch.name,
            r.switch.what,
            e.max_abs,
            e.rmse,
            if e.psnr.is_finite() { format!("{:.1}", e.psnr) } else { "∞".into() },
            100.0 * e.over_1_255,
            e.flip_mean,
            r.own.max_abs,
            r.own.max_bound_ratio,
            ms(t, |t| t.gbuffer_ms),
            ms(t, |t| t.bounds_ms),
            ms(t, |t| t.binning_ms),
            ms(t, |t| t.lighting_ms),
            ms(t, |t| t.output_ms),
            ms(t, |t| t.total_ms()),
        ));
    }
    s
}

/// The rows as JSON.
pub fn json(rows: &[Row], header: serde_json::Value) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            let t = r.times.map(|t| {
                serde_json::json!({"gbuffer": t.gbuffer_ms, "tile_bounds": t.bounds_ms, "binning": t.binning_ms,
                    "lighting": t.lighting_ms, "output": t.output_ms, "total": t.total_ms()})
            });
            let e = &r.exact;
            serde_json::json!({
                "name": r.switch.name, "what": r.switch.what,
                "unavailable": r.unavailable,
                "sphere_segments": r.switch.sphere_segments,
                "vs_exact": {"max_abs": e.max_abs, "rmse": e.rmse,
                    "psnr_db": if e.psnr.is_finite() { Some(e.psnr) } else { None },
                    "share_over_1_255": e.over_1_255, "flip_mean": e.flip_mean},
                "vs_own_model": {"max_abs": r.own.max_abs, "max_error_over_bound": r.own.max_bound_ratio,
                    "non_finite": r.own.non_finite},
                "gpu_ms_median": t, "timed_frames": r.frames,
            })
        })
        .collect();
    serde_json::json!({"format": "tilelight-accuracy", "version": 1, "run": header, "rows": rows})
}

/// Writes `text` to `path`, creating its directory.
pub fn write(path: &Path, text: &str) -> Result<()> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).ok();
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}
