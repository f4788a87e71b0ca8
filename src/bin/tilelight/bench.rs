//! `tilelight bench`: the sweep of light counts, tile sides and lighting modes, or
//! (`--specialization`) the specialized pipelines against the general one.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};

use tilelight::low_level::bench::{self, specialization, BenchScene, Density};
use tilelight::{AdapterRequest, GpuContext, LightingMode};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scenes (comma list).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "stress")]
    scene: Vec<BenchScene>,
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
    lighting: Vec<LightingMode>,
    /// Fixed light density, fixed light radius, or both (comma list).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "radius")]
    density: Vec<Density>,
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

fn run_specialization(request: &AdapterRequest, a: &BenchArgs) -> Result<()> {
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

pub fn run(request: &AdapterRequest, a: &BenchArgs) -> Result<()> {
    if a.specialization {
        return run_specialization(request, a);
    }
    if let Some(t) = a.tile.iter().find(|t| !tilelight::low_level::binning::TILE_SIZES.contains(t)) {
        bail!("--tile {t}: tile sides are {:?}", tilelight::low_level::binning::TILE_SIZES);
    }
    if a.lights.is_empty() || a.tile.is_empty() {
        bail!("--lights and --tile need at least one value");
    }
    if !(a.brute_max_s.is_finite() && a.brute_max_s >= 0.0) {
        bail!("--brute-max-s must be finite and ≥ 0, got {}", a.brute_max_s);
    }
    let moving: &[bool] = if a.moving { &[false, true] } else { &[false] };
    let (cases, width, height, brute_max_s) = if a.full {
        (bench::full_cases(), 1280, 720, a.brute_max_s.max(120.0))
    } else {
        (
            bench::product(&a.scene, &a.lights, &a.tile, &a.lighting, &a.density, moving),
            a.width,
            a.height,
            a.brute_max_s,
        )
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
