//! `tilelight` command line: `info`, `render`, `bench` and `accuracy`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use tilelight::binning::{LightingMode, DEFAULT_CUTOFF};
use tilelight::builtin::{self, SphereParams, StressParams};
use tilelight::export::TiledDump;
use tilelight::gpu::context::{describe, list_adapters};
use tilelight::headless::Offscreen;
use tilelight::settings::{Arithmetic, GBufferPrecision, Shading, Viewer};
use tilelight::{export, AdapterRequest, GpuContext, RenderSettings, Renderer, SpecularModel, Tonemap};

#[derive(Parser)]
#[command(name = "tilelight", version, about = "Deferred tiled-lighting renderer on wgpu (headless)")]
struct Cli {
    /// Backends to consider: vulkan, gl, metal, dx12 (comma list). Default: $TILELIGHT_BACKEND or all.
    #[arg(long, global = true)]
    backend: Option<String>,
    /// Substring of the adapter name to use. Default: $TILELIGHT_ADAPTER or the best adapter.
    #[arg(long, global = true)]
    adapter: Option<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum SceneName {
    Lab,
    Stress,
    /// Bevy's many_lights layout: 100,000 point lights inside a sphere.
    Sphere,
}

#[derive(Clone, Copy, ValueEnum)]
enum LightingArg {
    Tiled,
    Brute,
}

#[derive(Clone, Copy, ValueEnum)]
enum TonemapArg {
    Aces,
    Reinhard,
    Clamp,
}

#[derive(Clone, Copy, ValueEnum)]
enum SpecularArg {
    BlinnPhong,
    /// Blinn-Phong with the exponent × 4: Phong's highlight size.
    #[value(name = "blinn-phong-4n")]
    BlinnPhong4n,
    Phong,
}

#[derive(Clone, Copy, ValueEnum)]
enum ViewerArg {
    Local,
    Infinite,
}

#[derive(Clone, Copy, ValueEnum)]
enum ShadingArg {
    PerPixel,
    Gouraud,
}

#[derive(Clone, Copy, ValueEnum)]
enum ArithmeticArg {
    F32,
    F16,
}

#[derive(Clone, Copy, ValueEnum)]
enum GBufferArg {
    Full,
    Compact,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum BenchSceneArg {
    Stress,
    Sphere,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum DensityArg {
    /// Fixed density: the range shrinks as 1/√N.
    Fixed,
    /// Fixed radius (range).
    Radius,
}

#[derive(clap::Args)]
struct BenchArgs {
    /// Scenes (comma list).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "stress")]
    scene: Vec<BenchSceneArg>,
    /// Point/spot light counts (comma list).
    #[arg(long, value_delimiter = ',', default_value = "8,64,512,4096,32768")]
    lights: Vec<usize>,
    #[arg(long, default_value_t = 1280)]
    width: u32,
    #[arg(long, default_value_t = 720)]
    height: u32,
    /// Tile sides (comma list of 8, 16, 32).
    #[arg(long, value_delimiter = ',', default_value = "16")]
    tile: Vec<u32>,
    /// Lighting modes (comma list).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "tiled")]
    lighting: Vec<LightingArg>,
    /// Fixed light density, fixed light radius, or both (comma list).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "radius")]
    density: Vec<DensityArg>,
    /// Also run every case with the lights moving every frame.
    #[arg(long)]
    moving: bool,
    /// Timed frames per case (the median is reported).
    #[arg(long, default_value_t = 5)]
    frames: usize,
    /// Untimed frames before them.
    #[arg(long, default_value_t = 2)]
    warmup: usize,
    /// Skip brute force where a frame is estimated to take longer (seconds; --full: at least 120).
    #[arg(long, default_value_t = 2.0)]
    brute_max_s: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run the cases BENCHMARKS.md's targets need instead of the lists (1280×720; long).
    #[arg(long)]
    full: bool,
    /// Instead of the sweep: each scene kind (only directional, only point, only spot, a mix,
    /// no specular, no light ambient) with its specialized and with the general pipelines, on
    /// the stress scene with the first --lights count.
    #[arg(long)]
    specialization: bool,
    /// Write the rows as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write the rows as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write PNG plots into this directory.
    #[arg(long)]
    plots: Option<PathBuf>,
}

#[derive(Subcommand)]
enum Command {
    /// Sweep light counts, tile sizes and lighting modes; report per-pass GPU, CPU and wall times.
    Bench(BenchArgs),
    /// List adapters; print the chosen one's backend, features and limits.
    /// With a FILE: list what the glTF file holds and what will be skipped.
    Info {
        /// A .gltf or .glb file.
        file: Option<PathBuf>,
    },
    /// Render a built-in scene or a glTF file to PNG (and optionally EXR and a G-buffer dump).
    Render {
        /// A .gltf or .glb file to render instead of a built-in scene.
        file: Option<PathBuf>,
        #[arg(long, value_enum, default_value = "lab", conflicts_with = "file")]
        scene: SceneName,
        /// glTF: index of the file's camera to view through (default: the first one placed).
        #[arg(long)]
        camera: Option<usize>,
        /// glTF: add N point and spot lights scattered in the scene's bounds (seeded by --seed).
        #[arg(long, default_value_t = 0)]
        add_lights: usize,
        /// Number of point and spot lights (stress: default 1024; sphere: default 100000).
        #[arg(long)]
        lights: Option<usize>,
        /// RNG seed (stress and sphere scenes, --add-lights).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Range of each light in scene units (stress scene).
        #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
        radius: f64,
        #[arg(long, default_value_t = 1280)]
        width: u32,
        #[arg(long, default_value_t = 720)]
        height: u32,
        /// Exposure in stops (×2^EV before tonemapping).
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        exposure: f64,
        #[arg(long, value_enum, default_value = "aces")]
        tonemap: TonemapArg,
        #[arg(long, value_enum, default_value = "blinn-phong")]
        specular: SpecularArg,
        /// V from the eye (exact) or the camera's −forward everywhere.
        #[arg(long, value_enum, default_value = "local")]
        viewer: ViewerArg,
        /// Per-pixel (deferred) or per-vertex (Gouraud) lighting.
        #[arg(long, value_enum, default_value = "per-pixel")]
        shading: ShadingArg,
        /// f32, or f16 light terms (needs SHADER_F16).
        #[arg(long, value_enum, default_value = "f32")]
        arithmetic: ArithmeticArg,
        /// G-buffer layout: f32 position + normal (32 B/px), or depth + octahedral normal (16 B/px).
        #[arg(long, value_enum, default_value = "full")]
        gbuffer: GBufferArg,
        /// Subdivision of the built-in spheres (segments; rings = segments/2).
        #[arg(long)]
        sphere_segments: Option<u32>,
        /// Tiled light lists, or every light at every pixel (the ground truth).
        #[arg(long, value_enum, default_value = "tiled")]
        lighting: LightingArg,
        /// Tile side in pixels: 8, 16 or 32.
        #[arg(long, default_value_t = 16)]
        tile: u32,
        /// The cutoff ε: a light is binned only where it can add more than ε (0 = no cutoff).
        #[arg(long, default_value_t = DEFAULT_CUTOFF)]
        cutoff: f64,
        /// Which frame of the sphere scene's camera turn to render.
        #[arg(long, default_value_t = 0)]
        frame: u64,
        /// Lights per tile as a PNG heatmap with a colour scale (tiled frames).
        #[arg(long)]
        heatmap: Option<PathBuf>,
        /// The tonemapped sRGB PNG.
        #[arg(long)]
        out: PathBuf,
        /// Linear HDR radiance as 32-bit float RGB OpenEXR.
        #[arg(long)]
        hdr: Option<PathBuf>,
        /// Directory for the G-buffer dump (EXR files + scene.json).
        #[arg(long)]
        dump: Option<PathBuf>,
    },
    /// Every approximation switch against the f64 exact model and its own
    /// model: errors beside GPU time per pass (markdown on stdout, JSON, a
    /// frontier plot and FLIP difference images under --out).
    Accuracy {
        /// A .gltf or .glb file instead of a built-in scene.
        file: Option<PathBuf>,
        #[arg(long, value_enum, default_value = "lab", conflicts_with = "file")]
        scene: SceneName,
        #[arg(long)]
        camera: Option<usize>,
        #[arg(long, default_value_t = 0)]
        add_lights: usize,
        #[arg(long)]
        lights: Option<usize>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
        radius: f64,
        #[arg(long, default_value_t = 0)]
        frame: u64,
        #[arg(long, default_value_t = 160)]
        width: u32,
        #[arg(long, default_value_t = 90)]
        height: u32,
        /// Timed frames per switch (after one untimed); the median is reported.
        #[arg(long, default_value_t = 5)]
        frames: usize,
        /// Sphere subdivisions of the Gouraud rows (comma list).
        #[arg(long, value_delimiter = ',', default_values_t = [12u32, 48, 192])]
        gouraud_segments: Vec<u32>,
        /// Directory for accuracy.json, accuracy.md, frontier.png and diff/*.png.
        #[arg(long, default_value = "accuracy")]
        out: PathBuf,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let request = AdapterRequest { backend: cli.backend, adapter: cli.adapter }.or_env();
    match cli.command {
        Command::Info { file: None } => info(&request),
        Command::Info { file: Some(file) } => gltf_cli::info(&file),
        Command::Accuracy {
            file,
            scene,
            camera,
            add_lights,
            lights,
            seed,
            radius,
            frame,
            width,
            height,
            frames,
            gouraud_segments,
            out,
        } => {
            let what = SceneChoice { file, scene, camera, add_lights, lights, seed, radius, frame, width, height };
            accuracy(&request, &what, frames, gouraud_segments, &out)
        }
        Command::Bench(args) => bench(&request, args),
        Command::Render {
            file,
            scene,
            camera,
            add_lights,
            lights,
            seed,
            radius,
            width,
            height,
            exposure,
            tonemap,
            specular,
            lighting,
            tile,
            cutoff,
            frame,
            heatmap,
            out,
            hdr,
            dump,
            viewer,
            shading,
            arithmetic,
            gbuffer,
            sphere_segments,
        } => {
            if !exposure.is_finite() {
                bail!("--exposure must be finite, got {exposure}");
            }
            let settings = RenderSettings {
                exposure_ev: exposure,
                tonemap: match tonemap {
                    TonemapArg::Aces => Tonemap::Aces,
                    TonemapArg::Reinhard => Tonemap::Reinhard,
                    TonemapArg::Clamp => Tonemap::Clamp,
                },
                specular: match specular {
                    SpecularArg::BlinnPhong => SpecularModel::BlinnPhong,
                    SpecularArg::BlinnPhong4n => SpecularModel::BlinnPhongMatched,
                    SpecularArg::Phong => SpecularModel::Phong,
                },
                viewer: match viewer {
                    ViewerArg::Local => Viewer::Local,
                    ViewerArg::Infinite => Viewer::Infinite,
                },
                shading: match shading {
                    ShadingArg::PerPixel => Shading::PerPixel,
                    ShadingArg::Gouraud => Shading::Gouraud,
                },
                arithmetic: match arithmetic {
                    ArithmeticArg::F32 => Arithmetic::F32,
                    ArithmeticArg::F16 => Arithmetic::F16,
                },
                gbuffer: match gbuffer {
                    GBufferArg::Full => GBufferPrecision::Full,
                    GBufferArg::Compact => GBufferPrecision::Compact,
                },
                lighting: match lighting {
                    LightingArg::Tiled => LightingMode::Tiled,
                    LightingArg::Brute => LightingMode::BruteForce,
                },
                tile_size: tile,
                cutoff,
                ..Default::default()
            };
            settings.validate().context("bad render options")?;
            let what = SceneChoice { file, scene, camera, add_lights, lights, seed, radius, frame, width, height };
            let mut scene = what.load()?;
            if let Some(s) = sphere_segments {
                builtin::set_sphere_segments(&mut scene, s);
            }
            let files = Outputs { png: &out, hdr: hdr.as_deref(), dump: dump.as_deref(), heatmap: heatmap.as_deref() };
            render(&request, &scene, settings, width, height, &files)
        }
    }
}

/// The scene options `render` and `accuracy` share.
struct SceneChoice {
    file: Option<PathBuf>,
    scene: SceneName,
    camera: Option<usize>,
    add_lights: usize,
    lights: Option<usize>,
    seed: u64,
    radius: f64,
    frame: u64,
    width: u32,
    height: u32,
}

impl SceneChoice {
    fn load(&self) -> Result<tilelight::Scene> {
        if !(self.radius.is_finite() && self.radius > 0.0) {
            bail!("--radius must be finite and > 0, got {}", self.radius);
        }
        if self.file.is_none() && (self.camera.is_some() || self.add_lights > 0) {
            bail!("--camera and --add-lights apply to a glTF file (tilelight render FILE.gltf …)");
        }
        let (lights, seed, radius, frame) = (self.lights, self.seed, self.radius, self.frame);
        Ok(match (&self.file, self.scene) {
            (Some(path), _) => gltf_cli::load(path, self.camera, self.add_lights, seed, self.width, self.height)?,
            (None, SceneName::Lab) => builtin::lab(),
            (None, SceneName::Stress) => {
                builtin::stress(StressParams { lights: lights.unwrap_or(1024), seed, radius, ..Default::default() })
            }
            (None, SceneName::Sphere) => builtin::sphere_lights(SphereParams {
                lights: lights.unwrap_or(100_000),
                seed,
                frame,
                ..Default::default()
            }),
        })
    }

    fn name(&self) -> String {
        match &self.file {
            Some(p) => p.file_stem().map_or("gltf".into(), |s| s.to_string_lossy().into_owned()),
            None => match self.scene {
                SceneName::Lab => "lab".into(),
                SceneName::Stress => "stress".into(),
                SceneName::Sphere => "sphere".into(),
            },
        }
    }
}

/// `tilelight accuracy`: the table on stdout, the files under `out`.
fn accuracy(
    request: &AdapterRequest,
    what: &SceneChoice,
    frames: usize,
    segments: Vec<u32>,
    out: &std::path::Path,
) -> Result<()> {
    use tilelight::accuracy::{plot, run};
    if what.width == 0 || what.height == 0 {
        bail!("--width and --height must be > 0");
    }
    let scene = what.load()?;
    scene.validate().context("the scene is invalid")?;
    let ctx = GpuContext::new(request)?;
    let t0 = Instant::now();
    let name = what.name();
    let opts = run::Options {
        width: what.width,
        height: what.height,
        frames: frames.max(1),
        gouraud_segments: segments.clone(),
        diff_dir: Some(out.join("diff")),
        label: name.clone(),
    };
    let rows = run::run(&ctx, &scene, &run::switches(&segments), &opts)?;
    let wall = t0.elapsed().as_secs_f64();
    let table = run::markdown(&rows);
    let lights = scene.lights.iter().filter(|l| l.on).count();
    let header = format!(
        "scene {name}, {}×{}, {lights} lights; adapter {}; median of {} frames per switch; {:.1} s",
        what.width,
        what.height,
        ctx.adapter_name(),
        opts.frames,
        wall
    );
    println!("{header}\n");
    print!("{table}");
    run::write(&out.join("accuracy.md"), &format!("{header}\n\n{table}"))?;
    let meta = serde_json::json!({"scene": name, "width": what.width, "height": what.height, "lights": lights,
        "adapter": ctx.adapter_name(), "frames": opts.frames, "wall_s": wall});
    run::write(&out.join("accuracy.json"), &serde_json::to_string_pretty(&run::json(&rows, meta))?)?;
    let plot_path = out.join("frontier.png");
    match plot::frontier(&plot_path, &format!("accuracy vs time: {name} {}×{}", what.width, what.height), &rows) {
        Ok(()) => println!("\nwrote {}", plot_path.display()),
        Err(e) => eprintln!("warning: no plot: {e}"),
    }
    println!(
        "wrote {}, {} and the FLIP maps in {}",
        out.join("accuracy.md").display(),
        out.join("accuracy.json").display(),
        out.join("diff").display()
    );
    let over: Vec<&str> = rows
        .iter()
        .filter(|r| r.unavailable.is_none() && (r.own.max_bound_ratio > 1.0 || r.own.max_bound_ratio.is_nan()))
        .map(|r| r.switch.name.as_str())
        .collect();
    if !over.is_empty() {
        bail!("outside their own model's stated bound: {}", over.join(", "));
    }
    Ok(())
}

fn info(request: &AdapterRequest) -> Result<()> {
    let (_, adapters) = list_adapters(request)?;
    if adapters.is_empty() {
        bail!("{}", tilelight::gpu::context::INSTALL_HINT);
    }
    println!("adapters (best first):");
    for a in &adapters {
        let i = a.get_info();
        println!("  {}  driver: {} {}", describe(&i), i.driver, i.driver_info);
    }
    let ctx = GpuContext::new(request)?;
    let info = ctx.adapter.get_info();
    println!("\nchosen: {}", describe(&info));
    println!("backend: {:?}", info.backend);
    println!("device features: {:?}", ctx.device.features());
    println!(
        "optional features tilelight uses: timestamps {}, f16 {}",
        ctx.device.features().contains(wgpu::Features::TIMESTAMP_QUERY),
        ctx.device.features().contains(wgpu::Features::SHADER_F16)
    );
    let l = ctx.device.limits();
    println!("limits:");
    println!("  max_texture_dimension_2d: {}", l.max_texture_dimension_2d);
    println!("  max_storage_buffer_binding_size: {}", l.max_storage_buffer_binding_size);
    println!("  max_buffer_size: {}", l.max_buffer_size);
    println!("  max_storage_buffers_per_shader_stage: {}", l.max_storage_buffers_per_shader_stage);
    println!("  max_color_attachment_bytes_per_sample: {}", l.max_color_attachment_bytes_per_sample);
    println!(
        "  max_compute_workgroup_size: {}×{}×{}",
        l.max_compute_workgroup_size_x, l.max_compute_workgroup_size_y, l.max_compute_workgroup_size_z
    );
    println!("  max_compute_invocations_per_workgroup: {}", l.max_compute_invocations_per_workgroup);
    Ok(())
}

/// The files a render writes.
struct Outputs<'a> {
    png: &'a std::path::Path,
    hdr: Option<&'a std::path::Path>,
    dump: Option<&'a std::path::Path>,
    heatmap: Option<&'a std::path::Path>,
}

fn render(
    request: &AdapterRequest,
    scene: &tilelight::Scene,
    settings: RenderSettings,
    width: u32,
    height: u32,
    files: &Outputs,
) -> Result<()> {
    let (out, hdr, dump) = (files.png, files.hdr, files.dump);
    scene.validate().context("the scene is invalid")?;
    let steps = 3 + hdr.is_some() as u64 + dump.is_some() as u64 + files.heatmap.is_some() as u64;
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
    let info = renderer.render(scene, &target.target())?;
    let totals = if info.grid.is_some() { Some(renderer.read_list_totals()?) } else { None };
    let png = target.read_rgba8(&ctx.device, &ctx.queue)?;
    let wall = t0.elapsed();
    bar.inc(1);
    bar.set_message(format!("writing {}", out.display()));
    export::write_png(out, &png)?;
    bar.inc(1);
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
            Some(l) => export::write_png(path, &tilelight::heatmap::heatmap(l, &png))?,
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
            "tiled: {}×{} tiles of {} px (coarse {} px), cutoff {}, {} batch(es), {} list entries ({} coarse)",
            g.tiles_x,
            g.tiles_y,
            g.tile_size,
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
    match renderer.read_pass_times()? {
        Some(t) => println!(
            "GPU time: G-buffer {:.3} ms, tile bounds {:.3} ms, binning {:.3} ms, lighting {:.3} ms, output {:.3} ms \
             (first frame, includes warm-up)",
            t.gbuffer_ms, t.bounds_ms, t.binning_ms, t.lighting_ms, t.output_ms
        ),
        None => println!("GPU time: not measured (the adapter has no TIMESTAMP_QUERY)"),
    }
    println!("wall time for the first frame incl. pipeline creation and readback: {:.1} ms", wall.as_secs_f64() * 1e3);
    println!("wrote {}", out.display());
    if let Some(p) = hdr {
        println!("wrote {}", p.display());
    }
    if let Some(d) = dump {
        println!("wrote the dump to {}", d.display());
    }
    if let (Some(p), Some(_)) = (files.heatmap, &lists) {
        println!("wrote {}", p.display());
    }
    Ok(())
}

fn bench_specialization(request: &AdapterRequest, a: &BenchArgs) -> Result<()> {
    use tilelight::bench::specialization;
    let lights = *a.lights.first().context("--lights needs a value")?;
    let ctx = GpuContext::new(request)?;
    eprintln!(
        "specialization: 6 scenes × 2 pipelines at {}×{}, {lights} lights, 2 + {} frames each",
        a.width, a.height, a.frames
    );
    let t0 = Instant::now();
    let rows = specialization::run(&ctx, a.width, a.height, lights, a.frames, a.seed)?;
    println!(
        "adapter: {}; {}×{}; stress scene with {lights} point/spot lights; tiled, 16 px; median of {} frames; \
         each cell specialized / general",
        ctx.adapter_name(),
        a.width,
        a.height,
        a.frames
    );
    print!("{}", specialization::table(&rows));
    println!("took {:.0} s", t0.elapsed().as_secs_f64());
    if let Some(path) = &a.json {
        let json = specialization::to_json(&ctx.adapter_name(), a.width, a.height, lights, &rows);
        std::fs::write(path, serde_json::to_string_pretty(&json)?)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn bench(request: &AdapterRequest, a: BenchArgs) -> Result<()> {
    use tilelight::bench::{self, BenchScene, Density};
    if a.specialization {
        return bench_specialization(request, &a);
    }
    let lighting: Vec<LightingMode> = a
        .lighting
        .iter()
        .map(|l| match l {
            LightingArg::Tiled => LightingMode::Tiled,
            LightingArg::Brute => LightingMode::BruteForce,
        })
        .collect();
    if let Some(t) = a.tile.iter().find(|t| !tilelight::binning::TILE_SIZES.contains(t)) {
        bail!("--tile {t}: tile sides are {:?}", tilelight::binning::TILE_SIZES);
    }
    if a.lights.is_empty() || a.tile.is_empty() {
        bail!("--lights and --tile need at least one value");
    }
    if !(a.brute_max_s.is_finite() && a.brute_max_s >= 0.0) {
        bail!("--brute-max-s must be finite and ≥ 0, got {}", a.brute_max_s);
    }
    let scenes: Vec<BenchScene> = a
        .scene
        .iter()
        .map(|s| match s {
            BenchSceneArg::Stress => BenchScene::Stress,
            BenchSceneArg::Sphere => BenchScene::Sphere,
        })
        .collect();
    let densities: Vec<Density> = a
        .density
        .iter()
        .map(|d| match d {
            DensityArg::Fixed => Density::Fixed,
            DensityArg::Radius => Density::Radius,
        })
        .collect();
    let moving: &[bool] = if a.moving { &[false, true] } else { &[false] };
    let (cases, width, height, brute_max_s) = if a.full {
        (bench::full_cases(), 1280, 720, a.brute_max_s.max(120.0))
    } else {
        (bench::product(&scenes, &a.lights, &a.tile, &lighting, &densities, moving), a.width, a.height, a.brute_max_s)
    };
    if width == 0 || height == 0 {
        bail!("--width and --height must be > 0");
    }
    let opts =
        bench::BenchOptions { cases, width, height, frames: a.frames, warmup: a.warmup, brute_max_s, seed: a.seed };
    let ctx = GpuContext::new(request)?;
    eprintln!(
        "{} cases at {width}×{height}, {} + {} frames each; expected to take about {:.0} s on llvmpipe",
        opts.cases.len(),
        opts.warmup,
        opts.frames,
        bench::estimate_run_s(&opts)
    );
    let run = bench::run(&ctx, &opts)?;
    println!(
        "adapter: {}; {width}×{height}; median of {} frames after {} warm-up",
        run.adapter, opts.frames, opts.warmup
    );
    print!("{}", bench::report::table(&run.rows));
    println!("took {:.0} s", run.elapsed.as_secs_f64());
    if let Some(p) = &a.json {
        let json = bench::report::to_json(&run.adapter, width, height, &run.rows);
        std::fs::write(p, serde_json::to_string_pretty(&json)?).with_context(|| format!("writing {}", p.display()))?;
        println!("wrote {}", p.display());
    }
    if let Some(p) = &a.csv {
        std::fs::write(p, bench::report::to_csv(&run.rows)).with_context(|| format!("writing {}", p.display()))?;
        println!("wrote {}", p.display());
    }
    if let Some(dir) = &a.plots {
        for p in bench::plots::write_plots(dir, &run.adapter, width, height, &run.rows)? {
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}

/// The glTF commands: `render FILE` and `info FILE` (kept apart from the built-in scenes).
mod gltf_cli {
    use std::path::Path;

    use anyhow::{Context, Result};
    use tilelight::gltf::{load as load_gltf, scatter_lights, LoadOptions};
    use tilelight::Scene;

    fn print_log(loaded: &tilelight::gltf::Loaded) {
        for n in &loaded.notes {
            eprintln!("note: {n}");
        }
        for w in &loaded.warnings {
            eprintln!("warning: {w}");
        }
    }

    /// The file's scene, with its warnings printed to stderr.
    pub fn load(
        path: &Path,
        camera: Option<usize>,
        add_lights: usize,
        seed: u64,
        width: u32,
        height: u32,
    ) -> Result<Scene> {
        let options = LoadOptions { camera, aspect: width as f64 / height.max(1) as f64, ..Default::default() };
        let loaded = load_gltf(path, &options).context("cannot load the glTF file")?;
        print_log(&loaded);
        let mut scene = loaded.scene;
        if add_lights > 0 {
            match loaded.bounds {
                Some(b) => {
                    scatter_lights(&mut scene, b, add_lights, seed);
                    eprintln!("note: added {add_lights} point/spot lights in the scene's bounds (seed {seed})");
                }
                None => eprintln!("warning: --add-lights ignored: the file has no geometry to scatter lights in"),
            }
        }
        Ok(scene)
    }

    pub fn info(path: &Path) -> Result<()> {
        let loaded = load_gltf(path, &LoadOptions::default()).context("cannot load the glTF file")?;
        let c = &loaded.contents;
        println!("{}", path.display());
        for (title, lines) in [
            ("meshes", &c.meshes),
            ("materials (as Blinn-Phong)", &c.materials),
            ("textures", &c.textures),
            ("lights", &c.lights),
            ("cameras", &c.cameras),
            ("other", &c.other),
        ] {
            println!("{title}: {}", lines.len());
            for l in lines {
                println!("  {l}");
            }
        }
        let s = &loaded.scene;
        println!(
            "scene: {} meshes, {} instances, {} materials, {} lights",
            s.meshes.len(),
            s.instances.len(),
            s.materials.len(),
            s.lights.len()
        );
        match loaded.bounds {
            Some((lo, hi)) => println!("bounds: {:?} .. {:?}", lo.to_array(), hi.to_array()),
            None => println!("bounds: none (no geometry)"),
        }
        println!("skipped or substituted: {}", if loaded.warnings.is_empty() { "nothing" } else { "" });
        for w in &loaded.warnings {
            println!("  {w}");
        }
        for n in &loaded.notes {
            println!("note: {n}");
        }
        Ok(())
    }
}
