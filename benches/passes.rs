//! Criterion benches of the binning and lighting passes (GPU time from
//! timestamp queries, fed to criterion through `iter_custom`), on the
//! benchmark's stress scene at fixed density, 640×360. One device, one
//! renderer per group. For whole frames, CPU and wall times and the sweeps
//! of BENCHMARKS.md, use `tilelight bench`.
//!
//!     cargo bench --bench passes

use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use tilelight::headless::Offscreen;
use tilelight::low_level::bench::scenes::{build, BenchScene, Density};
use tilelight::low_level::binning::LightingMode;
use tilelight::{AdapterRequest, GpuContext, PassTimes, RenderSettings, Renderer};

const W: u32 = 640;
const H: u32 = 360;

/// Sums `pick` of the pass times of `iters` frames of `lights` lights.
fn gpu_time(
    ctx: &GpuContext,
    settings: RenderSettings,
    lights: usize,
    pick: fn(&PassTimes) -> f64,
) -> impl FnMut(u64) -> Duration + '_ {
    let scene = build(BenchScene::Stress, Density::Fixed, lights, 1).scene;
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue, settings).expect("renderer");
    renderer.load_scene(&scene).expect("load");
    let target = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
    // Warm-up: pipelines compile, lists grow to their size.
    for _ in 0..2 {
        renderer.render(&scene, &target.target()).expect("render");
    }
    move |iters| {
        let mut total = Duration::ZERO;
        for _ in 0..iters {
            renderer.render(&scene, &target.target()).expect("render");
            let t = renderer.read_pass_times().expect("timestamps").expect("the adapter has TIMESTAMP_QUERY");
            total += Duration::from_secs_f64(pick(&t) * 1e-3);
        }
        total
    }
}

fn passes(c: &mut Criterion) {
    let ctx = GpuContext::new(&AdapterRequest::from_env()).expect("a GPU adapter (see README: lavapipe)");
    let mut binning = c.benchmark_group(format!("binning (bounds + binning), stress fixed density, {W}x{H}"));
    // Flat sampling: 10 samples of equal iteration counts, not criterion's 55 iterations at least.
    binning.sample_size(10).sampling_mode(SamplingMode::Flat);
    binning.warm_up_time(Duration::from_millis(200)).measurement_time(Duration::from_secs(2));
    for lights in [1024, 16_384] {
        for tile in [8, 16, 32] {
            let settings = RenderSettings { tile_size: tile, ..Default::default() };
            let mut f = gpu_time(&ctx, settings, lights, |t| t.bounds_ms + t.binning_ms);
            binning.bench_function(BenchmarkId::new(format!("tile {tile}"), lights), |b| b.iter_custom(&mut f));
        }
    }
    binning.finish();
    let mut lighting = c.benchmark_group(format!("lighting pass, stress fixed density, {W}x{H}"));
    lighting.sample_size(10).sampling_mode(SamplingMode::Flat);
    lighting.warm_up_time(Duration::from_millis(200)).measurement_time(Duration::from_secs(2));
    for lights in [64, 1024, 16_384] {
        let mut f = gpu_time(&ctx, RenderSettings::default(), lights, |t| t.lighting_ms);
        lighting.bench_function(BenchmarkId::new("tiled, tile 16", lights), |b| b.iter_custom(&mut f));
    }
    for lights in [16, 64] {
        let settings = RenderSettings { lighting: LightingMode::BruteForce, ..Default::default() };
        let mut f = gpu_time(&ctx, settings, lights, |t| t.lighting_ms);
        lighting.bench_function(BenchmarkId::new("brute force", lights), |b| b.iter_custom(&mut f));
    }
    lighting.finish();
}

criterion_group!(benches, passes);
criterion_main!(benches);
