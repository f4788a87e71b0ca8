//! `tilelight` command line: `info`, `render`, `diff`, `check-dump`, `bench`, `accuracy` and `soak`,
//! one module each; the scene options `render` and `accuracy` share live in `scene`.

mod accuracy;
mod bench;
mod camera_file;
mod check;
mod diff;
mod info;
mod render;
mod scene;
mod soak;
#[cfg(feature = "viewer")]
mod view;

use anyhow::Result;
use clap::{Parser, Subcommand};

use tilelight::AdapterRequest;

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

#[derive(Subcommand)]
enum Command {
    /// The stress benchmark: per-pass GPU, CPU and wall times over light counts, tile sizes and
    /// lighting modes (with no case option, the default run: about a minute on llvmpipe).
    Bench(bench::BenchArgs),
    /// List adapters; print the chosen one's backend, features and limits.
    /// With a FILE: list what the glTF file holds and what will be skipped.
    Info(info::InfoArgs),
    /// Render a built-in scene or a glTF file to PNG (and optionally EXR and a G-buffer dump),
    /// or against a golden image (--expect).
    Render(render::RenderArgs),
    /// Compare two PNGs (FLIP) or two EXRs (absolute error, PSNR); exit 0 within the
    /// tolerance, 1 outside it, 2 on unreadable or mismatched input.
    Diff(diff::DiffArgs),
    /// Check a tiled frame's dump (`render --dump`) from its files alone: every list holds
    /// its tile's or cluster's exact set; exit 0 when it does, 1 when not, 2 on a bad dump.
    CheckDump(check::CheckArgs),
    /// Every approximation switch against the f64 exact model and its own
    /// model: errors beside GPU time per pass (markdown on stdout, JSON, a
    /// frontier plot and FLIP difference images under --out).
    Accuracy(accuracy::AccuracyArgs),
    /// One renderer over thousands of random frames (scenes, lights, settings, sizes, glTF
    /// reloads, big frames): every frame finite, every K-th against the f64 reference, GPU
    /// memory back to the baseline at the end (JSON and a memory plot).
    Soak(soak::SoakArgs),
    /// The scene live in a window (X11): orbit and fly cameras, keys for the lights, the
    /// lighting, tiles and culling, the heatmap; scripted runs and screenshots for tests.
    #[cfg(feature = "viewer")]
    View(view::ViewArgs),
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let request = AdapterRequest { backend: cli.backend, adapter: cli.adapter }.or_env();
    match cli.command {
        Command::Info(args) => info::run(&request, &args),
        Command::Accuracy(args) => accuracy::run(&request, &args),
        Command::Bench(args) => bench::run(&request, &args),
        Command::Render(args) => render::run(&request, &args),
        Command::Soak(args) => soak::run(&request, &args),
        #[cfg(feature = "viewer")]
        Command::View(args) => view::run(&request, &args),
        Command::Diff(args) => std::process::exit(diff::run(&args)),
        Command::CheckDump(args) => std::process::exit(check::run(&args)),
    }
}
