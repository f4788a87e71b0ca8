//! `tilelight soak`: one renderer over N random frames (scene, lights, settings, size, glTF
//! reloads, big frames), every frame finite, every K-th against the f64 reference, memory
//! watched; JSON and a memory plot. Exit 1 when the run fails (see `Summary::failures`).

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use tilelight::low_level::soak::{self, Options};
use tilelight::{AdapterRequest, GpuContext};

#[derive(clap::Args)]
pub struct SoakArgs {
    /// Random frames (besides the warm-up and the two settle phases of the small scene).
    #[arg(long, default_value_t = 10_000)]
    frames: usize,
    /// Seeds every random choice: the same seed, the same run.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Every frame's memory and the summary, as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Memory over frames as a PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Every K-th random frame is checked against the f64 reference at 96×54 (0: none).
    #[arg(long, default_value_t = 25)]
    check_every: usize,
    /// A big frame every this many random frames, alternately many lights and a big target (0: none).
    #[arg(long, default_value_t = 300)]
    big_every: usize,
    /// Point and spot lights of the big light frames.
    #[arg(long, default_value_t = 1_000_000)]
    big_lights: usize,
    /// Width of the big target frames.
    #[arg(long, default_value_t = 1920)]
    big_width: u32,
    /// Height of the big target frames.
    #[arg(long, default_value_t = 1080)]
    big_height: u32,
    /// The tile sizes the run switches between (comma list; each is a pipeline to warm up).
    #[arg(long, value_delimiter = ',', default_values_t = [8u32, 16, 32])]
    tile_sizes: Vec<u32>,
    /// glTF files (.gltf, .glb) to load and reload; default: $TILELIGHT_GLTF_SAMPLES if set.
    #[arg(long)]
    gltf_dir: Option<PathBuf>,
}

pub fn run(request: &AdapterRequest, a: &SoakArgs) -> Result<()> {
    if a.big_width == 0 || a.big_height == 0 {
        bail!("--big-width and --big-height must be > 0");
    }
    let gltf_dir = a.gltf_dir.clone().or_else(|| std::env::var_os("TILELIGHT_GLTF_SAMPLES").map(PathBuf::from));
    let options = Options {
        frames: a.frames,
        seed: a.seed,
        check_every: a.check_every,
        big_every: a.big_every,
        big_lights: a.big_lights,
        big_size: (a.big_width, a.big_height),
        gltf_dir,
        tile_sizes: a.tile_sizes.clone(),
        ..Options::default()
    };
    if let Some(t) = options.tile_sizes.iter().find(|t| !tilelight::low_level::binning::TILE_SIZES.contains(t)) {
        bail!("--tile-sizes: {t} is not one of {:?}", tilelight::low_level::binning::TILE_SIZES);
    }
    let ctx = GpuContext::new(request)?;
    eprintln!("adapter: {}", ctx.adapter_name());
    let started = std::time::Instant::now();
    let bar = ProgressBar::new(0)
        .with_style(ProgressStyle::with_template("{bar:30} frame {pos}/{len} [{elapsed_precise}, {eta} left] {msg}")?);
    // Without a terminal (a log file, CI) the bar is hidden: a plain line every 250 frames instead.
    let plain = !std::io::stderr().is_terminal();
    let report = soak::run(&ctx, &options, &mut |p| {
        if plain && (p.done % 250 == 0 || p.done == p.total) {
            let f = p.last;
            eprintln!(
                "frame {}/{} [{:.0} s]: {} {} {}×{}, {} lights, {} GPU bytes, RSS {:?}",
                p.done,
                p.total,
                started.elapsed().as_secs_f64(),
                f.phase,
                f.scene,
                f.width,
                f.height,
                f.lights,
                f.gpu_bytes,
                f.rss_bytes
            );
        }
        bar.set_length(p.total as u64);
        bar.set_position(p.done as u64);
        let f = p.last;
        bar.set_message(format!(
            "{} {} {}×{}, {} lights, {:.1} MiB",
            f.phase,
            f.scene,
            f.width,
            f.height,
            f.lights,
            f.gpu_bytes as f64 / 1048576.0
        ));
        if let Some(e) = &p.last.error {
            bar.println(format!("frame {}: {e}", p.last.frame));
        }
    })?;
    bar.finish_and_clear();
    let s = &report.summary;
    let mib = |b: u64| b as f64 / 1048576.0;
    let opt_mib = |b: Option<u64>| b.map_or("n/a".to_string(), |b| format!("{:.1} MiB", mib(b)));
    println!(
        "tilelight soak: {} random frames, seed {}, {:.0} s; adapter {}",
        s.soak_frames, s.seed, s.wall_s, s.adapter
    );
    println!(
        "renderer GPU bytes: baseline {:.2} MiB, peak {:.1} MiB, final {:.2} MiB ({:.3}× the baseline)",
        mib(s.baseline_gpu_bytes),
        mib(s.peak_gpu_bytes),
        mib(s.final_gpu_bytes),
        s.final_over_baseline()
    );
    println!(
        "wgpu device bytes: baseline {}, final {}; RSS: baseline {}, peak {}, final {}",
        opt_mib(s.baseline_wgpu_bytes),
        opt_mib(s.final_wgpu_bytes),
        opt_mib(s.baseline_rss_bytes),
        opt_mib(s.peak_rss_bytes),
        opt_mib(s.final_rss_bytes)
    );
    println!(
        "{} big frames, {} scene loads ({} glTF), {} reference checks (worst error/bound {:.3}), {} non-finite frames, {} errors",
        s.big_frames, s.scene_loads, s.gltf_loads, s.reference_checks, s.worst_bound_ratio, s.nonfinite_frames, s.errors
    );
    let list = |r: &[(&str, u64)]| r.iter().map(|(k, v)| format!("{k} {:.2}", mib(*v))).collect::<Vec<_>>().join(", ");
    println!("at the baseline (MiB): {}", list(&s.baseline_resources));
    println!("at the end (MiB): {}", list(&s.final_resources));
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&report.to_json())?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &a.plot {
        soak::plot::memory(path, &report)?;
        println!("wrote {}", path.display());
    }
    let failures = s.failures();
    if !failures.is_empty() {
        bail!("the soak failed: {}", failures.join("; "));
    }
    Ok(())
}
