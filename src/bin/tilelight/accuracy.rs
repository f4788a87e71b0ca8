//! `tilelight accuracy`: every approximation switch against the f64 exact model; the
//! table on stdout, JSON, markdown, a frontier plot and FLIP maps under `--out`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};

use tilelight::low_level::accuracy::{plot, run as measure};
use tilelight::{AdapterRequest, GpuContext};

use crate::scene::SceneOptions;

#[derive(clap::Args)]
pub struct AccuracyArgs {
    #[command(flatten)]
    scene: SceneOptions,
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
}

/// The table on stdout, the files under `--out`; an error when a switch leaves its own model's bound.
pub fn run(request: &AdapterRequest, a: &AccuracyArgs) -> Result<()> {
    let (width, height, out, segments) = (a.width, a.height, &a.out, &a.gouraud_segments);
    if width == 0 || height == 0 {
        bail!("--width and --height must be > 0");
    }
    let scene = a.scene.load(width, height)?;
    scene.validate().context("the scene is invalid")?;
    let ctx = GpuContext::new(request)?;
    let t0 = Instant::now();
    let name = a.scene.name();
    let opts = measure::Options {
        width,
        height,
        frames: a.frames.max(1),
        gouraud_segments: segments.clone(),
        diff_dir: Some(out.join("diff")),
        label: name.clone(),
    };
    let rows = measure::run(&ctx, &scene, &measure::switches(segments), &opts)?;
    let wall = t0.elapsed().as_secs_f64();
    let table = measure::markdown(&rows);
    let lights = scene.lights.iter().filter(|l| l.on).count();
    let header = format!(
        "scene {name}, {}×{}, {lights} lights; adapter {}; median of {} frames per switch; {:.1} s",
        width,
        height,
        ctx.adapter_name(),
        opts.frames,
        wall
    );
    println!("{header}\n");
    print!("{table}");
    measure::write(&out.join("accuracy.md"), &format!("{header}\n\n{table}"))?;
    let meta = serde_json::json!({"scene": name, "width": width, "height": height, "lights": lights,
        "adapter": ctx.adapter_name(), "frames": opts.frames, "wall_s": wall});
    measure::write(&out.join("accuracy.json"), &serde_json::to_string_pretty(&measure::json(&rows, meta))?)?;
    let plot_path = out.join("frontier.png");
    match plot::frontier(&plot_path, &format!("accuracy vs time: {name} {}×{}", width, height), &rows) {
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
