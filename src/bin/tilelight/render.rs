//! `tilelight render`: one frame of a built-in scene or a glTF file to PNG, and on request
//! to EXR, a G-buffer dump and a lights-per-tile heatmap.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use tilelight::builtin;
use tilelight::export::{self, TiledDump};
use tilelight::headless::Offscreen;
use tilelight::low_level::binning::{Culling, LightingMode, DEFAULT_CUTOFF};
use tilelight::settings::{Arithmetic, GBufferPrecision, Shading, Viewer};
use tilelight::{AdapterRequest, GpuContext, RenderSettings, Renderer, SpecularModel, Tonemap};

use crate::scene::SceneOptions;

#[derive(clap::Args)]
pub struct RenderArgs {
    #[command(flatten)]
    scene: SceneOptions,
    #[arg(long, default_value_t = 1280)]
    width: u32,
    #[arg(long, default_value_t = 720)]
    height: u32,
    /// Exposure in stops (×2^EV before tonemapping).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f64,
    #[arg(long, value_enum, default_value = "aces")]
    tonemap: Tonemap,
    #[arg(long, value_enum, default_value = "blinn-phong")]
    specular: SpecularModel,
    /// V from the eye (exact) or the camera's −forward everywhere.
    #[arg(long, value_enum, default_value = "local")]
    viewer: Viewer,
    /// Per-pixel (deferred) or per-vertex (Gouraud) lighting.
    #[arg(long, value_enum, default_value = "per-pixel")]
    shading: Shading,
    /// f32, or f16 light terms (needs SHADER_F16).
    #[arg(long, value_enum, default_value = "f32")]
    arithmetic: Arithmetic,
    /// G-buffer layout: f32 position + normal (32 B/px), or depth + octahedral normal (16 B/px).
    #[arg(long, value_enum, default_value = "full")]
    gbuffer: GBufferPrecision,
    /// Subdivision of the built-in spheres (segments; rings = segments/2).
    #[arg(long)]
    sphere_segments: Option<u32>,
    /// Tiled light lists, or every light at every pixel (the ground truth).
    #[arg(long, value_enum, default_value = "tiled")]
    lighting: LightingMode,
    /// Tile side in pixels: 8, 16 or 32.
    #[arg(long, default_value_t = 16)]
    tile: u32,
    /// What the lists are built for: tiles by depth range, tiles by their covered
    /// pixels (box, slab, depth mask), clusters (tiles × depth slices, the whole view volume),
    /// or auto (the depth mask or clusters, from the first frame's depth spread: a frame
    /// more when it picks clusters).
    #[arg(long, value_enum, default_value = "depth-mask")]
    culling: Culling,
    /// The cutoff ε: a light is binned only where it can add more than ε (0 = no cutoff).
    #[arg(long, default_value_t = DEFAULT_CUTOFF)]
    cutoff: f64,
    /// Lights per tile as a PNG heatmap with a colour scale (tiled frames).
    #[arg(long)]
    heatmap: Option<PathBuf>,
    /// The tonemapped sRGB PNG (needed unless --expect is given).
    #[arg(long, required_unless_present = "expect")]
    out: Option<PathBuf>,
    /// Compare the PNG with this golden image (FLIP mean ≤ 0.005, p99 ≤ 0.05, as the project's
    /// goldens): exit 1 outside that or without the golden (writing NAME-actual.png and
    /// NAME-difference.png beside it on a mismatch), 2 when the render itself fails.
    #[arg(long)]
    expect: Option<PathBuf>,
    /// With --expect: write the golden image from this render instead (also TILELIGHT_BLESS=1).
    #[arg(long, requires = "expect")]
    bless: bool,
    /// Linear HDR radiance as 32-bit float RGB OpenEXR.
    #[arg(long)]
    hdr: Option<PathBuf>,
    /// Directory for the G-buffer dump (EXR files + scene.json).
    #[arg(long)]
    dump: Option<PathBuf>,
    /// View through the camera of this JSON file (what `tilelight view` writes beside a screenshot).
    #[arg(long)]
    camera_file: Option<PathBuf>,
}

pub fn run(request: &AdapterRequest, a: &RenderArgs) -> Result<()> {
    let png = match render_args(request, a) {
        Ok(png) => png,
        // With --expect, exit 1 means the lighting changed: a failed render is 2, as `diff`'s bad input.
        Err(e) if a.expect.is_some() => {
            eprintln!("tilelight render: {e:#}");
            std::process::exit(2);
        }
        Err(e) => return Err(e),
    };
    let Some(golden) = &a.expect else { return Ok(()) };
    let bless = a.bless || tilelight::golden::bless_from_env();
    match tilelight::golden::check(golden, &png, Default::default(), bless) {
        Ok(tilelight::golden::Outcome::Matched(s)) => {
            println!("matches {}: FLIP mean {:.5}, p99 {:.5}", golden.display(), s.mean, s.p99)
        }
        Ok(tilelight::golden::Outcome::Blessed(p)) => println!("blessed {} (look at it, then commit it)", p.display()),
        Err(e @ tilelight::golden::GoldenError::Unreadable { .. }) => {
            eprintln!("tilelight render: {e}");
            std::process::exit(2);
        }
        Err(e) => {
            eprintln!("tilelight render: {e}");
            std::process::exit(1);
        }
    }
    Ok(())
}

/// The options checked, the scene loaded and rendered: the PNG's pixels.
fn render_args(request: &AdapterRequest, a: &RenderArgs) -> Result<image::RgbaImage> {
    if !a.exposure.is_finite() {
        bail!("--exposure must be finite, got {}", a.exposure);
    }
    let settings = RenderSettings {
        exposure_ev: a.exposure,
        tonemap: a.tonemap,
        specular: a.specular,
        viewer: a.viewer,
        shading: a.shading,
        arithmetic: a.arithmetic,
        gbuffer: a.gbuffer,
        lighting: a.lighting,
        tile_size: a.tile,
        culling: a.culling,
        cutoff: a.cutoff,
        ..Default::default()
    };
    settings.validate().context("bad render options")?;
    let mut scene = a.scene.load(a.width, a.height)?;
    if let Some(path) = &a.camera_file {
        let (camera, size) = crate::camera_file::read(path)?;
        if let Some((w, h)) = size.filter(|&s| s != (a.width, a.height)) {
            // The aspect differs, so the view does: said, not refused (a thumbnail is fine).
            eprintln!("note: {} was written for {w}×{h}; rendering {}×{}", path.display(), a.width, a.height);
        }
        scene.camera = camera;
    }
    if let Some(s) = a.sphere_segments {
        builtin::set_sphere_segments(&mut scene, s);
    }
    let files = Outputs {
        png: a.out.as_deref(),
        hdr: a.hdr.as_deref(),
        dump: a.dump.as_deref(),
        heatmap: a.heatmap.as_deref(),
    };
    render(request, &scene, settings, a.width, a.height, &files)
}

/// The files a render writes.
struct Outputs<'a> {
    png: Option<&'a Path>,
    hdr: Option<&'a Path>,
    dump: Option<&'a Path>,
    heatmap: Option<&'a Path>,
}

fn render(
    request: &AdapterRequest,
    scene: &tilelight::Scene,
    settings: RenderSettings,
    width: u32,
    height: u32,
    files: &Outputs,
) -> Result<image::RgbaImage> {
    let (out, hdr, dump) = (files.png, files.hdr, files.dump);
    scene.validate().context("the scene is invalid")?;
    let steps =
        2 + out.is_some() as u64 + hdr.is_some() as u64 + dump.is_some() as u64 + files.heatmap.is_some() as u64;
    let bar = ProgressBar::new(steps).with_style(ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")?);
    bar.set_message("opening the GPU");
    let ctx = GpuContext::new(request)?;
    // Before any GPU work: a size the device cannot hold is a named error, not a panic inside wgpu.
    tilelight::check_target_size(&ctx.device.limits(), width, height, &[settings.tile_size])
        .with_context(|| format!("cannot render {width}×{height} on {}", ctx.adapter_name()))?;
    bar.inc(1);
    bar.set_message(format!("rendering {width}×{height}, {} lights", scene.lights.len()));
    let t0 = Instant::now();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue, settings)?;
    renderer.load_scene(scene)?;
    // One frame whose lists are read back whole (heatmap, dump, the summary): redo it if they overflowed.
    renderer.redo_overflow = true;
    let target = Offscreen::try_new(&ctx.device, width, height, wgpu::TextureFormat::Rgba8UnormSrgb)?;
    let mut info = renderer.render(scene, &target.target())?;
    let mut totals = if info.grid.is_some() { Some(renderer.read_list_totals()?) } else { None };
    if totals.is_some() && renderer.auto_culling().choice() != info.culling && settings.culling == Culling::Auto {
        // Auto measured the first frame (run with the depth mask) and chose clusters: the frame again with them.
        info = renderer.render(scene, &target.target())?;
        totals = Some(renderer.read_list_totals()?);
    }
    let png = target.read_rgba8(&ctx.device, &ctx.queue)?;
    let wall = t0.elapsed();
    bar.inc(1);
    if let Some(out) = out {
        bar.set_message(format!("writing {}", out.display()));
        export::write_png(out, &png)?;
        bar.inc(1);
    }
    if let Some(path) = hdr {
        bar.set_message(format!("writing {}", path.display()));
        export::write_hdr_exr(path, &renderer.read_hdr()?)?;
        bar.inc(1);
    }
    let lists = match info.grid {
        Some(_) if info.batches == 1 => Some(renderer.read_tile_lists()?),
        _ => None,
    };
    if let Some(dir) = dump {
        bar.set_message(format!("writing the dump to {}", dir.display()));
        let gb = renderer.read_gbuffer()?;
        if info.grid.is_some() && lists.is_none() {
            eprintln!("note: the frame ran in {} batches of lights; the dump holds no tile lists", info.batches);
        }
        let tiled =
            lists.as_ref().map(|l| TiledDump { lists: l, radii: renderer.last_radii(), cutoff: settings.cutoff });
        export::write_dump(dir, scene, renderer.last_view_lights(), &renderer.settings, &gb, tiled.as_ref())?;
        bar.inc(1);
    }
    if let Some(path) = files.heatmap {
        bar.set_message(format!("writing {}", path.display()));
        match &lists {
            Some(l) => {
                let gb = if l.grid.slices > 1 { Some(renderer.read_gbuffer()?) } else { None };
                export::write_png(path, &tilelight::low_level::heatmap::heatmap(l, &png, gb.as_ref()))?
            }
            None => eprintln!(
                "note: no heatmap: the frame was not tiled (brute force, no point/spot lights, or several batches)"
            ),
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!("adapter: {}", ctx.adapter_name());
    println!(
        "rendered {width}×{height}: {} directional + {} point/spot lights, {} lighting, variant {:?}",
        info.directional_lights,
        info.local_lights,
        info.lighting.name(),
        info.key
    );
    if let Some(g) = info.grid {
        println!(
            "tiled ({}): {}×{} tiles of {} px{} (coarse {} px), cutoff {}, {} batch(es), {} list entries ({} coarse)",
            match (settings.culling, renderer.auto_culling().latest().and_then(|s| s.slices_per_px())) {
                (Culling::Auto, Some(s)) =>
                    format!("auto culling: {}, {s:.2} slices per lit pixel", info.culling.name()),
                _ => format!("{} culling", info.culling.name()),
            },
            g.tiles_x,
            g.tiles_y,
            g.tile_size,
            if g.slices > 1 { format!(" × {} depth slices", g.slices) } else { String::new() },
            g.coarse_size,
            settings.cutoff,
            info.batches,
            totals.map_or(0, |t| t.list_entries),
            totals.map_or(0, |t| t.coarse_entries),
        );
        if let Some(l) = &lists {
            let (mean, max) = l.lights_per_tile();
            println!(
                "lights per tile (tiles with geometry): mean {mean:.2}, max {max}; light-pixel pairs evaluated: {}",
                l.pairs_evaluated()
            );
        }
    }
    if info.layers {
        let l = renderer.read_layer_totals()?;
        println!(
            "transparent layers: {} fragments in front of the opaque surfaces (room for {}), at most {} at one pixel",
            l.fragments, l.capacity, l.max_per_pixel
        );
        if !l.complete() {
            eprintln!(
                "warning: {} fragments found no room in the layer buffer and {} layers were past the {} a pixel \
                 composites: both left out (a later frame makes room for the first)",
                l.dropped_capacity(),
                l.dropped_deep,
                tilelight::low_level::passes::layers::MAX_LAYERS
            );
        }
    }
    println!(
        "GPU memory held by the renderer's frames: {:.1} MiB, of it {:.1} MiB for lists, masks, bounds and culling records",
        renderer.gpu_bytes() as f64 / 1048576.0,
        renderer.stats().list_bytes as f64 / 1048576.0
    );
    match renderer.read_pass_times()? {
        Some(t) => println!(
            "GPU time: G-buffer {:.3} ms, tile bounds {:.3} ms, binning {:.3} ms, lighting {:.3} ms, {}output {:.3} ms \
             (first frame, includes warm-up)",
            t.gbuffer_ms,
            t.bounds_ms,
            t.binning_ms,
            t.lighting_ms,
            if t.layers_ms > 0.0 { format!("transparent layers {:.3} ms, ", t.layers_ms) } else { String::new() },
            t.output_ms
        ),
        None => println!("GPU time: not measured (the adapter has no TIMESTAMP_QUERY)"),
    }
    println!("wall time for the first frame incl. pipeline creation and readback: {:.1} ms", wall.as_secs_f64() * 1e3);
    if let Some(out) = out {
        println!("wrote {}", out.display());
    }
    if let Some(p) = hdr {
        println!("wrote {}", p.display());
    }
    if let Some(d) = dump {
        println!("wrote the dump to {}", d.display());
    }
    if let (Some(p), Some(_)) = (files.heatmap, &lists) {
        println!("wrote {}", p.display());
    }
    Ok(png)
}
