//! `tilelight bench`: the stress benchmark. Sweeps light counts, tile sizes,
//! tiled against brute-force lighting, fixed light range against fixed light
//! density, and what moves between frames (nothing, the camera, 1,000 lights, every light), on the
//! `stress` or `sphere` scene; reports per case the median over K frames
//! (after warm-up) of each pass's GPU time (timestamp queries), of the CPU
//! time of the frame (the calling thread's CPU clock from `Renderer::render`'s
//! start to its submit: [`crate::FrameTiming`]), of the wall time the thread
//! spends in `render` (`render_ms`: it never waits for the GPU) and of the wall
//! time of the whole frame (from the scene change to finished GPU work).
//! After the timed frames it reads the last frame's lists back for the list
//! statistics: entries per tile, entries visited per lit pixel, and the
//! light-pixel pairs that really contribute (the f64 test of
//! [`crate::binning::ExactLight::reaches`] on the G-buffer's positions).
//!
//! Writes a Markdown table to stdout and, on request, JSON, CSV and PNG
//! plots (`report`, `plots`).

pub mod culling;
pub mod plots;
pub mod report;
pub mod scenes;
pub mod specialization;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};

use crate::binning::LightingMode;
use crate::headless::Offscreen;
use crate::{GpuContext, RenderSettings, Renderer};
pub use report::Row;
pub use scenes::{BenchScene, Density, Feed, LightSource, Motion};

/// One case of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Case {
    pub scene: BenchScene,
    pub lights: usize,
    pub lighting: LightingMode,
    /// Fine tile side (ignored by brute force, which is run once per tile list).
    pub tile: u32,
    pub density: Density,
    pub motion: Motion,
}

/// What a run measures.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    pub cases: Vec<Case>,
    pub width: u32,
    pub height: u32,
    /// Timed frames per case (the median is reported).
    pub frames: usize,
    /// Untimed frames first: pipelines compile, buffers grow, an overflowing list is redone.
    pub warmup: usize,
    /// Brute force is skipped where its estimated frame would take longer (seconds).
    pub brute_max_s: f64,
    pub seed: u64,
    /// How the lights reach the renderer.
    pub feed: Feed,
    /// Whose lights they are: the CPU's light set, or records in the GPU-written buffer.
    pub light_source: LightSource,
    /// The GPU-written buffer's capacity (None: each case's light count).
    pub gpu_capacity: Option<u32>,
    /// Glass panes over every scene (`builtin::add_panes`): transparent layers.
    pub panes: usize,
}

/// The cartesian product of the lists: brute force once per (scene, lights,
/// density, motion), tiled once per tile size; tiled before brute so a
/// brute-force estimate can use what the tiled case measured.
pub fn product(
    scenes: &[BenchScene],
    lights: &[usize],
    tiles: &[u32],
    lighting: &[LightingMode],
    densities: &[Density],
    motions: &[Motion],
) -> Vec<Case> {
    let mut cases = Vec::new();
    for &scene in scenes {
        for &density in densities {
            for &m in motions {
                for &n in lights {
                    if lighting.contains(&LightingMode::Tiled) {
                        for &tile in tiles {
                            let lighting = LightingMode::Tiled;
                            cases.push(Case { scene, lights: n, lighting, tile, density, motion: m });
                        }
                    }
                    if lighting.contains(&LightingMode::BruteForce) {
                        let lighting = LightingMode::BruteForce;
                        cases.push(Case { scene, lights: n, lighting, tile: tiles[0], density, motion: m });
                    }
                }
            }
        }
    }
    cases
}

/// What the targets of BENCHMARKS.md need, at 1280×720: the sphere scene at
/// 1, 10,000, 100,000 and 1,000,000 lights; the stress scene at fixed density
/// at 1,024, 4,096 and 65,536 lights on every tile size, brute force at 1,024
/// and 4,096, every light moving at 1,024, 65,536 and 1,000,000, and at
/// 1,000,000 the camera moving and 1,000 of the lights moving.
pub fn full_cases() -> Vec<Case> {
    let t = LightingMode::Tiled;
    let b = LightingMode::BruteForce;
    let mut cases = product(
        &[BenchScene::Sphere],
        &[1, 10_000, 100_000, 1_000_000],
        &[16],
        &[t],
        &[Density::Radius],
        &[Motion::None],
    );
    cases.extend(product(&[BenchScene::Sphere], &[100_000], &[8, 32], &[t], &[Density::Radius], &[Motion::None]));
    cases.extend(product(
        &[BenchScene::Stress],
        &[1024, 4096, 65_536],
        &[8, 16, 32],
        &[t],
        &[Density::Fixed],
        &[Motion::None],
    ));
    cases.extend(product(&[BenchScene::Stress], &[1024, 4096], &[16], &[b], &[Density::Fixed], &[Motion::None]));
    cases.extend(product(&[BenchScene::Stress], &[1_000_000], &[16], &[t], &[Density::Fixed], &[Motion::None]));
    cases.extend(product(
        &[BenchScene::Stress],
        &[1024, 65_536, 1_000_000],
        &[16],
        &[t],
        &[Density::Fixed],
        &[Motion::All],
    ));
    cases.extend(product(
        &[BenchScene::Stress],
        &[1_000_000],
        &[16],
        &[t],
        &[Density::Fixed],
        &[Motion::Camera, Motion::Some],
    ));
    cases
}

/// The run `tilelight bench` makes with no case options: what the engine is
/// for, in about a minute on llvmpipe at 1280×720. The stress scene at fixed
/// density (the lights reaching a lit pixel stay about constant, so the rows
/// show cost against light count) at 8, 1,024 and 100,000 lights, tiled beside brute
/// force where a brute-force frame fits `--brute-max-s`, and the sphere scene at
/// 1 and 100,000 lights (Bevy's `many_lights`: their difference is what the
/// lights cost, the figure BENCHMARKS.md holds against Bevy's).
pub fn default_cases() -> Vec<Case> {
    let (t, b) = (LightingMode::Tiled, LightingMode::BruteForce);
    let mut cases =
        product(&[BenchScene::Stress], &[8, 1024, 100_000], &[16], &[t, b], &[Density::Fixed], &[Motion::None]);
    cases.extend(product(&[BenchScene::Sphere], &[1, 100_000], &[16], &[t], &[Density::Radius], &[Motion::None]));
    cases
}

/// The point/spot lights that reach a lit pixel, and the entries a list of
/// a tile `side` pixels wide holds, estimated at `height` pixels high: a
/// tile lists every light whose sphere of range R reaches its footprint, so
/// it holds about `contributing · (1 + t/R)²` entries, t being the tile's
/// side in scene units where the lights are. Fitted to `--full` and default
/// runs on llvmpipe (Vulkan, 2 cores), 1280×720, 2026-12-14: contributing per
/// pixel is 16·N·R²/C on the stress floor (12.1–17.8 measured at fixed
/// density; 394 at 32,768 lights of range 3) and 8.4·10⁻⁶·N·(R/0.3)² on the
/// sphere (0.08–8.37 at 10⁴–10⁶); t of a 16-pixel tile fits 0.86 at 1,024
/// stress lights down to 0.62 at 10⁶, 0.49 on the sphere.
pub fn estimate_lists(case: &Case, height: u32, side: u32) -> (f64, f64) {
    let n = case.lights as f64;
    let r = scenes::light_range(case.scene, case.density, case.lights);
    let side = side as f64 / 16.0 * 720.0 / height.max(1) as f64;
    let (contributing, t) = match case.scene {
        BenchScene::Stress => {
            let doublings = (n.max(1.0) / 1024.0).log2();
            (16.0 * n * r * r / scenes::STRESS_DENSITY_C, side * (0.86 - 0.024 * doublings).clamp(0.3, 1.0))
        }
        BenchScene::Sphere => (8.4e-6 * n * (r / 0.3).powi(2), side * 0.49),
    };
    (contributing, contributing * (1.0 + t / r).powi(2))
}

/// List capacities (coarse, fine entries) a tiled case is expected to need,
/// from [`estimate_lists`] with half again as much room: what the bench
/// reserves ([`Renderer::reserve_lists`]) before a case's first frame.
fn reserve_for(case: &Case, width: u32, height: u32) -> (u32, u32) {
    let grid = crate::TileGrid::for_lights(width, height, case.tile, case.lights.min(u32::MAX as usize) as u32);
    let (_, fine) = estimate_lists(case, height, case.tile);
    let (_, coarse) = estimate_lists(case, height, grid.coarse_size);
    let cap = |per_tile: f64, tiles: usize| (1.5 * per_tile * tiles as f64).min(u32::MAX as f64 / 2.0) as u32;
    (cap(coarse, grid.n_coarse()), cap(fine, grid.n_tiles()))
}

/// Share of the pixels the scene's geometry covers (measured at 1280×720).
fn lit_share(scene: BenchScene) -> f64 {
    match scene {
        BenchScene::Stress => 588_922.0 / 921_600.0,
        BenchScene::Sphere => 1.0,
    }
}

/// Rough cost of one frame (seconds) on the machine the constants were
/// fitted on, for the time a run announces and to give slow cases fewer
/// frames; [`Runner::calibrate`] scales it to the machine it runs on. Fitted
/// to the full run of BENCHMARKS.md (llvmpipe, Vulkan, 2 vCPUs, 1280×720,
/// ec1d52a, 2026-12-17): a frame with no lights 0.32 s a megapixel; tiled
/// lighting 270 ns per contributing entry and 160 ns per other entry a lit
/// pixel visits (a least-squares fit to the stress scene's 11 tiled cases at
/// 1,024–65,536 fixed-density lights, tiles 8–32: each within 12 % of its
/// lighting pass); binning 50 ms, 1 µs a light and 130 ns for each entry of
/// a coarse list that a fine tile tests (from the runs of 2026-12-14; it
/// overestimates this run's binning at a million stress lights 1.7×, where
/// lighting is 5× binning); brute force 130 ns per light·pixel (124.9 s for
/// 1,024 lights at 1280×720).
pub fn estimate_frame_s(case: &Case, width: u32, height: u32) -> f64 {
    let (fixed, lights) = frame_parts(case, width, height);
    fixed + lights
}

/// [`estimate_frame_s`] in its two parts, which machines scale differently
/// ([`Runner::calibrate`] measures both): what a frame costs without lights
/// (the G-buffer, the passes' fixed costs, the output) and what its lights add
/// (binning and shading).
pub fn frame_parts(case: &Case, width: u32, height: u32) -> (f64, f64) {
    let px = width as f64 * height as f64;
    let base = 0.32 * px / 1e6;
    match case.lighting {
        LightingMode::BruteForce => (base, case.lights as f64 * px * BRUTE_NS_PER_PAIR * 1e-9),
        LightingMode::Tiled => {
            let (contributing, visited) = estimate_lists(case, height, case.tile);
            let lit = px * lit_share(case.scene);
            let lighting = lit * (contributing * 270e-9 + (visited - contributing).max(0.0) * 160e-9);
            let grid = crate::TileGrid::for_lights(width, height, case.tile, case.lights.min(u32::MAX as usize) as u32);
            let (_, coarse_list) = estimate_lists(case, height, grid.coarse_size);
            let binning = 0.05 + case.lights as f64 * 1e-6 + grid.n_tiles() as f64 * coarse_list * 130e-9;
            (base, lighting + binning)
        }
    }
}

/// Measured over model seconds on this machine, for each part of a frame ([`frame_parts`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scales {
    /// Of the cost without lights.
    pub fixed: f64,
    /// Of what the lights add.
    pub lights: f64,
}

impl Scales {
    /// The model as fitted (its own machine).
    pub const MODEL: Scales = Scales { fixed: 1.0, lights: 1.0 };

    fn frame_s(&self, case: &Case, width: u32, height: u32) -> f64 {
        let (fixed, lights) = frame_parts(case, width, height);
        self.fixed * fixed + self.lights * lights
    }
}

/// Brute force's cost per light·pixel before a run has measured its own.
const BRUTE_NS_PER_PAIR: f64 = 130.0;

/// A case whose frames are this slow (estimated, seconds) runs fewer frames:
/// brute force one timed frame and no warm-up (it compiles one pipeline and is
/// never redone, which a frame of many seconds hides); tiled one warm-up frame
/// (its first frame grows the lists and is redone) and three timed ones.
const SLOW_FRAME_S: f64 = 5.0;

fn brute_skip(case: &Case, opts: &BenchOptions, ns_per_pair: f64) -> Option<String> {
    if case.lighting != LightingMode::BruteForce {
        return None;
    }
    let px = opts.width as f64 * opts.height as f64;
    let est = case.lights as f64 * px * ns_per_pair * 1e-9;
    (est > opts.brute_max_s).then(|| format!("brute force ≈ {est:.0} s a frame > {} s", opts.brute_max_s))
}

/// Seconds one case takes here: its frames at `scales` ([`Runner::calibrate`])
/// and building its scene; brute force skipped by `ns_here`, its cost per
/// light·pixel on this machine.
fn case_s(opts: &BenchOptions, case: &Case, scales: Scales, ns_here: f64) -> f64 {
    if brute_skip(case, opts, ns_here).is_some() {
        return 0.0;
    }
    let f = scales.frame_s(case, opts.width, opts.height);
    let (frames, warmup) = frames_for(opts, case, f);
    (frames + warmup) as f64 * f + scales.fixed * scene_build_s(case)
}

/// Model seconds to build a case's scene.
fn scene_build_s(case: &Case) -> f64 {
    case.lights as f64 * 2e-6
}

/// Seconds the whole run is expected to take by the model alone (on the
/// machine its constants were fitted on); [`Runner::calibrate`] gives this machine's.
pub fn estimate_run_s(opts: &BenchOptions) -> f64 {
    opts.cases.iter().map(|c| case_s(opts, c, Scales::MODEL, BRUTE_NS_PER_PAIR)).sum()
}

/// Timed and warm-up frames of a case whose frame takes about `frame_s`.
fn frames_for(opts: &BenchOptions, case: &Case, frame_s: f64) -> (usize, usize) {
    match case.lighting {
        _ if frame_s <= SLOW_FRAME_S => (opts.frames, opts.warmup),
        LightingMode::BruteForce => (1, 0),
        LightingMode::Tiled => (opts.frames.min(3), opts.warmup.min(1)),
    }
}

/// What a run produced.
pub struct BenchRun {
    pub adapter: String,
    /// The finished cases, in order (all of them unless `interrupted`).
    pub rows: Vec<Row>,
    pub elapsed: Duration,
    /// What the run announced before its first case (calibrated), seconds.
    pub announced_s: f64,
    /// Stopped (Ctrl-C) before its last case: `rows` holds the cases that finished.
    pub interrupted: bool,
}

/// What a run tells its caller as it goes (the CLI draws a progress bar, or
/// prints a line per case where stderr is not a terminal).
pub enum Progress<'a> {
    /// A frame of case `case` (0-based, of `cases`) is about to start.
    Frame { case: usize, cases: usize, frame: usize, frames: usize, label: &'a str, left_s: f64 },
    /// Case `case` finished in `took_s` (or was skipped).
    CaseDone { case: usize, cases: usize, label: &'a str, took_s: f64, left_s: f64 },
}

/// The case as the progress and the report name it.
pub fn case_label(case: &Case) -> String {
    format!(
        "{} {} lights, {}{}, {} density, motion {}",
        case.scene.name(),
        case.lights,
        case.lighting.name(),
        if case.lighting == LightingMode::Tiled { format!(" tile {}", case.tile) } else { String::new() },
        case.density.name(),
        case.motion.name()
    )
}

/// The cases [`Runner::calibrate`] times (at half the run's size): the sphere
/// with one light (mostly the part without lights: the model gives the
/// lights' fixed binning cost some 40 % of it at 640×360) and 512 stress
/// lights at fixed density (about 16 lights reaching each lit pixel, mostly
/// the lights' part).
const PROBES: [Case; 2] = [
    Case {
        scene: BenchScene::Sphere,
        lights: 1,
        lighting: LightingMode::Tiled,
        tile: 16,
        density: Density::Radius,
        motion: Motion::None,
    },
    Case {
        scene: BenchScene::Stress,
        lights: 512,
        lighting: LightingMode::Tiled,
        tile: 16,
        density: Density::Fixed,
        motion: Motion::None,
    },
];

/// The scales that make the model's parts (fixed, lights) of two probe frames
/// sum to their measured seconds: a 2×2 system, each scale kept within
/// [0.05, 50] (where the probes cannot tell the parts apart, one scale for both).
fn solve_scales(a: (f64, f64), b: (f64, f64), measured: [f64; 2]) -> Scales {
    let det = a.0 * b.1 - a.1 * b.0;
    let one = || {
        let s = ((measured[0] + measured[1]) / (a.0 + a.1 + b.0 + b.1)).clamp(0.05, 50.0);
        Scales { fixed: s, lights: s }
    };
    if det.abs() < 1e-6 * (a.0 * b.1).abs().max(1e-12) {
        return one();
    }
    let fixed = (measured[0] * b.1 - measured[1] * a.1) / det;
    let lights = (a.0 * measured[1] - b.0 * measured[0]) / det;
    if !(fixed.is_finite() && lights.is_finite()) || fixed <= 0.0 || lights <= 0.0 {
        return one();
    }
    Scales { fixed: fixed.clamp(0.05, 50.0), lights: lights.clamp(0.05, 50.0) }
}

/// A run in two steps: [`Runner::calibrate`] times two probe frames on this
/// machine and says how long the run will take; [`Runner::run`] runs the
/// cases, refining that estimate from the cases it finishes.
pub struct Runner<'a> {
    ctx: &'a GpuContext,
    opts: &'a BenchOptions,
    renderer: Renderer,
    target: Offscreen,
    /// This machine's costs against the model's, from the probes.
    scales: Scales,
    started: Instant,
    announced_s: f64,
}

impl<'a> Runner<'a> {
    /// A renderer and target for `opts` on `ctx`'s device.
    pub fn new(ctx: &'a GpuContext, opts: &'a BenchOptions) -> Result<Self> {
        if opts.frames == 0 {
            bail!("--frames must be at least 1");
        }
        if opts.cases.is_empty() {
            bail!("nothing to run: no cases");
        }
        let started = Instant::now();
        let mut renderer = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default())?;
        // A host's frame keeps nothing per light; the list statistics redo the f64 lights from the scene.
        renderer.keep_lights = false;
        if !renderer.has_timestamps() {
            bail!("the adapter {} has no TIMESTAMP_QUERY: GPU pass times cannot be measured", ctx.adapter_name());
        }
        let target = Offscreen::new(&ctx.device, opts.width, opts.height, wgpu::TextureFormat::Rgba8UnormSrgb);
        let announced_s = estimate_run_s(opts);
        Ok(Runner { ctx, opts, renderer, target, scales: Scales::MODEL, started, announced_s })
    }

    /// Renders each probe case three times at half the run's size and takes
    /// the median of the last two (the first compiles pipelines, which the
    /// run's own first frames then do not); the two medians give the two
    /// scales of [`Scales`] (two equations, two unknowns). Returns the seconds
    /// the whole run is expected to take here, the probes included: about 4 s
    /// of them on llvmpipe at 1280×720.
    pub fn calibrate(&mut self) -> Result<f64> {
        let (w, h) = ((self.opts.width / 2).max(16), (self.opts.height / 2).max(16));
        let probe_target = Offscreen::new(&self.ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
        let mut measured = [0.0; 2];
        for (m, probe) in measured.iter_mut().zip(&PROBES) {
            let mut built = scenes::build(probe.scene, probe.density, probe.lights, self.opts.seed);
            self.renderer.load_scene(&built.scene)?;
            self.renderer.settings.lighting = probe.lighting;
            self.renderer.settings.tile_size = probe.tile;
            let (coarse, fine) = reserve_for(probe, w, h);
            self.renderer.reserve_lists(coarse, fine);
            let mut walls = Vec::new();
            for k in 0..3 {
                built.set_frame(k, Motion::None, None);
                let t0 = Instant::now();
                self.renderer.render(&built.scene, &probe_target.target())?;
                self.ctx.device.poll(wgpu::PollType::wait_indefinitely()).context("waiting for the GPU")?;
                if k > 0 {
                    walls.push(t0.elapsed().as_secs_f64());
                }
            }
            *m = report::median(&mut walls);
        }
        self.scales = solve_scales(frame_parts(&PROBES[0], w, h), frame_parts(&PROBES[1], w, h), measured);
        let (opts, scales) = (self.opts, self.scales);
        let ns = BRUTE_NS_PER_PAIR * scales.lights;
        let cases: f64 = opts.cases.iter().map(|c| case_s(opts, c, scales, ns)).sum();
        self.announced_s = self.started.elapsed().as_secs_f64() + cases;
        Ok(self.announced_s)
    }

    /// This machine's costs against the model's ([`Scales::MODEL`] before [`Self::calibrate`]).
    pub fn scales(&self) -> Scales {
        self.scales
    }

    /// Runs every case; between frames it checks `stop` (set by the CLI's
    /// Ctrl-C handler) and, when set, returns the cases finished so far.
    pub fn run(mut self, stop: &AtomicBool, progress: &mut dyn FnMut(Progress)) -> Result<BenchRun> {
        let (ctx, opts) = (self.ctx, self.opts);
        let adapter = ctx.adapter_name();
        let mut rows = Vec::new();
        // Brute force's cost per light·pixel here: the calibrated model's until a brute-force case measures it.
        let mut ns_per_pair = BRUTE_NS_PER_PAIR * self.scales.lights;
        let scales = self.scales;
        let px = opts.width as f64 * opts.height as f64;
        // The scene of the last case, kept while the next one has the same scene, density, count and motion
        // (a still case after a moving one rebuilds: `set_frame` leaves moved lights where they are).
        let mut current: Option<(BenchScene, Density, usize, Motion, scenes::BenchFrameScene)> = None;
        let mut frame_counter = 0u64;
        // Measured and predicted seconds of the finished cases: their ratio corrects what is left.
        let (mut measured_s, mut predicted_s) = (0.0f64, 0.0f64);
        let mut correction = 1.0;
        let cases = opts.cases.len();
        let mut interrupted = false;
        'cases: for (ci, case) in opts.cases.iter().enumerate() {
            let case_start = Instant::now();
            let label = case_label(case);
            let left = |correction: f64, ns: f64, from: usize| -> f64 {
                correction * opts.cases[from..].iter().map(|c| case_s(opts, c, scales, ns)).sum::<f64>()
            };
            let case_here_s = case_s(opts, case, scales, ns_per_pair);
            let range = scenes::light_range(case.scene, case.density, case.lights);
            let mut row = Row {
                scene: case.scene.name().into(),
                lights: case.lights,
                lighting: case.lighting.name().into(),
                tile: (case.lighting == LightingMode::Tiled).then_some(case.tile),
                culling: match case.lighting {
                    LightingMode::Tiled => self.renderer.settings.culling.name().into(),
                    LightingMode::BruteForce => String::new(),
                },
                density: case.density.name().into(),
                range,
                motion: case.motion.name().into(),
                feed: opts.feed.name().into(),
                light_source: opts.light_source.name().into(),
                gpu_capacity: (opts.light_source == LightSource::Gpu)
                    .then(|| opts.gpu_capacity.unwrap_or(0).max(case.lights as u32).max(1)),
                frames: opts.frames,
                ..Default::default()
            };
            let gpu_moving = opts.light_source == LightSource::Gpu && matches!(case.motion, Motion::Some | Motion::All);
            let skip = if gpu_moving {
                Some("GPU-written lights move only by the host's shaders (use --motion none or camera)".to_string())
            } else {
                brute_skip(case, opts, ns_per_pair)
            };
            if let Some(why) = skip {
                row.skipped = Some(why);
                rows.push(row);
                let left_s = left(correction, ns_per_pair, ci + 1);
                progress(Progress::CaseDone { case: ci, cases, label: &label, took_s: 0.0, left_s });
                continue;
            }
            let same = matches!(&current, Some((s, d, n, m, _))
                if *s == case.scene && *d == case.density && *n == case.lights && *m == case.motion);
            if !same {
                let mut built = scenes::build(case.scene, case.density, case.lights, opts.seed);
                crate::builtin::add_panes(&mut built.scene, opts.panes);
                self.renderer.load_scene(&built.scene)?;
                if opts.light_source == LightSource::Gpu {
                    built.attach_gpu(&mut self.renderer, opts.gpu_capacity)?;
                } else if opts.feed == Feed::Handles {
                    built.attach(&mut self.renderer)?;
                }
                current = Some((case.scene, case.density, case.lights, case.motion, built));
            }
            let bench_scene = &mut current.as_mut().expect("built").4;
            let (frames, warmup) = frames_for(opts, case, scales.frame_s(case, opts.width, opts.height));
            row.frames = frames;
            let renderer = &mut self.renderer;
            renderer.settings.lighting = case.lighting;
            renderer.settings.tile_size = case.tile;
            if case.lighting == LightingMode::Tiled {
                // So the warm-up frame does not take the (exact but slow) overflow path.
                let (coarse, fine) = reserve_for(case, opts.width, opts.height);
                renderer.reserve_lists(coarse, fine);
            }
            let (mut passes, mut cpu, mut wall, mut render) =
                (vec![Vec::new(); report::PASSES.len()], Vec::new(), Vec::new(), Vec::new());
            let (mut lights, mut uploads) = (Vec::new(), Vec::new());
            let mut info = None;
            for k in 0..warmup + frames {
                if stop.load(Ordering::Relaxed) {
                    interrupted = true;
                    break 'cases;
                }
                // Time left: this case's model less its share done, then the cases after it.
                let done = k as f64 / (warmup + frames) as f64;
                let left_s = correction * case_here_s * (1.0 - done) + left(correction, ns_per_pair, ci + 1);
                progress(Progress::Frame { case: ci, cases, frame: k, frames: warmup + frames, label: &label, left_s });
                let t0 = Instant::now();
                // The host's light-set calls (what moves) are CPU time in tilelight too.
                let update = bench_scene.set_frame(frame_counter, case.motion, Some(&mut *renderer));
                frame_counter += 1;
                let i = renderer
                    .render(bench_scene.frame_scene(), &self.target.target())
                    .with_context(|| format!("{case:?}"))?;
                ctx.device.poll(wgpu::PollType::wait_indefinitely()).context("waiting for the GPU")?;
                let w = t0.elapsed();
                let times = renderer.read_pass_times()?.context("timestamps")?;
                if k < warmup {
                    continue;
                }
                let timing = renderer.last_timing();
                cpu.push((timing.cpu + update).as_secs_f64() * 1e3);
                lights.push(timing.lights.as_secs_f64() * 1e3);
                uploads.push(timing.upload_bytes as f64);
                render.push(timing.to_submit.as_secs_f64() * 1e3);
                wall.push(w.as_secs_f64() * 1e3);
                for (v, ms) in passes.iter_mut().zip(times.by_pass()) {
                    v.push(ms);
                }
                info = Some(i);
            }
            let info = info.expect("at least one timed frame");
            if info.grid.is_some() {
                // What the lists were built for (a frame with layers runs clusters).
                row.culling = info.culling.name().into();
            }
            row.panes = opts.panes;
            for (out, v) in row.passes.iter_mut().zip(passes.iter_mut()) {
                *out = report::median(v);
            }
            row.cpu_ms = report::median(&mut cpu);
            row.lights_ms = report::median(&mut lights);
            row.upload_bytes = report::median(&mut uploads) as u64;
            row.wall_ms = report::median(&mut wall);
            row.render_ms = report::median(&mut render);
            if info.grid.is_some() {
                row.list_entries = renderer.read_list_totals()?.list_entries;
            }
            row.batches = info.batches;
            let mut bare = Vec::new();
            for _ in 0..3 {
                bare.push(renderer.time_bare_pass()?);
            }
            row.bare_pass_ms = Some(report::median(&mut bare));
            if info.lighting == LightingMode::BruteForce {
                row.visited_per_px = Some(info.local_lights as f64);
                if info.local_lights > 0 {
                    ns_per_pair = row.pass("lighting") * 1e6 / (info.local_lights as f64 * px);
                }
            } else if info.grid.is_some() && info.batches == 1 {
                list_stats(renderer, &bench_scene.scene, &mut row)?;
            }
            rows.push(row);
            let took_s = case_start.elapsed().as_secs_f64();
            measured_s += took_s;
            predicted_s += case_here_s;
            // The calibration weighs as a quarter of the run, so that one short case does not swing the rest.
            let prior = 0.25 * self.announced_s;
            if predicted_s + prior > 0.0 {
                correction = (measured_s + prior) / (predicted_s + prior);
            }
            let left_s = left(correction, ns_per_pair, ci + 1);
            progress(Progress::CaseDone { case: ci, cases, label: &label, took_s, left_s });
        }
        Ok(BenchRun { adapter, rows, elapsed: self.started.elapsed(), announced_s: self.announced_s, interrupted })
    }
}

/// Runs every case of `opts` on `ctx`'s device, calibrated, without progress or a way to stop.
pub fn run(ctx: &GpuContext, opts: &BenchOptions) -> Result<BenchRun> {
    let mut runner = Runner::new(ctx, opts)?;
    runner.calibrate()?;
    runner.run(&AtomicBool::new(false), &mut |_| {})
}

/// Entries per tile, entries visited and pairs contributing per lit pixel, from the last frame (of `scene`).
fn list_stats(renderer: &mut Renderer, scene: &crate::Scene, row: &mut Row) -> Result<()> {
    let lists = renderer.read_tile_lists()?;
    let gb = renderer.read_gbuffer()?;
    let (mean, max) = lists.lights_per_tile();
    row.lights_per_tile_mean = Some(mean);
    row.lights_per_tile_max = Some(max);
    let lit: u64 = lists.covered.iter().map(|&c| c as u64).sum();
    row.lit_pixels = Some(lit);
    if lit == 0 {
        return Ok(());
    }
    let (_, visited, contributing) = culling::pixel_counts(&lists, &gb, scene, renderer.settings.cutoff);
    row.visited_per_px = Some(visited as f64 / lit as f64);
    row.contributing_per_px = Some(contributing as f64 / lit as f64);
    Ok(())
}
