//! Frame benchmark (a program, not a test): the brute-force lighting pass
//! against the light count, on the stress scene. GPU times come from
//! timestamp queries; each row is the median of `--frames` frames after one
//! warm-up frame. Prints a table and writes target/bench/frame.json.
//!
//!     cargo bench --bench frame -- [--width 640] [--height 360] [--frames 9] [--lights 0,8,64,512,2048]

use std::time::Instant;

use tilelight::builtin::{stress, StressParams};
use tilelight::headless::Offscreen;
use tilelight::{AdapterRequest, GpuContext, RenderSettings, Renderer};

fn arg<T: std::str::FromStr>(name: &str, default: T) -> T {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let width = arg("--width", 640u32);
    let height = arg("--height", 360u32);
    let frames = arg("--frames", 9usize).max(1);
    let lights: Vec<usize> = arg("--lights", "0,8,64,512,2048".to_string())
        .split(',')
        .map(|s| s.trim().parse())
        .collect::<Result<_, _>>()?;
    let ctx = GpuContext::new(&AdapterRequest::from_env())?;
    let adapter = ctx.adapter_name();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default())?;
    if !renderer.has_timestamps() {
        anyhow::bail!("the adapter {adapter} has no TIMESTAMP_QUERY: GPU times cannot be measured");
    }
    let target = Offscreen::new(&ctx.device, width, height, wgpu::TextureFormat::Rgba8UnormSrgb);
    println!("adapter: {adapter}; {width}×{height}; median of {frames} frames");
    println!("| lights | G-buffer ms | lighting ms | output ms | total ms | lighting ns/(light·px) |");
    println!("|---:|---:|---:|---:|---:|---:|");
    let mut rows = Vec::new();
    for &n in &lights {
        let scene = stress(StressParams { lights: n, ..Default::default() });
        renderer.load_scene(&scene)?;
        renderer.render(&scene, &target.target())?; // warm-up: pipeline compile, first touch
        renderer.read_pass_times()?;
        let (mut g, mut l, mut o) = (Vec::new(), Vec::new(), Vec::new());
        let t0 = Instant::now();
        for _ in 0..frames {
            renderer.render(&scene, &target.target())?;
            let t = renderer.read_pass_times()?.expect("timestamps");
            g.push(t.gbuffer_ms);
            l.push(t.lighting_ms);
            o.push(t.output_ms);
        }
        eprintln!("  {n} lights: {frames} frames in {:.1} s", t0.elapsed().as_secs_f64());
        let (g, l, o) = (median(&mut g), median(&mut l), median(&mut o));
        let per =
            if n > 0 { format!("{:.3}", l * 1e6 / (n as f64 * width as f64 * height as f64)) } else { "-".into() };
        println!("| {n} | {g:.3} | {l:.3} | {o:.3} | {:.3} | {per} |", g + l + o);
        rows.push(serde_json::json!({"lights": n, "gbuffer_ms": g, "lighting_ms": l, "output_ms": o}));
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir)?;
    let json =
        serde_json::json!({"adapter": adapter, "width": width, "height": height, "frames": frames, "rows": rows});
    std::fs::write(dir.join("frame.json"), serde_json::to_string_pretty(&json)?)?;
    println!("wrote {}", dir.join("frame.json").display());
    Ok(())
}
