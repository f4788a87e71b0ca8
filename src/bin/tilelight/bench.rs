//! `tilelight bench`: the sweep of light counts, tile sides and lighting modes, or
//! (`--specialization`) the specialized pipelines against the general one.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use tilelight::low_level::bench::culling::{self as culling_cmp, CullingScene};
use tilelight::low_level::bench::{self, specialization, BenchScene, Density, Feed, LightSource, Motion};
use tilelight::low_level::binning::Culling;
use tilelight::{AdapterRequest, GpuContext, LightingMode};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scenes (comma list). [default: stress, with any other case option; with none, the default run]
    #[arg(long, value_enum, value_delimiter = ',')]
    scene: Option<Vec<BenchScene>>,
    /// Point/spot light counts (comma list). [default: 8,64,512,4096,32768, with any other case option]
    #[arg(long, value_delimiter = ',')]
    lights: Option<Vec<usize>>,
    #[arg(long, default_value_t = 1280)]
    width: u32,
    #[arg(long, default_value_t = 720)]
    height: u32,
    /// Tile sides (comma list of 8, 16, 32). [default: 16]
    #[arg(long, value_delimiter = ',')]
    tile: Option<Vec<u32>>,
    /// Lighting modes (comma list). [default: tiled, with any other case option]
    #[arg(long, value_enum, value_delimiter = ',')]
    lighting: Option<Vec<LightingMode>>,
    /// Fixed light density, fixed light radius, or both (comma list). [default: radius, with any other case option]
    #[arg(long, value_enum, value_delimiter = ',')]
    density: Option<Vec<Density>>,
    /// What moves between frames (comma list): none, camera (it orbits; lights still), some
    /// (1,000 lights move), all (every light moves). [default: none]
    #[arg(long, value_enum, value_delimiter = ',')]
    motion: Option<Vec<Motion>>,
    /// How the lights reach the renderer: handles (Renderer::lights_mut, what moved is
    /// changed) or scene (scene.lights, which the renderer compares light by light each frame).
    #[arg(long, value_enum, default_value_t = Feed::Handles)]
    feed: Feed,
    /// Where the point and spot lights come from: cpu (the light set, fed as --feed says) or gpu
    /// (records written once into the renderer's GPU-written light buffer, as a host's compute
    /// shader would; validated on the GPU every frame; moving lights are skipped).
    #[arg(long, value_enum, default_value_t = LightSource::Cpu)]
    light_source: LightSource,
    /// With --light-source gpu: the buffer's capacity, at least each case's light count (what
    /// headroom costs: the frame is planned for the capacity). [default: the light count]
    #[arg(long)]
    gpu_capacity: Option<u32>,
    /// Tinted glass panes (BLEND materials) over each scene: its transparent layers, timed in
    /// the `layers` column; a tiled frame with layers runs cluster lists.
    #[arg(long, default_value_t = 0)]
    panes: usize,
    /// Shorthand for --motion none,all.
    #[arg(long, conflicts_with = "motion")]
    moving: bool,
    /// Timed frames per case (the median is reported). [default: 5; the default run: 2]
    #[arg(long)]
    frames: Option<usize>,
    /// Untimed frames before them. [default: 2; the default run: 1]
    #[arg(long)]
    warmup: Option<usize>,
    /// Skip brute force where a frame is estimated to take longer (seconds; --full: at least 120).
    #[arg(long, default_value_t = 2.0)]
    brute_max_s: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run the cases BENCHMARKS.md's targets need instead of the lists (1280×720; long). Its
    /// cases and size are fixed: a case or size option beside it is an error, not ignored.
    #[arg(long, conflicts_with_all = ["scene", "lights", "width", "height", "tile", "lighting", "density", "motion", "moving"])]
    full: bool,
    /// Instead of the sweep: each scene kind (only directional, only point, only spot, a mix,
    /// no specular, no light ambient) with its specialized and with the general pipelines, on
    /// the stress scene with the first --lights count.
    #[arg(long)]
    specialization: bool,
    /// Instead of the sweep: these culling strategies side by side (comma list), their frames
    /// interleaved, on --culling-scene (each at its own light count unless --lights gives one)
    /// and --gltf files: list entries against exact entries, entries visited against those
    /// contributing per lit pixel, pass and wall times; --plots writes a map per scene of
    /// entries visited minus contributing at each pixel, the strategies side by side. `auto`
    /// is one more: its row says which strategy each timed frame ran.
    #[arg(long, value_enum, value_delimiter = ',', conflicts_with_all = [
        "specialization", "full", "csv", "scene", "lighting", "density", "motion", "moving", "feed",
        "light_source", "gpu_capacity", "brute_max_s",
    ])]
    culling: Option<Vec<Culling>>,
    /// With --culling: the built-in scenes (comma list). [default: all four, unless --gltf is given]
    #[arg(long, value_enum, value_delimiter = ',', requires = "culling")]
    culling_scene: Option<Vec<CullingScene>>,
    /// With --culling: glTF files to compare on too (comma list); with --add-lights N, N lights scattered in each.
    #[arg(long, value_delimiter = ',', requires = "culling")]
    gltf: Option<Vec<PathBuf>>,
    /// With --gltf: point and spot lights added in each file's bounds (seeded by --seed).
    #[arg(long, default_value_t = 0, requires = "gltf")]
    add_lights: usize,
    /// Write the rows as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write the rows as CSV (the sweep's; not with --culling, whose rows are in --json).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write PNG plots into this directory.
    #[arg(long)]
    plots: Option<PathBuf>,
}

fn run_specialization(request: &AdapterRequest, a: &BenchArgs) -> Result<()> {
    let lights = a.lights.as_ref().map_or(Some(&512), |l| l.first()).copied().context("--lights needs a value")?;
    let ctx = GpuContext::new(request)?;
    eprintln!(
        "specialization: 6 scenes × 2 pipelines at {}×{}, {lights} lights, 2 + {} frames each",
        a.width,
        a.height,
        a.frames.unwrap_or(5)
    );
    let t0 = Instant::now();
    let rows = specialization::run(&ctx, a.width, a.height, lights, a.frames.unwrap_or(5), a.seed)?;
    println!(
        "adapter: {}; {}×{}; stress scene with {lights} point/spot lights; tiled, 16 px; median of {} frames; \
         each cell specialized / general",
        ctx.adapter_name(),
        a.width,
        a.height,
        a.frames.unwrap_or(5)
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

fn run_culling(request: &AdapterRequest, a: &BenchArgs, strategies: &[Culling]) -> Result<()> {
    if a.width == 0 || a.height == 0 {
        bail!("--width and --height must be > 0");
    }
    let tile = match a.tile.as_deref() {
        None => 16,
        Some([t]) if tilelight::low_level::binning::TILE_SIZES.contains(t) => *t,
        Some(t) => bail!("--culling takes one --tile of {:?}, got {t:?}", tilelight::low_level::binning::TILE_SIZES),
    };
    let lights = match a.lights.as_deref() {
        None => None,
        Some([n]) => Some(*n),
        Some(l) => bail!("--culling takes at most one --lights count, got {l:?}"),
    };
    let builtins = match (&a.culling_scene, &a.gltf) {
        (Some(s), _) => s.clone(),
        (None, Some(_)) => Vec::new(),
        (None, None) => CullingScene::ALL.to_vec(),
    };
    let mut scenes = Vec::new();
    for s in builtins {
        scenes.push((s.name().to_string(), s.build(lights.unwrap_or(s.default_lights()), a.seed)));
    }
    for path in a.gltf.iter().flatten() {
        let scene = crate::scene::load_file(path, None, a.add_lights, a.seed, a.width, a.height)
            .with_context(|| path.display().to_string())?;
        scenes.push((path.display().to_string(), scene));
    }
    // Where the results go is made (or refused) before the run, not after its minutes.
    if let Some(parent) = a.json.as_deref().and_then(|p| p.parent()).filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
    }
    if let Some(dir) = &a.plots {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let ctx = GpuContext::new(request)?;
    let frames = a.frames.unwrap_or(5);
    let names: Vec<&str> = strategies.iter().map(|c| c.name()).collect();
    eprintln!(
        "culling: {} × {} scene(s) at {}×{}, tile {tile}, {} + {frames} frames each, interleaved",
        names.join(", "),
        scenes.len(),
        a.width,
        a.height,
        a.warmup.unwrap_or(2)
    );
    let t0 = Instant::now();
    let opts = culling_cmp::CullingOptions {
        scenes,
        strategies: strategies.to_vec(),
        width: a.width,
        height: a.height,
        tile,
        frames,
        warmup: a.warmup.unwrap_or(2),
    };
    let (rows, maps) = culling_cmp::run(&ctx, &opts, &mut |name, i, n| {
        eprintln!("[{}/{n}] {name} ({:.0} s so far)", i + 1, t0.elapsed().as_secs_f64());
    })?;
    println!(
        "adapter: {}; {}×{}; tile {tile}; median of {frames} frames per strategy, interleaved",
        ctx.adapter_name(),
        a.width,
        a.height
    );
    print!("{}", culling_cmp::table(&rows));
    for v in culling_cmp::auto_verdicts(&rows) {
        println!("{v}");
    }
    println!("took {:.0} s", t0.elapsed().as_secs_f64());
    if let Some(path) = &a.json {
        let json = serde_json::json!({
            "adapter": ctx.adapter_name(), "width": a.width, "height": a.height, "tile": tile, "frames": frames,
            "rows": rows.iter().map(culling_cmp::CullingRow::to_json).collect::<Vec<_>>(),
        });
        std::fs::write(path, serde_json::to_string_pretty(&json)?)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    if let Some(dir) = &a.plots {
        let mut scene_names: Vec<&str> = Vec::new();
        for m in &maps {
            if !scene_names.contains(&m.scene.as_str()) {
                scene_names.push(&m.scene);
            }
        }
        for (k, name) in scene_names.iter().enumerate() {
            let of_scene: Vec<_> = maps.iter().filter(|m| m.scene == *name).collect();
            let Some(img) = culling_cmp::waste_picture(&of_scene) else { continue };
            let stem: String =
                name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
            let file = dir.join(format!("culling_waste_{k}_{stem}.png"));
            img.save(&file).with_context(|| format!("writing {}", file.display()))?;
            let order: Vec<&str> = of_scene.iter().map(|m| m.culling.name()).collect();
            println!("wrote {} (left to right: {})", file.display(), order.join(", "));
        }
    }
    Ok(())
}

/// Set by the Ctrl-C handler; the run checks it between frames.
static STOP: AtomicBool = AtomicBool::new(false);

/// On the first Ctrl-C (SIGINT) the run stops after the frame in flight and
/// writes what it finished; the handler then gives SIGINT back its default,
/// so a second Ctrl-C ends the process at once. Unix only: elsewhere Ctrl-C
/// ends the run as before, losing its rows.
fn catch_ctrl_c() {
    #[cfg(unix)]
    {
        extern "C" fn on_sigint(_: libc::c_int) {
            STOP.store(true, Ordering::Relaxed);
            // SAFETY: signal() is async-signal-safe; SIG_DFL is a valid disposition.
            unsafe {
                libc::signal(libc::SIGINT, libc::SIG_DFL);
            }
        }
        // SAFETY: the handler only stores to an atomic and calls signal(), both async-signal-safe.
        unsafe {
            libc::signal(libc::SIGINT, on_sigint as extern "C" fn(libc::c_int) as libc::sighandler_t);
        }
    }
}

/// The exit status of a run stopped by Ctrl-C (128 + SIGINT, as shells report it).
const INTERRUPTED_EXIT: i32 = 130;

pub fn run(request: &AdapterRequest, a: &BenchArgs) -> Result<()> {
    if a.specialization {
        return run_specialization(request, a);
    }
    if let Some(strategies) = &a.culling {
        return run_culling(request, a, strategies);
    }
    let tiles = a.tile.clone().unwrap_or_else(|| vec![16]);
    if let Some(t) = tiles.iter().find(|t| !tilelight::low_level::binning::TILE_SIZES.contains(t)) {
        bail!("--tile {t}: tile sides are {:?}", tilelight::low_level::binning::TILE_SIZES);
    }
    if a.lights.as_ref().is_some_and(|l| l.is_empty()) || tiles.is_empty() {
        bail!("--lights and --tile need at least one value");
    }
    if !(a.brute_max_s.is_finite() && a.brute_max_s >= 0.0) {
        bail!("--brute-max-s must be finite and ≥ 0, got {}", a.brute_max_s);
    }
    let motions: Vec<Motion> = match (&a.motion, a.moving) {
        (Some(m), _) if m.is_empty() => bail!("--motion needs at least one value"),
        (Some(m), _) => m.clone(),
        (None, true) => vec![Motion::None, Motion::All],
        (None, false) => vec![Motion::None],
    };
    let default_run = a.scene.is_none()
        && a.lights.is_none()
        && a.tile.is_none()
        && a.lighting.is_none()
        && a.density.is_none()
        && a.motion.is_none()
        && !a.moving;
    let (cases, width, height, brute_max_s, what) = if a.full {
        (bench::full_cases(), 1280, 720, a.brute_max_s.max(120.0), "the full run (BENCHMARKS.md's targets)")
    } else if default_run && !a.full {
        (bench::default_cases(), a.width, a.height, a.brute_max_s, "the default run (--help for the case options)")
    } else {
        let cases = bench::product(
            a.scene.as_deref().unwrap_or(&[BenchScene::Stress]),
            a.lights.as_deref().unwrap_or(&[8, 64, 512, 4096, 32768]),
            &tiles,
            a.lighting.as_deref().unwrap_or(&[LightingMode::Tiled]),
            a.density.as_deref().unwrap_or(&[Density::Radius]),
            &motions,
        );
        (cases, a.width, a.height, a.brute_max_s, "the cases asked for")
    };
    if width == 0 || height == 0 {
        bail!("--width and --height must be > 0");
    }
    // The default run answers in about a minute: fewer frames a case (its heaviest take seconds each on llvmpipe).
    let (frames, warmup) = match default_run && !a.full {
        true => (a.frames.unwrap_or(2), a.warmup.unwrap_or(1)),
        false => (a.frames.unwrap_or(5), a.warmup.unwrap_or(2)),
    };
    let opts = bench::BenchOptions {
        cases,
        width,
        height,
        frames,
        warmup,
        brute_max_s,
        seed: a.seed,
        feed: a.feed,
        light_source: a.light_source,
        gpu_capacity: a.gpu_capacity,
        panes: a.panes,
    };
    anyhow::ensure!(
        a.gpu_capacity.is_none() || a.light_source == LightSource::Gpu,
        "--gpu-capacity sizes the GPU-written lights' buffer: it needs --light-source gpu"
    );
    // Before the device and the probes, so that a Ctrl-C anywhere in the run ends it cleanly.
    catch_ctrl_c();
    let ctx = GpuContext::new(request)?;
    let mut runner = bench::Runner::new(&ctx, &opts)?;
    eprintln!(
        "{}: {} cases at {width}×{height}, {} + {} frames each; timing a probe frame…",
        what,
        opts.cases.len(),
        opts.warmup,
        opts.frames
    );
    let announced = runner.calibrate()?;
    eprintln!(
        "expected to take about {announced:.0} s here (probe frames: this machine's costs are the model's × {:.2} \
         without lights, × {:.2} for the lights); Ctrl-C stops and writes the finished cases",
        runner.scales().fixed,
        runner.scales().lights
    );
    let run = {
        let tty = std::io::stderr().is_terminal();
        let bar = ProgressBar::new(opts.cases.len() as u64)
            .with_style(ProgressStyle::with_template("{bar:30} case {pos}/{len} [{elapsed_precise}] {msg}")?);
        let run = runner.run(&STOP, &mut |p| match p {
            bench::Progress::Frame { frame, frames, label, left_s, .. } => {
                bar.set_message(format!("{label}, frame {}/{frames}, about {left_s:.0} s left", frame + 1));
            }
            bench::Progress::CaseDone { case, cases, label, took_s, left_s } => {
                bar.inc(1);
                if !tty {
                    eprintln!("case {}/{cases} done: {label}, {took_s:.1} s; about {left_s:.0} s left", case + 1);
                }
            }
        })?;
        bar.finish_and_clear();
        run
    };
    let secs = run.elapsed.as_secs_f64();
    if run.interrupted {
        println!(
            "interrupted (Ctrl-C) after {} of {} cases: the table and files hold the finished ones",
            run.rows.len(),
            opts.cases.len()
        );
    }
    println!(
        "adapter: {}; {width}×{height}; median of {} frames after {} warm-up (cases slower than 5 s a frame \
         fewer: tiled 3 after 1, brute force 1; the JSON's `frames` says per row)",
        run.adapter, opts.frames, opts.warmup
    );
    print!("{}", bench::report::LEGEND);
    print!("{}", bench::report::table(&run.rows));
    if run.interrupted {
        println!("stopped after {secs:.0} s (the whole run was announced at {:.0} s)", run.announced_s);
    } else {
        println!(
            "took {secs:.0} s (announced {:.0} s: {:+.0} %)",
            run.announced_s,
            (secs / run.announced_s.max(1e-9) - 1.0) * 100.0
        );
    }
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
    if run.interrupted {
        use std::io::Write;
        std::io::stdout().flush()?;
        std::process::exit(INTERRUPTED_EXIT);
    }
    Ok(())
}
