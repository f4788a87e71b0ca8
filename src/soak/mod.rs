//! `tilelight soak`: one renderer over thousands of frames whose scene,
//! settings and size change at random every frame (from a seed, so a run
//! can be repeated), watching what a long-lived engine module must keep
//! true: every frame finite, every K-th frame within the f64 reference's
//! bound, and GPU memory (the renderer's own account, wgpu's counters where
//! built with them, the process's RSS) coming back after the big frames.
//!
//! A run is four phases, all in the `frames` array of its JSON:
//! 1. `warm-up`: every built-in scene and glTF file once, then the small
//!    scene under every settings combination the soak toggles, so that
//!    every pipeline key the run will use is compiled before the baseline;
//! 2. `settle` (before): the small scene, default settings, until the
//!    headroom rule (60 frames in a row under a quarter) has brought every
//!    buffer to the small scene's need: its last frame is the baseline;
//! 3. `soak`: the N random frames, with a big frame every `big_every`
//!    (alternately `big_lights` lights and the `big_size` target);
//! 4. `settle` (after): the small scene again, as in 2: its last frame is
//!    the final figure, like for like with the baseline.

#[cfg(feature = "cli")]
pub mod plot;

use std::path::PathBuf;
use std::time::Instant;

use glam::DVec3;
use serde_json::{json, Value};

use crate::binning::{Culling, LightingMode, DEFAULT_CUTOFF, TILE_SIZES};
use crate::builtin::{self, Rng, SphereParams, StressParams};
use crate::error::{Error, Result};
use crate::gpu::context::GpuContext;
use crate::headless::Offscreen;
use crate::reference::{compare, shade_gbuffer_with, Model};
use crate::scene::{Attenuation, Light, LightKind, Scene};
use crate::settings::{GBufferPrecision, RenderSettings};
use crate::shader::SpecularModel;
use crate::Renderer;

/// Frames of the small scene in each settle phase: the shrink rule's 60
/// frames, the frame the list totals come back late, and a few to spare.
pub const SETTLE_FRAMES: usize = crate::gpu::target::SHRINK_AFTER_FRAMES as usize + 6;
/// The small scene's target (and that of every warm-up frame).
pub const SMALL_SIZE: (u32, u32) = (160, 90);
/// The first frame of each settle phase: nine times the small size's pixels (past the
/// quarter, whether the targets it meets are exact or have headroom), a size change both
/// settles make so that they end in the same state (see `Run::settle`).
pub const KICK_SIZE: (u32, u32) = (3 * SMALL_SIZE.0, 3 * SMALL_SIZE.1);
/// The size a reference-checked frame is rendered at (the f64 reference shades every light at every pixel).
pub const CHECK_SIZE: (u32, u32) = (96, 54);
/// The largest target of a brute-force frame.
pub const BRUTE_SIZE: (u32, u32) = (128, 72);
/// The most point and spot lights a small frame holds.
pub const MAX_SMALL_LIGHTS: usize = 2048;

/// What a soak run does.
#[derive(Clone, Debug)]
pub struct Options {
    /// Random frames (the soak phase), besides the warm-up and the two settle phases.
    pub frames: usize,
    /// Seeds every random choice: the same seed, the same run.
    pub seed: u64,
    /// Every K-th soak frame is rendered at [`CHECK_SIZE`] and checked against the f64 reference (0: none).
    pub check_every: usize,
    /// A big frame every this many soak frames (0: none).
    pub big_every: usize,
    /// Point and spot lights of the big light frames (the stress scene at a fixed light density).
    pub big_lights: usize,
    /// The target of the big size frames.
    pub big_size: (u32, u32),
    /// glTF files to load and reload (`.gltf` and `.glb` in it); none: built-in scenes only.
    pub gltf_dir: Option<PathBuf>,
    /// The tile sizes the run switches between (each is a pipeline to warm: fewer make a shorter warm-up).
    pub tile_sizes: Vec<u32>,
    /// The specular models the run switches between.
    pub speculars: Vec<SpecularModel>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            frames: 10_000,
            seed: 1,
            check_every: 25,
            big_every: 300,
            big_lights: 1_000_000,
            big_size: (1920, 1080),
            gltf_dir: None,
            tile_sizes: TILE_SIZES.to_vec(),
            speculars: vec![SpecularModel::BlinnPhong, SpecularModel::Phong, SpecularModel::BlinnPhongMatched],
        }
    }
}

/// One frame of the run.
#[derive(Clone, Debug)]
pub struct FrameRecord {
    pub frame: usize,
    pub phase: &'static str,
    pub scene: String,
    pub width: u32,
    pub height: u32,
    /// Point and spot lights switched on.
    pub lights: usize,
    pub big: bool,
    pub settings: String,
    /// `Renderer::gpu_bytes` after the frame.
    pub gpu_bytes: u64,
    /// The process's resident set (Linux: /proc/self/statm), after the frame.
    pub rss_bytes: Option<u64>,
    /// wgpu's own counters for the whole device (the `counters` feature): buffers, textures.
    pub wgpu_bytes: Option<(u64, u64)>,
    /// Non-finite HDR values of the frame.
    pub nonfinite: usize,
    /// error / bound of the worst pixel, on a checked frame.
    pub bound_ratio: Option<f64>,
    /// What `render` returned, if it failed.
    pub error: Option<String>,
    /// A checked frame outside the bound: its worst pixel, the GPU's value, the reference's, the bound.
    pub check_detail: Option<String>,
    /// Wall time of the frame, its readbacks and its check.
    pub ms: f64,
    /// Wall time in tilelight up to the submit (`FrameTiming::to_submit`).
    pub submit_ms: f64,
    /// Pipelines the frame compiled (a new specialization key).
    pub pipelines: u64,
    /// Tiled frames redone because their lists overflowed (counted as their totals come back).
    pub overflows: u64,
}

/// The run's figures.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    pub adapter: String,
    pub seed: u64,
    pub soak_frames: usize,
    pub baseline_gpu_bytes: u64,
    pub peak_gpu_bytes: u64,
    pub final_gpu_bytes: u64,
    pub baseline_rss_bytes: Option<u64>,
    pub peak_rss_bytes: Option<u64>,
    pub final_rss_bytes: Option<u64>,
    /// wgpu's buffer + texture bytes at the baseline and at the end (device-wide: meshes and images too).
    pub baseline_wgpu_bytes: Option<u64>,
    pub final_wgpu_bytes: Option<u64>,
    /// `Renderer::gpu_bytes_by_resource` at the baseline and at the end.
    pub baseline_resources: Vec<(&'static str, u64)>,
    pub final_resources: Vec<(&'static str, u64)>,
    pub nonfinite_frames: usize,
    pub reference_checks: usize,
    pub reference_failures: usize,
    pub worst_bound_ratio: f64,
    pub errors: usize,
    /// Scene changes that failed (a glTF file that did not load, a scene refused), each named.
    pub load_errors: Vec<String>,
    pub big_frames: usize,
    pub gltf_loads: usize,
    pub scene_loads: usize,
    pub wall_s: f64,
}

impl Summary {
    /// The final GPU bytes over the baseline's.
    pub fn final_over_baseline(&self) -> f64 {
        self.final_gpu_bytes as f64 / self.baseline_gpu_bytes.max(1) as f64
    }

    /// Why the run failed, one line each (empty: it passed): non-finite
    /// frames, reference failures, render errors, GPU bytes not back within
    /// 10 % of the baseline.
    pub fn failures(&self) -> Vec<String> {
        let mut f = Vec::new();
        if self.nonfinite_frames > 0 {
            f.push(format!("{} frames with non-finite pixels", self.nonfinite_frames));
        }
        if self.reference_failures > 0 {
            f.push(format!(
                "{} of {} checked frames outside the reference's bound (worst error/bound {:.3})",
                self.reference_failures, self.reference_checks, self.worst_bound_ratio
            ));
        }
        if self.errors > 0 {
            f.push(format!("{} frames or scene loads failed", self.errors));
        }
        if self.final_over_baseline() > 1.1 {
            f.push(format!(
                "GPU bytes did not come back: {} at the end against a baseline of {} ({:.2}×)",
                self.final_gpu_bytes,
                self.baseline_gpu_bytes,
                self.final_over_baseline()
            ));
        }
        f
    }
}

/// A run's frames and figures.
pub struct Report {
    pub frames: Vec<FrameRecord>,
    pub summary: Summary,
}

impl Report {
    /// The JSON `tilelight soak --json` writes.
    pub fn to_json(&self) -> Value {
        let s = &self.summary;
        let frames: Vec<Value> = self
            .frames
            .iter()
            .map(|f| {
                json!({
                    "frame": f.frame, "phase": f.phase, "scene": f.scene, "width": f.width, "height": f.height,
                    "lights": f.lights, "big": f.big, "settings": f.settings, "gpu_bytes": f.gpu_bytes,
                    "rss_bytes": f.rss_bytes, "wgpu_buffer_bytes": f.wgpu_bytes.map(|w| w.0),
                    "wgpu_texture_bytes": f.wgpu_bytes.map(|w| w.1), "nonfinite": f.nonfinite,
                    "bound_ratio": f.bound_ratio, "check_detail": f.check_detail, "error": f.error, "ms": (f.ms * 1000.0).round() / 1000.0,
                    "pipelines": f.pipelines, "submit_ms": (f.submit_ms * 1000.0).round() / 1000.0, "overflows": f.overflows,
                })
            })
            .collect();
        json!({
            "summary": {
                "adapter": s.adapter, "seed": s.seed, "soak_frames": s.soak_frames,
                "baseline_gpu_bytes": s.baseline_gpu_bytes, "peak_gpu_bytes": s.peak_gpu_bytes,
                "final_gpu_bytes": s.final_gpu_bytes, "final_over_baseline": s.final_over_baseline(),
                "baseline_rss_bytes": s.baseline_rss_bytes, "peak_rss_bytes": s.peak_rss_bytes,
                "final_rss_bytes": s.final_rss_bytes, "baseline_wgpu_bytes": s.baseline_wgpu_bytes,
                "final_wgpu_bytes": s.final_wgpu_bytes, "nonfinite_frames": s.nonfinite_frames,
                "reference_checks": s.reference_checks, "reference_failures": s.reference_failures,
                "worst_bound_ratio": s.worst_bound_ratio, "errors": s.errors, "load_errors": s.load_errors, "big_frames": s.big_frames,
                "gltf_loads": s.gltf_loads, "scene_loads": s.scene_loads, "wall_s": s.wall_s,
                "baseline_resources": s.baseline_resources.iter().map(|(k, v)| json!({"resource": k, "bytes": v})).collect::<Vec<_>>(),
                "final_resources": s.final_resources.iter().map(|(k, v)| json!({"resource": k, "bytes": v})).collect::<Vec<_>>(),
                "failures": s.failures(),
            },
            "frames": frames,
        })
    }
}

/// Gives the C heap's free pages back to the system where the allocator can (glibc's
/// `malloc_trim`), so that the RSS read next counts what is held, not what was freed.
pub fn trim_heap() {
    // SAFETY: malloc_trim only returns free memory of glibc's own heap to the system.
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    unsafe {
        libc::malloc_trim(0);
    }
}

/// The process's resident set in bytes (Linux only).
pub fn rss_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    // SAFETY: sysconf reads a constant of the system; -1 (unknown) is refused below.
    #[cfg(unix)]
    let page = u64::try_from(unsafe { libc::sysconf(libc::_SC_PAGESIZE) }).ok().filter(|&p| p > 0)?;
    #[cfg(not(unix))]
    let page = 4096;
    Some(pages * page)
}

/// What the soak renders from: a built-in scene or a glTF file, with its lights as the run has changed them.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Base {
    Lab,
    Stress,
    Sphere,
    Gltf(usize),
}

struct World {
    base: Base,
    name: String,
    scene: Scene,
    /// Where added lights go.
    bounds: (DVec3, DVec3),
    /// The camera's start, which the run orbits about its target.
    eye0: DVec3,
}

fn scene_bounds(scene: &Scene) -> (DVec3, DVec3) {
    let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
    for inst in &scene.instances {
        for v in &scene.meshes[inst.mesh].positions {
            let p = inst.transform.transform_point3(DVec3::from(v.map(f64::from)));
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    if lo.x > hi.x {
        (DVec3::splat(-1.0), DVec3::splat(1.0))
    } else {
        (lo, hi)
    }
}

impl World {
    fn new(base: Base, name: String, scene: Scene) -> World {
        let bounds = scene_bounds(&scene);
        let eye0 = scene.camera.eye;
        World { base, name, scene, bounds, eye0 }
    }

    fn lights_on(&self) -> usize {
        self.scene.lights.iter().filter(|l| l.on && !matches!(l.kind, LightKind::Directional { .. })).count()
    }

    fn local_lights(&self) -> usize {
        self.scene.lights.iter().filter(|l| !matches!(l.kind, LightKind::Directional { .. })).count()
    }

    /// `k` point and spot lights in the scene's bounds, each of range a tenth of their diagonal.
    fn add_lights(&mut self, k: usize, rng: &mut Rng) {
        let (lo, hi) = self.bounds;
        let diag = (hi - lo).length().max(1e-3);
        let hi = hi + DVec3::Y * 0.1 * diag;
        let range = diag / 10.0;
        let att = Attenuation::new(1.0, 0.0, 12.0 / (range * range));
        for _ in 0..k {
            let p = DVec3::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y), rng.range(lo.z, hi.z));
            let colour = builtin::hue(rng.f64()) * rng.range(0.3, 1.5);
            let mut l = if rng.f64() < 0.25 {
                let dir = DVec3::new(rng.range(-0.5, 0.5), -1.0, rng.range(-0.5, 0.5));
                let inner = rng.range(10.0, 35.0).to_radians();
                let outer = inner + rng.range(0.0, 15.0).to_radians();
                Light::spot("soak spot", p, dir, colour, att, inner, outer)
            } else {
                Light::point("soak point", p, colour, att)
            };
            l.ambient = colour * 0.01;
            self.scene.lights.push(l.with_range(Some(range)));
        }
    }

    /// Lights added, removed, switched or moved, at random.
    fn change_lights(&mut self, rng: &mut Rng) {
        let n = self.scene.lights.len();
        let k = 1 + (rng.next_u64() % 64) as usize;
        match rng.next_u64() % 10 {
            0..=3 => {}
            4 | 5 => self.add_lights(k.min(MAX_SMALL_LIGHTS.saturating_sub(self.local_lights())), rng),
            6 | 7 if n > 0 => {
                for _ in 0..k.min(n) {
                    let i = (rng.next_u64() % self.scene.lights.len() as u64) as usize;
                    self.scene.lights.swap_remove(i);
                }
            }
            8 if n > 0 => {
                for _ in 0..k {
                    let i = (rng.next_u64() % n as u64) as usize;
                    self.scene.lights[i].on = !self.scene.lights[i].on;
                }
            }
            _ if n > 0 => {
                let step = (self.bounds.1 - self.bounds.0).length() * 0.01;
                for _ in 0..k {
                    let i = (rng.next_u64() % n as u64) as usize;
                    let d = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * step;
                    match &mut self.scene.lights[i].kind {
                        LightKind::Point { position, .. } | LightKind::Spot { position, .. } => *position += d,
                        LightKind::Directional { .. } => {}
                    }
                }
            }
            _ => {}
        }
    }

    /// The camera at frame `f` of an orbit about its target (the sphere scene turns as bevy's does).
    fn place_camera(&mut self, f: usize) {
        if self.base == Base::Sphere {
            self.scene.camera = builtin::sphere_camera(f as u64);
            return;
        }
        let t = self.scene.camera.target;
        let a = f as f64 * 0.01;
        let v = self.eye0 - t;
        let (s, c) = a.sin_cos();
        self.scene.camera.eye = t + DVec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z);
    }
}

fn gltf_files(dir: &std::path::Path) -> Result<Vec<PathBuf>> {
    let err = |e: std::io::Error| Error::Output { path: dir.display().to_string(), message: e.to_string() };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(err)?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("gltf") || x.eq_ignore_ascii_case("glb")))
        .collect();
    files.sort();
    Ok(files)
}

fn settings_name(s: &RenderSettings) -> String {
    format!(
        "{}/{}/{}/{:?}/{:?}/{:?}",
        match s.lighting {
            LightingMode::Tiled => "tiled",
            LightingMode::BruteForce => "brute",
        },
        s.tile_size,
        s.culling.name(),
        s.cutoff,
        s.gbuffer,
        s.specular
    )
}

/// The settings a soak frame changes, one at a time, at random.
fn change_setting(s: &mut RenderSettings, o: &Options, rng: &mut Rng) {
    match rng.next_u64() % 5 {
        0 => {
            s.lighting = match s.lighting {
                LightingMode::Tiled => LightingMode::BruteForce,
                LightingMode::BruteForce => LightingMode::Tiled,
            }
        }
        1 if !o.tile_sizes.is_empty() => {
            s.tile_size = o.tile_sizes[(rng.next_u64() % o.tile_sizes.len() as u64) as usize]
        }
        2 => s.cutoff = [DEFAULT_CUTOFF, 0.0, 1e-2, 1e-4][(rng.next_u64() % 4) as usize],
        3 => {
            s.gbuffer = match s.gbuffer {
                GBufferPrecision::Full => GBufferPrecision::Compact,
                GBufferPrecision::Compact => GBufferPrecision::Full,
            }
        }
        4 if !o.speculars.is_empty() => s.specular = o.speculars[(rng.next_u64() % o.speculars.len() as u64) as usize],
        _ => {}
    }
}

/// The culling strategy a soak frame that changes a setting may also switch to, drawn from
/// a stream of its own (so a seed's other choices stay what they were before it existed).
/// A run-time branch of the same pipelines: no combination to warm.
fn change_culling(s: &mut RenderSettings, rng: &mut Rng) {
    if rng.next_u64().is_multiple_of(3) {
        s.culling = [Culling::Tiles, Culling::DepthMask, Culling::Clusters][(rng.next_u64() % 3) as usize];
    }
}

/// Every combination of the settings [`change_setting`] toggles that makes
/// another pipeline: not the cutoff, not brute force's tile size, not two
/// specular models the shader computes alike.
fn setting_combinations(o: &Options) -> Vec<RenderSettings> {
    let mut models: Vec<SpecularModel> = Vec::new();
    for m in &o.speculars {
        if !models.iter().any(|k| k.shader_model() == m.shader_model()) {
            models.push(*m);
        }
    }
    let mut all = Vec::new();
    let tiles: Vec<(LightingMode, u32)> = o
        .tile_sizes
        .iter()
        .map(|&t| (LightingMode::Tiled, t))
        .chain([(LightingMode::BruteForce, RenderSettings::default().tile_size)])
        .collect();
    for (lighting, tile_size) in tiles {
        for gbuffer in [GBufferPrecision::Full, GBufferPrecision::Compact] {
            for &specular in &models {
                all.push(RenderSettings { lighting, tile_size, gbuffer, specular, ..Default::default() });
            }
        }
    }
    all
}

/// Progress of a run, for a bar.
pub struct Progress<'a> {
    pub done: usize,
    pub total: usize,
    pub last: &'a FrameRecord,
}

struct Run<'a> {
    ctx: &'a GpuContext,
    renderer: Renderer,
    target: Option<Offscreen>,
    frames: Vec<FrameRecord>,
    total: usize,
    progress: &'a mut dyn FnMut(&Progress),
    summary: Summary,
}

impl Run<'_> {
    /// The small scene at [`KICK_SIZE`] once, then at [`SMALL_SIZE`] for
    /// [`SETTLE_FRAMES`]: whatever the frames before left, the targets are
    /// then remade by the headroom rule at the small size's headroom, so the
    /// baseline and the final figures come from the same state (a renderer
    /// whose size never changed holds its targets at the exact size, one whose
    /// size changed holds them with headroom: 2.3× the pixels at 160×90).
    /// The RSS of the last frame is read again after `malloc_trim` (glibc), so that
    /// freed memory the allocator keeps is not counted as held.
    fn settle(&mut self, small: &World) {
        self.frame("settle", small, KICK_SIZE, false, false);
        for _ in 0..SETTLE_FRAMES {
            self.frame("settle", small, SMALL_SIZE, false, false);
        }
        trim_heap();
        if let Some(last) = self.frames.last_mut() {
            last.rss_bytes = rss_bytes();
        }
    }

    fn load(&mut self, scene: &Scene) -> Result<()> {
        self.summary.scene_loads += 1;
        self.renderer.load_scene(scene)
    }

    /// A scene change of the run: a glTF file that fails to load or a scene the renderer
    /// refuses is counted and named (`load_errors`), and the run goes on with the small
    /// scene; only a small scene that cannot load ends it.
    fn switch(&mut self, made: Result<World>) -> Result<World> {
        match made.and_then(|w| self.load(&w.scene).map(|()| w)) {
            Ok(w) => Ok(w),
            Err(e) => {
                self.summary.errors += 1;
                self.summary.load_errors.push(e.to_string());
                let small = small_world();
                self.load(&small.scene)?;
                Ok(small)
            }
        }
    }

    /// Renders one frame, reads it back, and checks it when `check` is set.
    fn frame(&mut self, phase: &'static str, world: &World, size: (u32, u32), big: bool, check: bool) {
        let t0 = Instant::now();
        let device = &self.ctx.device;
        if self.target.as_ref().is_none_or(|t| (t.texture.width(), t.texture.height()) != size) {
            self.target = None;
            self.target = Some(Offscreen::new(device, size.0, size.1, wgpu::TextureFormat::Rgba8UnormSrgb));
        }
        let target = self.target.as_ref().expect("made above");
        let scene = &world.scene;
        let mut record = FrameRecord {
            frame: self.frames.len(),
            phase,
            scene: world.name.clone(),
            width: size.0,
            height: size.1,
            lights: world.lights_on(),
            big,
            settings: settings_name(&self.renderer.settings),
            gpu_bytes: 0,
            rss_bytes: None,
            wgpu_bytes: None,
            nonfinite: 0,
            bound_ratio: None,
            error: None,
            check_detail: None,
            ms: 0.0,
            pipelines: 0,
            overflows: 0,
            submit_ms: 0.0,
        };
        let before = self.renderer.stats();
        let result = self.renderer.render(scene, &target.target()).and_then(|info| {
            record.submit_ms = self.renderer.last_timing().to_submit.as_secs_f64() * 1e3;
            let hdr = self.renderer.read_hdr()?;
            record.nonfinite = hdr.pixels.iter().flatten().filter(|v| !v.is_finite()).count();
            if check {
                let gbuffer = self.renderer.read_gbuffer()?;
                let cutoff = if info.lighting == LightingMode::Tiled { self.renderer.settings.cutoff } else { 0.0 };
                let model = Model::from_settings(&self.renderer.settings);
                let reference = shade_gbuffer_with(scene, self.renderer.last_view_lights(), &model, &gbuffer, cutoff);
                let stats = compare(&reference, &hdr, scene.background);
                let bad = stats.max_bound_ratio > 1.0 || stats.background_mismatch > 0;
                if bad {
                    let i = stats.worst_pixel;
                    let r = reference.pixels.get(i).and_then(|p| p.as_ref());
                    record.check_detail = Some(format!(
                        "pixel ({}, {}): GPU {:?}, reference {:?}, bound {:?}, {} background pixels differ, \
                         position {:?}, normal {:?}, material {:?}",
                        i as u32 % gbuffer.width,
                        i as u32 / gbuffer.width,
                        hdr.pixels[i],
                        r.map(|r| r.color),
                        r.map(|r| r.bound),
                        stats.background_mismatch,
                        gbuffer.position_f64(i),
                        gbuffer.normal_f64(i),
                        gbuffer.material(i)
                    ));
                }
                record.bound_ratio = Some(stats.max_bound_ratio);
                self.summary.reference_checks += 1;
                self.summary.reference_failures += bad as usize;
                self.summary.worst_bound_ratio = self.summary.worst_bound_ratio.max(stats.max_bound_ratio);
            }
            Ok(())
        });
        if let Err(e) = result {
            record.error = Some(e.to_string());
            self.summary.errors += 1;
        }
        self.summary.nonfinite_frames += (record.nonfinite > 0) as usize;
        self.summary.big_frames += big as usize;
        record.gpu_bytes = self.renderer.gpu_bytes();
        record.rss_bytes = rss_bytes();
        record.wgpu_bytes = crate::gpu::context::wgpu_memory(device);
        record.ms = t0.elapsed().as_secs_f64() * 1e3;
        let after = self.renderer.stats();
        record.pipelines = after.pipelines_created - before.pipelines_created;
        record.overflows = after.list_overflows - before.list_overflows;
        (self.progress)(&Progress { done: self.frames.len() + 1, total: self.total, last: &record });
        self.frames.push(record);
    }
}

/// The scene the run starts and ends with: the lab, default settings, [`SMALL_SIZE`].
fn small_world() -> World {
    World::new(Base::Lab, "lab".into(), builtin::lab())
}

fn builtin_world(base: Base, rng: &mut Rng) -> World {
    match base {
        Base::Stress => {
            let lights = 16 + (rng.next_u64() % 1024) as usize;
            let scene = builtin::stress(StressParams { lights, seed: rng.next_u64(), ..Default::default() });
            World::new(base, format!("stress {lights}"), scene)
        }
        Base::Sphere => {
            let lights = 100 + (rng.next_u64() % 1900) as usize;
            let range = 0.3 * (100_000.0 / lights as f64).sqrt();
            let scene = builtin::sphere_lights(SphereParams { lights, range, ..Default::default() });
            World::new(base, format!("sphere {lights}"), scene)
        }
        _ => small_world(),
    }
}

fn gltf_world(files: &[PathBuf], i: usize) -> Result<World> {
    let loaded = crate::gltf::load(&files[i], &crate::gltf::LoadOptions::default())?;
    let name = files[i].file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
    let mut world = World::new(Base::Gltf(i), name, loaded.scene);
    if let Some(b) = loaded.bounds {
        world.bounds = b;
    }
    Ok(world)
}

/// Runs the soak. `progress` is called after every frame.
pub fn run(ctx: &GpuContext, options: &Options, progress: &mut dyn FnMut(&Progress)) -> Result<Report> {
    let t0 = Instant::now();
    let files = match &options.gltf_dir {
        Some(dir) => gltf_files(dir)?,
        None => Vec::new(),
    };
    let combos = setting_combinations(options);
    let warm = 2 + files.len() + combos.len();
    let total = warm + 2 * (SETTLE_FRAMES + 1) + options.frames;
    let renderer = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default())?;
    let summary =
        Summary { adapter: ctx.adapter_name(), seed: options.seed, soak_frames: options.frames, ..Default::default() };
    let mut run = Run { ctx, renderer, target: None, frames: Vec::new(), total, progress, summary };
    let mut rng = Rng::new(options.seed);
    let mut culling_rng = Rng::new(options.seed ^ 0x6375_6c6c_696e_6721);

    // 1. Warm-up: every scene once, then the small scene under every pipeline-changing combination.
    for base in [Base::Stress, Base::Sphere] {
        let world = builtin_world(base, &mut rng);
        let world = run.switch(Ok(world))?;
        run.frame("warm-up", &world, SMALL_SIZE, false, false);
    }
    for i in 0..files.len() {
        run.summary.gltf_loads += 1;
        let world = run.switch(gltf_world(&files, i))?;
        run.frame("warm-up", &world, SMALL_SIZE, false, false);
    }
    let small = small_world();
    run.load(&small.scene)?;
    for s in &combos {
        run.renderer.settings = *s;
        run.frame("warm-up", &small, SMALL_SIZE, false, false);
    }
    // 2. Settle: the baseline.
    run.renderer.settings = RenderSettings::default();
    run.settle(&small);
    let at_baseline = run.frames.last().cloned().expect("settle frames");
    run.summary.baseline_resources = run.renderer.gpu_bytes_by_resource();

    // 3. The random frames.
    let world0 = builtin_world(Base::Stress, &mut rng);
    let mut world = run.switch(Ok(world0))?;
    if let Some(&t) = options.tile_sizes.first() {
        run.renderer.settings.tile_size = t;
    }
    let mut size = SMALL_SIZE;
    let mut bigs = 0usize;
    for f in 0..options.frames {
        if rng.f64() < 0.02 {
            // A new scene (or the same glTF file read again from disk).
            let pick = rng.next_u64() % 5;
            let next = match pick {
                0 | 1 if !files.is_empty() => {
                    let i = match world.base {
                        Base::Gltf(i) if pick == 0 => i,
                        _ => (rng.next_u64() % files.len() as u64) as usize,
                    };
                    run.summary.gltf_loads += 1;
                    gltf_world(&files, i)
                }
                2 => Ok(builtin_world(Base::Sphere, &mut rng)),
                3 => Ok(small_world()),
                _ => Ok(builtin_world(Base::Stress, &mut rng)),
            };
            world = run.switch(next)?;
        }
        world.change_lights(&mut rng);
        world.place_camera(f);
        if rng.f64() < 0.04 {
            change_setting(&mut run.renderer.settings, options, &mut rng);
            change_culling(&mut run.renderer.settings, &mut culling_rng);
        }
        // Brute force costs every light at every pixel (up to 2,048 × 128×72 here, ~2 s a frame
        // on llvmpipe): its stretches end with a chance of 1 in 10 a frame, so about 7 % of the
        // random frames are brute force instead of half.
        if run.renderer.settings.lighting == LightingMode::BruteForce && rng.f64() < 0.1 {
            run.renderer.settings.lighting = LightingMode::Tiled;
        }
        if rng.f64() < 0.05 {
            size = (32 + (rng.next_u64() % 289) as u32, 18 + (rng.next_u64() % 163) as u32);
        }
        if options.big_every > 0 && f % options.big_every == options.big_every - 1 {
            // Big frames are tiled: brute force at a million lights or 1920×1080 would take hours on llvmpipe.
            let before = run.renderer.settings;
            run.renderer.settings.lighting = LightingMode::Tiled;
            if bigs.is_multiple_of(2) {
                // bevy's many_lights at a fixed density (the bench's sphere constant): range 0.3·√(100,000/N).
                let n = options.big_lights;
                let range = 0.3 * (100_000.0 / n.max(1) as f64).sqrt();
                let scene =
                    builtin::sphere_lights(SphereParams { lights: n, range, frame: f as u64, ..Default::default() });
                let big = run.switch(Ok(World::new(Base::Sphere, format!("sphere {n}"), scene)))?;
                run.frame("soak", &big, SMALL_SIZE, true, false);
                world = run.switch(Ok(world))?;
            } else {
                run.frame("soak", &world, options.big_size, true, false);
            }
            run.renderer.settings = before;
            bigs += 1;
            continue;
        }
        let check = options.check_every > 0 && f % options.check_every == 0;
        // Brute force shades every light at every pixel: its frames stay small (llvmpipe: ~1.9 s at
        // 314×177 with 255 lights, against 0.1 s tiled).
        let size = match run.renderer.settings.lighting {
            LightingMode::BruteForce => (size.0.min(BRUTE_SIZE.0), size.1.min(BRUTE_SIZE.1)),
            LightingMode::Tiled => size,
        };
        run.frame("soak", &world, if check { CHECK_SIZE } else { size }, false, check);
    }

    // 4. Settle again: the final figures.
    run.renderer.settings = RenderSettings::default();
    run.load(&small.scene)?;
    run.settle(&small);
    let last = run.frames.last().cloned().expect("settle frames");
    run.summary.final_resources = run.renderer.gpu_bytes_by_resource();
    let mut s = run.summary;
    s.baseline_gpu_bytes = at_baseline.gpu_bytes;
    s.baseline_rss_bytes = at_baseline.rss_bytes;
    s.baseline_wgpu_bytes = at_baseline.wgpu_bytes.map(|w| w.0 + w.1);
    s.final_gpu_bytes = last.gpu_bytes;
    s.final_rss_bytes = last.rss_bytes;
    s.final_wgpu_bytes = last.wgpu_bytes.map(|w| w.0 + w.1);
    s.peak_gpu_bytes = run.frames.iter().map(|f| f.gpu_bytes).max().unwrap_or(0);
    s.peak_rss_bytes = run.frames.iter().filter_map(|f| f.rss_bytes).max();
    s.wall_s = t0.elapsed().as_secs_f64();
    Ok(Report { frames: run.frames, summary: s })
}
