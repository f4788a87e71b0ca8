//! From a [`Scene`] to what one frame uploads: everything is made
//! camera-relative (view space) in f64 and only then rounded to f32, so a
//! scene far from the origin keeps its precision near the camera.
//!
//! The lights are the bulk of it (a million lights are 208 MB of 208-byte
//! [`Light`]s to read and 144 MB of records to write), so they go through
//! one pass of their own, [`FrameData::rebuild_lights`]: each light is
//! validated, turned into a [`ViewLight`] on the stack and from that into
//! its shading record ([`GpuLight`]), influence radii and culling record
//! ([`GpuCullLight`]), which are written straight into the staging memory
//! the GPU copies from. The lights are split into contiguous chunks, one per
//! core, and a chunk writes its records from the slot of its first light on,
//! so no chunk waits for another's count: the copies into the storage buffers
//! close the gaps left by directional and switched-off lights
//! ([`FrameData::light_runs`]). The f64 view-space lights are kept only where
//! asked for (`keep`: the reference, the dump and the tests read them).

use std::time::{Duration, Instant};

use glam::{DMat3, DMat4, DVec3};
use wgpu::WriteOnly;

use crate::binning::radius::largest_reach;
use crate::binning::{cull_light, influence_radius, LightRadii, LightingMode, TileGrid};
use crate::error::SceneError;
use crate::gpu::types::*;
use crate::scene::{light_distance_ok, light_too_far, Light, LightKind, Scene};
use crate::settings::RenderSettings;
use crate::shader::{GBufferKey, LightingKey};

const LIGHT_BYTES: usize = std::mem::size_of::<GpuLight>();
const CULL_BYTES: usize = std::mem::size_of::<GpuCullLight>();

use crate::view_lights::f3;
pub use crate::view_lights::{ViewLight, ViewLightKind, ViewLights};

/// A texture's UV transform as the two rows the shader dots with (u, v, 1).
fn uv_rows(t: Option<&crate::scene::TextureRef>) -> ([f32; 4], [f32; 4]) {
    let m = t.map_or(DMat3::IDENTITY, |t| t.transform.matrix());
    let row = |r: usize| [m.x_axis[r] as f32, m.y_axis[r] as f32, m.z_axis[r] as f32, 0.0];
    (row(0), row(1))
}

fn surface(m: &crate::scene::Material) -> GpuSurface {
    let (base_uv0, base_uv1) = uv_rows(m.base_color_texture.as_ref());
    let (emissive_uv0, emissive_uv1) = uv_rows(m.emissive_texture.as_ref());
    GpuSurface {
        base_uv0,
        base_uv1,
        emissive_uv0,
        emissive_uv1,
        emissive: f3(m.emissive),
        alpha: m.alpha as f32,
        alpha_cutoff: match m.alpha_mode {
            crate::scene::AlphaMode::Mask { cutoff } => cutoff as f32,
            _ => -1.0,
        },
        base_set: m.base_color_texture.map_or(0, |t| t.texcoord),
        emissive_set: m.emissive_texture.map_or(0, |t| t.texcoord),
        _pad0: 0,
    }
}

/// Lights per thread below which a frame's light pass does not split: a thread
/// costs tens of microseconds to start.
const MIN_LIGHTS_PER_THREAD: usize = 16_384;

/// The machine's threads for a light pass, at most 8 (looked up once: the
/// lookup reads cgroup files).
pub fn light_threads() -> usize {
    static THREADS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *THREADS.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()).min(8))
}

/// Where [`FrameData::rebuild_lights`] writes the point and spot lights'
/// records: one slot per scene light (`size_of::<GpuLight>()` and
/// `size_of::<GpuCullLight>()` bytes), of which a chunk fills the first ones
/// of its range (see [`LightRun`]). `cull` is None when the frame is not tiled.
pub struct LightOutput<'a> {
    pub shading: WriteOnly<'a, [u8]>,
    pub cull: Option<WriteOnly<'a, [u8]>>,
}

impl LightOutput<'_> {
    /// Bytes of staging a scene of `lights` lights needs: (shading, culling).
    pub fn sizes(lights: usize, tiled: bool) -> (u64, u64) {
        let n = lights as u64;
        (n * LIGHT_BYTES as u64, if tiled { n * CULL_BYTES as u64 } else { 0 })
    }
}

/// One chunk's point and spot lights: their records sit in staging slots
/// `first .. first + count` and belong at `dest .. dest + count` of the
/// storage buffers (`dest` is the number of point/spot lights before them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightRun {
    pub first: u32,
    pub count: u32,
    pub dest: u32,
}

/// What the light pass found besides its records.
#[derive(Debug, Default)]
pub struct LightScan {
    /// The first problem a chunk met (light validation or distance). The
    /// renderer then runs [`Scene::validate_frame`], whose first error (in
    /// its own order) is the one reported.
    pub error: Option<SceneError>,
    /// The chunked pixel sum is far enough under the limit that the
    /// sequential one ([`Scene::validate_frame`]'s) is too; false: run that check.
    pub sum_fits: bool,
    /// CPU time of the helper threads (not the calling thread's).
    pub helper_cpu: Duration,
    /// Time the calling thread waited for the helpers after its own chunk.
    pub helper_wait: Duration,
}

/// One chunk's results, kept between frames for their allocations.
#[derive(Default)]
struct LightChunk {
    count: u32,
    error: Option<SceneError>,
    sum: f64,
    has_spot: bool,
    has_specular: bool,
    has_ambient: bool,
    directional: Vec<GpuLight>,
    cpu: Duration,
    // Kept only with `keep`:
    directional_view: Vec<ViewLight>,
    local_view: Vec<ViewLight>,
    radii: Vec<LightRadii>,
    cull: Vec<GpuCullLight>,
}

/// Writes one record into its staging slot. On x86-64 with non-temporal
/// stores: they fill whole cache lines without reading them first, where a
/// plain store reads each line of the 144 MB of records at a million lights
/// before writing it; [`stream_fence`] must follow before the memory is handed on.
#[inline]
fn stream<const N: usize>(mut slot: WriteOnly<'_, [u8; N]>, bytes: [u8; N]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{__m128i, _mm_loadu_si128, _mm_stream_si128};
        let dst = slot.as_raw_ptr().as_ptr().cast::<u8>();
        if N.is_multiple_of(16) && (dst as usize).is_multiple_of(16) {
            for k in (0..N).step_by(16) {
                // SAFETY: `dst` is valid for writes of N bytes (the slot) and
                // 16-byte aligned, and k + 16 ≤ N; `bytes` is read in bounds.
                // Nothing is read through `dst`, as `WriteOnly` requires.
                unsafe {
                    let v = _mm_loadu_si128(bytes.as_ptr().add(k).cast::<__m128i>());
                    _mm_stream_si128(dst.add(k).cast::<__m128i>(), v);
                }
            }
            return;
        }
    }
    slot.write(bytes);
}

/// Orders the calling thread's non-temporal stores before what follows (the
/// join that hands its chunk back, the unmap and the GPU copy).
#[inline]
fn stream_fence() {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE is part of the x86-64 baseline.
    #[allow(unused_unsafe)]
    unsafe {
        std::arch::x86_64::_mm_sfence();
    }
}

/// Lights read ahead of the one being written (see [`prefetch`]).
const PREFETCH_AHEAD: usize = 8;

/// Asks for a light's cache lines ahead of use: the pass reads lights in
/// order, but each takes long enough (validation, transforms, radii) that the
/// hardware prefetcher leaves the first load of every light missing.
#[inline]
fn prefetch<T>(v: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let p = (v as *const T).cast::<i8>();
        for offset in (0..std::mem::size_of::<T>()).step_by(64) {
            // SAFETY: a prefetch is a hint and never faults; the address is within `v`.
            #[allow(unused_unsafe)]
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(offset));
            }
        }
    }
}

/// A chunk's staging slots, to hand to its thread.
struct Slots<'a>(WriteOnly<'a, [u8]>);

// SAFETY: a `WriteOnly<[u8]>` is an exclusive, write-only reference to bytes,
// like `&mut [u8]`, which is `Send`; wgpu 30 implements `Send` for
// `WriteOnly<T>` only where `T: Send + Sized`, which leaves slices out.
unsafe impl Send for Slots<'_> {}

struct LightContext {
    view: DMat4,
    rot: DMat3,
    cutoff: f64,
    /// The largest material coefficients (K_a, K_d, K_s) of the pixel-sum check.
    k: [f64; 3],
    keep: bool,
}

impl LightChunk {
    /// Validates, transforms and writes `lights` (scene lights from index `first`).
    fn run(
        &mut self,
        cx: &LightContext,
        first: usize,
        lights: &[Light],
        shading: WriteOnly<'_, [u8]>,
        cull: Option<WriteOnly<'_, [u8]>>,
    ) {
        self.count = 0;
        self.error = None;
        self.sum = 0.0;
        (self.has_spot, self.has_specular, self.has_ambient) = (false, false, false);
        self.directional.clear();
        self.directional_view.clear();
        self.local_view.clear();
        self.radii.clear();
        self.cull.clear();
        self.write(cx, first, lights, shading, cull);
        stream_fence();
    }

    fn write(
        &mut self,
        cx: &LightContext,
        first: usize,
        lights: &[Light],
        shading: WriteOnly<'_, [u8]>,
        cull: Option<WriteOnly<'_, [u8]>>,
    ) {
        let (mut shading, _) = shading.into_chunks::<LIGHT_BYTES>();
        let mut cull = cull.map(|c| c.into_chunks::<CULL_BYTES>().0);
        let [ka, kd, ks] = cx.k;
        for (k, l) in lights.iter().enumerate() {
            let i = first + k;
            if let Some(ahead) = lights.get(k + PREFETCH_AHEAD) {
                prefetch(ahead);
            }
            // The checks of Scene::validate_frame (its labels and messages are made only on failure).
            if let Err(e) = l.validate(i) {
                self.error = Some(e);
                return;
            }
            if !l.on {
                if let LightKind::Point { position, .. } | LightKind::Spot { position, .. } = &l.kind {
                    if let Err(d) = light_distance_ok(cx.view.transform_point3(*position)) {
                        self.error = Some(light_too_far(i, l, d));
                        return;
                    }
                }
                continue;
            }
            let v = ViewLight::from_light(i, l, &cx.view, &cx.rot);
            self.sum += l.pixel_term(ka, kd, ks);
            self.has_specular |= l.specular.max_element() > 0.0;
            self.has_ambient |= l.ambient.max_element() > 0.0;
            let g = v.to_gpu();
            if v.kind == ViewLightKind::Directional {
                self.directional.push(g);
                if cx.keep {
                    self.directional_view.push(v);
                }
                continue;
            }
            if let Err(d) = light_distance_ok(v.position) {
                self.error = Some(light_too_far(i, l, d));
                return;
            }
            self.has_spot |= v.kind == ViewLightKind::Spot;
            if let Some(slot) = shading.split_off_first() {
                stream(slot, bytemuck::cast(g));
            }
            if let Some(cull) = cull.as_mut() {
                let r = if v.kind == ViewLightKind::Spot || cx.keep {
                    influence_radius(&v, cx.cutoff)
                } else {
                    // A point light's record has no ambient radius: spare its square root and divisions.
                    LightRadii { radius: largest_reach(&v, cx.cutoff), ambient: f64::NAN }
                };
                let c = cull_light(&v, r);
                if let Some(slot) = cull.split_off_first() {
                    stream(slot, bytemuck::cast(c));
                }
                if cx.keep {
                    self.radii.push(r);
                    self.cull.push(c);
                }
            }
            if cx.keep {
                self.local_view.push(v);
            }
            self.count += 1;
        }
    }
}

/// Everything a frame uploads. The renderer keeps one and refills it every
/// frame, so its vectors are allocated once.
#[derive(Default)]
pub struct FrameData {
    pub frame: GpuFrame,
    pub materials: Vec<GpuMaterial>,
    /// What the G-buffer's texture path reads of each material (uploaded on textured frames).
    pub surfaces: Vec<GpuSurface>,
    pub instances: Vec<GpuInstance>,
    pub dir_lights: Vec<GpuLight>,
    /// Point and spot lights this frame; their records are in staging memory, placed by `light_runs`.
    pub n_local: u32,
    pub light_runs: Vec<LightRun>,
    pub key: Option<LightingKey>,
    pub gbuffer_key: GBufferKey,
    /// The lights in f64 view space, influence radii and culling records:
    /// filled only when `rebuild_lights` was asked to keep them (radii and
    /// culling records on tiled frames only).
    pub view_lights: ViewLights,
    pub radii: Vec<LightRadii>,
    pub cull_lights: Vec<GpuCullLight>,
    /// The camera's near-plane distance (binning clips light spheres by it).
    pub near: f32,
    has_spot: bool,
    has_specular_light: bool,
    has_light_ambient: bool,
    chunks: Vec<LightChunk>,
}

impl FrameData {
    /// The light pass: validates every light as [`Scene::validate_frame`]
    /// does, writes the point and spot lights' shading records (and, with
    /// `out.cull`, their culling records) into `out`, keeps the directional
    /// records, and — with `keep` — the f64 view-space lights, radii and
    /// culling records. Scene order is kept within each kind. The rest of the
    /// frame's validation (`validate_globals` first; instances and the pixel
    /// sum after) is the caller's; `rebuild` needs this to have run.
    /// `threads`: how many threads it may use (one per chunk of at least
    /// 16,384 lights).
    pub fn rebuild_lights(
        &mut self,
        scene: &Scene,
        settings: &RenderSettings,
        keep: bool,
        threads: usize,
        out: LightOutput<'_>,
    ) -> LightScan {
        let n = scene.lights.len();
        let chunks = threads.min(n / MIN_LIGHTS_PER_THREAD).max(1);
        self.rebuild_lights_in(scene, settings, keep, chunks, out)
    }

    /// [`Self::rebuild_lights`] in exactly `threads` chunks (at least one).
    fn rebuild_lights_in(
        &mut self,
        scene: &Scene,
        settings: &RenderSettings,
        keep: bool,
        threads: usize,
        out: LightOutput<'_>,
    ) -> LightScan {
        let threads = threads.max(1);
        let view = scene.camera.view_matrix();
        let cx = LightContext {
            view,
            rot: DMat3::from_mat4(view),
            cutoff: settings.cutoff,
            k: scene.max_coefficients(),
            keep,
        };
        let lights = &scene.lights[..];
        let n = lights.len();
        self.chunks.resize_with(threads.max(self.chunks.len()), LightChunk::default);
        let bounds = |c: usize| c * n / threads;
        let mut scan = LightScan::default();
        {
            // Each chunk's slots, cut from the front of the staging regions.
            let (mut shading, mut cull) = (out.shading, out.cull);
            let mut work = Vec::with_capacity(threads);
            for (c, chunk) in self.chunks.iter_mut().take(threads).enumerate() {
                let (a, b) = (bounds(c), bounds(c + 1));
                let (own_shading, rest) = shading.split_at((b - a) * LIGHT_BYTES);
                shading = rest;
                let own_cull = cull.take().map(|w| {
                    let (own, rest) = w.split_at((b - a) * CULL_BYTES);
                    cull = Some(rest);
                    own
                });
                work.push((chunk, a, &lights[a..b], Slots(own_shading), own_cull.map(Slots)));
            }
            let cx = &cx;
            std::thread::scope(|s| {
                let mut work = work.into_iter();
                let own = work.next();
                let helpers: Vec<_> = work
                    .map(|(chunk, a, lights, sh, cu)| {
                        s.spawn(move || {
                            // Whole, not by field: the wrappers are what is Send.
                            let (sh, cu) = (sh, cu);
                            let start = crate::clock::thread_cpu_time();
                            chunk.run(cx, a, lights, sh.0, cu.map(|c| c.0));
                            chunk.cpu = match (start, crate::clock::thread_cpu_time()) {
                                (Some(a), Some(b)) => b.saturating_sub(a),
                                _ => Duration::ZERO,
                            };
                        })
                    })
                    .collect();
                if let Some((chunk, a, lights, sh, cu)) = own {
                    chunk.run(cx, a, lights, sh.0, cu.map(|c| c.0));
                }
                let waiting = Instant::now();
                for h in helpers {
                    if let Err(panic) = h.join() {
                        std::panic::resume_unwind(panic);
                    }
                }
                scan.helper_wait = waiting.elapsed();
            });
        }
        // Merge the chunks in order: chunk 0's vectors become the frame's (swapped, not copied).
        let chunks = &mut self.chunks[..threads];
        self.dir_lights.clear();
        self.view_lights.directional.clear();
        self.light_runs.clear();
        std::mem::swap(&mut self.view_lights.local, &mut chunks[0].local_view);
        std::mem::swap(&mut self.radii, &mut chunks[0].radii);
        std::mem::swap(&mut self.cull_lights, &mut chunks[0].cull);
        let (mut dest, mut sum) = (0u32, scene.ambient.max_element() * cx.k[0]);
        (self.has_spot, self.has_specular_light, self.has_light_ambient) = (false, false, false);
        for (c, chunk) in chunks.iter_mut().enumerate() {
            if scan.error.is_none() {
                scan.error = chunk.error.take();
            }
            if c > 0 {
                self.view_lights.local.append(&mut chunk.local_view);
                self.radii.append(&mut chunk.radii);
                self.cull_lights.append(&mut chunk.cull);
            }
            self.dir_lights.extend_from_slice(&chunk.directional);
            self.view_lights.directional.append(&mut chunk.directional_view);
            self.light_runs.push(LightRun { first: bounds(c) as u32, count: chunk.count, dest });
            dest += chunk.count;
            sum += chunk.sum;
            self.has_spot |= chunk.has_spot;
            self.has_specular_light |= chunk.has_specular;
            self.has_light_ambient |= chunk.has_ambient;
            if c > 0 {
                scan.helper_cpu += chunk.cpu;
            }
        }
        self.n_local = dest;
        // Sums of n positive terms in two orders differ by under 2n·2⁻⁵³ of the sum.
        let margin = 4.0 * (n as f64 + 2.0) * f64::EPSILON;
        scan.sum_fits = sum.is_finite() && sum * (1.0 + margin) <= crate::scene::MAX_PIXEL_SUM;
        scan
    }

    /// The rest of [`Scene::validate_frame`] after a light pass gave `scan`,
    /// but the instances' own checks: the first error is the one
    /// `validate_frame` would give.
    pub fn finish_validation(scene: &Scene, scan: &mut LightScan) -> Result<(), SceneError> {
        if let Some(e) = scan.error.take() {
            scene.validate_frame()?;
            return Err(e);
        }
        scene.validate_instance_ranges()?;
        if !scan.sum_fits {
            scene.validate_pixel_sum()?;
        }
        Ok(())
    }

    /// The copies from staging into the storage buffers, in records:
    /// (staging slot, destination record, count); adjacent runs merged.
    pub fn light_copies(&self) -> impl Iterator<Item = (u32, u32, u32)> + '_ {
        let mut runs = self.light_runs.iter().filter(|r| r.count > 0).peekable();
        std::iter::from_fn(move || {
            let r = runs.next()?;
            let (first, dest, mut count) = (r.first, r.dest, r.count);
            while let Some(next) = runs.next_if(|n| n.first == first + count && n.dest == dest + count) {
                count += next.count;
            }
            Some((first, dest, count))
        })
    }

    /// Refills everything but the lights for this frame, reusing the
    /// allocations; `rebuild_lights` must have run on the validated scene.
    pub fn rebuild(&mut self, scene: &Scene, settings: &RenderSettings, width: u32, height: u32) {
        let view = scene.camera.view_matrix();
        let aspect = width as f64 / height as f64;
        let proj = scene.camera.projection_matrix(aspect);
        self.near = match scene.camera.projection {
            crate::scene::Projection::Perspective { near, .. }
            | crate::scene::Projection::Orthographic { near, .. } => near as f32,
        };
        self.materials.clear();
        self.materials.extend(scene.materials.iter().map(|m| GpuMaterial {
            ka: f3(m.ka()),
            shininess: (m.shininess * settings.specular.exponent_scale()) as f32,
            kd: f3(m.diffuse),
            _pad0: 0.0,
            ks: f3(m.specular),
            _pad1: 0.0,
            ks_tint: f3(m.specular_tint),
            _pad2: 0.0,
        }));
        let used = |f: &dyn Fn(&crate::scene::Instance) -> bool| scene.instances.iter().any(f);
        let textured =
            used(&|i| scene.materials[i.material].needs_texture_path() || scene.meshes[i.mesh].colors.is_some());
        let emissive = used(&|i| scene.materials[i.material].emits());
        let compact = settings.gbuffer == crate::settings::GBufferPrecision::Compact;
        self.gbuffer_key = GBufferKey { textured: textured || emissive, emissive, compact };
        self.surfaces.clear();
        if textured {
            self.surfaces.extend(scene.materials.iter().map(surface));
        }
        self.instances.clear();
        self.instances.extend(scene.instances.iter().map(|inst| {
            let mv = view * inst.transform;
            let m3 = DMat3::from_mat4(mv);
            let nm = m3.inverse().transpose();
            let col = |c: DVec3| [c.x as f32, c.y as f32, c.z as f32, 0.0];
            GpuInstance {
                model_view: mv.as_mat4().to_cols_array_2d(),
                normal_matrix: [col(nm.x_axis), col(nm.y_axis), col(nm.z_axis)],
                material: inst.material as u32,
                mirrored: (m3.determinant() < 0.0) as u32,
                ..Default::default()
            }
        }));
        let tiled = Self::culls(settings) && self.n_local > 0;
        let gouraud = settings.shading == crate::settings::Shading::Gouraud;
        let has_specular = scene.materials.iter().any(|m| m.specular.max_element() > 0.0) && self.has_specular_light;
        let has_light_ambient = self.has_light_ambient;
        self.key = Some(LightingKey {
            has_directional: !self.dir_lights.is_empty(),
            has_local: self.n_local > 0,
            has_spot: self.has_spot,
            // One pipeline for both models where neither is compiled in.
            specular: if has_specular {
                settings.specular.shader_model()
            } else {
                crate::shader::SpecularModel::BlinnPhong
            },
            tiled,
            accumulate: false,
            has_specular,
            has_light_ambient,
            tile_size: if tiled { settings.tile_size } else { 0 },
            infinite_viewer: settings.viewer == crate::settings::Viewer::Infinite,
            f16: settings.arithmetic == crate::settings::Arithmetic::F16,
            gouraud,
            // Gouraud lights with the materials alone: no per-pixel colour or emission.
            textured: self.gbuffer_key.textured && !gouraud,
            emissive: self.gbuffer_key.emissive && !gouraud,
            compact,
        });
        let grid = tiled.then(|| TileGrid::new(width, height, settings.tile_size));
        self.frame = GpuFrame {
            proj: proj.as_mat4().to_cols_array_2d(),
            ambient: f3(scene.ambient),
            ortho: scene.camera.is_orthographic() as u32,
            background: f3(scene.background),
            n_dir: self.dir_lights.len() as u32,
            size: [width, height],
            n_local: self.n_local,
            exposure: settings.exposure_ev.exp2() as f32,
            tonemap: settings.tonemap as u32,
            tile_size: grid.map_or(0, |g| g.tile_size),
            tiles_x: grid.map_or(0, |g| g.tiles_x),
            tiles_y: grid.map_or(0, |g| g.tiles_y),
        };
    }

    /// Whether frames under `settings` bin their point and spot lights (when
    /// they have any), so the light pass writes culling records.
    pub fn culls(settings: &RenderSettings) -> bool {
        settings.lighting == LightingMode::Tiled && settings.shading != crate::settings::Shading::Gouraud
    }

    /// The lighting variant this frame needs (after `rebuild`).
    pub fn key(&self) -> LightingKey {
        self.key.expect("FrameData::rebuild ran")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::{stress, StressParams};
    use crate::scene::Attenuation;
    use crate::settings::Shading;

    /// `ViewLights::rebuild` as it was before the light pass (the oracle the
    /// pass's records are held to, bit for bit).
    fn old_view_lights(scene: &Scene, view: &DMat4) -> ViewLights {
        let rot = DMat3::from_mat4(*view);
        let mut out = ViewLights::default();
        for (i, l) in scene.lights.iter().enumerate().filter(|(_, l)| l.on) {
            let base = |kind, position, to_light, attenuation, range, cos_inner, cos_outer| ViewLight {
                kind,
                source: i,
                position,
                to_light,
                ambient: l.ambient,
                diffuse: l.diffuse,
                specular: l.specular,
                attenuation,
                range,
                cos_inner,
                cos_outer,
            };
            match &l.kind {
                LightKind::Directional { direction } => out.directional.push(base(
                    ViewLightKind::Directional,
                    DVec3::ZERO,
                    (rot * -*direction).normalize(),
                    Attenuation::NONE,
                    None,
                    0.0,
                    0.0,
                )),
                LightKind::Point { position, attenuation, range } => out.local.push(base(
                    ViewLightKind::Point,
                    view.transform_point3(*position),
                    DVec3::ZERO,
                    *attenuation,
                    *range,
                    0.0,
                    0.0,
                )),
                LightKind::Spot { position, direction, attenuation, range, inner, outer } => out.local.push(base(
                    ViewLightKind::Spot,
                    view.transform_point3(*position),
                    (rot * -*direction).normalize(),
                    *attenuation,
                    *range,
                    inner.cos(),
                    outer.cos(),
                )),
            }
        }
        out
    }

    /// Every kind of light, on and off, with and without a range, ambient or
    /// not, in a pattern that puts gaps (directional, off) in every chunk.
    fn mixed_scene(n: usize) -> Scene {
        let mut scene = stress(StressParams { lights: 0, ..Default::default() });
        let rgb = DVec3::new;
        scene.lights = (0..n)
            .map(|i| {
                let f = i as f64;
                let pos = rgb((f * 0.37).sin() * 15.0, 0.3 + (f * 0.11).cos().abs() * 3.0, (f * 0.73).cos() * 15.0);
                let color = rgb(0.2 + (f * 0.5).sin().abs(), 0.7, 0.1 + (f * 0.9).cos().abs());
                let att = Attenuation::new(1.0, 0.05 * (i % 3) as f64, 0.25 * (i % 2) as f64);
                let mut l = match i % 7 {
                    0 => Light::directional("d", rgb(0.3, -1.0, 0.2 + f * 1e-3), color * 0.1, color * 0.2, color),
                    1 | 3 | 5 => Light::point("p", pos, color, att),
                    _ => {
                        let inner = (0.05 + (f * 0.13).sin().abs()).min(1.4);
                        let outer = (inner + 0.01 * (i % 5) as f64).min(std::f64::consts::FRAC_PI_2);
                        Light::spot("s", pos, rgb(0.1, -1.0, -0.2), color, att, inner, outer)
                    }
                };
                if i % 4 == 1 {
                    l.ambient = color * 0.02;
                }
                if i % 3 == 0 {
                    l = l.with_range(Some(1.0 + (i % 11) as f64));
                }
                l.on = i % 5 != 3;
                l
            })
            .collect();
        scene
    }

    /// Runs the light pass in `chunks` chunks into plain memory and applies its copies.
    fn pass(
        scene: &Scene,
        settings: &RenderSettings,
        keep: bool,
        chunks: usize,
    ) -> (FrameData, LightScan, Vec<u8>, Vec<u8>) {
        let culls = FrameData::culls(settings);
        let (a, b) = LightOutput::sizes(scene.lights.len(), culls);
        // A pattern no record has, so a slot left unwritten shows.
        let (mut shading, mut cull) = (vec![0xA5u8; a as usize], vec![0xA5u8; b as usize]);
        let mut data = FrameData::default();
        let out = LightOutput {
            shading: WriteOnly::from_mut(&mut shading[..]),
            cull: culls.then(|| WriteOnly::from_mut(&mut cull[..])),
        };
        let scan = data.rebuild_lights_in(scene, settings, keep, chunks, out);
        let n = data.n_local as usize;
        let (mut lights, mut culled) = (vec![0u8; n * LIGHT_BYTES], vec![0u8; if culls { n * CULL_BYTES } else { 0 }]);
        for (first, dest, count) in data.light_copies() {
            let (f, d, c) = (first as usize, dest as usize, count as usize);
            lights[d * LIGHT_BYTES..(d + c) * LIGHT_BYTES]
                .copy_from_slice(&shading[f * LIGHT_BYTES..(f + c) * LIGHT_BYTES]);
            if culls {
                culled[d * CULL_BYTES..(d + c) * CULL_BYTES]
                    .copy_from_slice(&cull[f * CULL_BYTES..(f + c) * CULL_BYTES]);
            }
        }
        (data, scan, lights, culled)
    }

    #[test]
    fn records_equal_the_f64_view_lights_bit_for_bit() {
        for n in [0, 1, 6, 7, 50, 1000] {
            let scene = mixed_scene(n);
            let view = scene.camera.view_matrix();
            let old = old_view_lights(&scene, &view);
            assert_eq!(ViewLights::new(&scene, &view).local, old.local, "ViewLights::new follows the old code");
            for shading in [Shading::PerPixel, Shading::Gouraud] {
                for lighting in [LightingMode::Tiled, LightingMode::BruteForce] {
                    let settings = RenderSettings { shading, lighting, ..Default::default() };
                    let cutoff = settings.cutoff;
                    let want: Vec<GpuLight> = old.local.iter().map(ViewLight::to_gpu).collect();
                    let want_dir: Vec<GpuLight> = old.directional.iter().map(ViewLight::to_gpu).collect();
                    let radii: Vec<LightRadii> = old.local.iter().map(|l| influence_radius(l, cutoff)).collect();
                    let want_cull: Vec<GpuCullLight> =
                        old.local.iter().zip(&radii).map(|(l, r)| cull_light(l, *r)).collect();
                    let culls = FrameData::culls(&settings);
                    for chunks in [1, 2, 3, 5] {
                        for keep in [false, true] {
                            let case = format!("{n} lights, {shading:?}, {lighting:?}, {chunks} chunks, keep {keep}");
                            let (data, scan, lights, culled) = pass(&scene, &settings, keep, chunks);
                            assert!(scan.error.is_none() && scan.sum_fits, "{case}");
                            assert_eq!(data.n_local as usize, old.local.len(), "{case}");
                            assert_eq!(lights, bytemuck::cast_slice::<GpuLight, u8>(&want), "{case}: shading records");
                            let dir: &[u8] = bytemuck::cast_slice(&data.dir_lights);
                            assert_eq!(dir, bytemuck::cast_slice::<GpuLight, u8>(&want_dir), "{case}");
                            if culls {
                                let want: &[u8] = bytemuck::cast_slice(&want_cull);
                                assert_eq!(culled, want, "{case}: culling records");
                            }
                            if keep {
                                assert_eq!(data.view_lights.local, old.local, "{case}");
                                assert_eq!(data.view_lights.directional, old.directional, "{case}");
                                if culls {
                                    let got: &[u8] = bytemuck::cast_slice(&data.cull_lights);
                                    assert_eq!(got, bytemuck::cast_slice::<GpuCullLight, u8>(&want_cull), "{case}");
                                    let bits = |r: &[LightRadii]| {
                                        r.iter().map(|r| (r.radius.to_bits(), r.ambient.to_bits())).collect::<Vec<_>>()
                                    };
                                    assert_eq!(bits(&data.radii), bits(&radii), "{case}: radii");
                                }
                            } else {
                                assert!(data.view_lights.local.is_empty() && data.cull_lights.is_empty(), "{case}");
                            }
                            // The frame's key from the pass's flags, against the old formulas.
                            let mut data = data;
                            data.rebuild(&scene, &settings, 64, 36);
                            let key = data.key();
                            let on = || scene.lights.iter().filter(|l| l.on);
                            let specular = scene.materials.iter().any(|m| m.specular.max_element() > 0.0)
                                && on().any(|l| l.specular.max_element() > 0.0);
                            assert_eq!(key.has_spot, old.has_spot(), "{case}");
                            assert_eq!(key.has_specular, specular, "{case}");
                            assert_eq!(key.has_light_ambient, on().any(|l| l.ambient.max_element() > 0.0), "{case}");
                            assert_eq!(key.has_local, !old.local.is_empty(), "{case}");
                            assert_eq!(key.has_directional, !old.directional.is_empty(), "{case}");
                            assert_eq!(key.tiled, culls && !old.local.is_empty(), "{case}");
                        }
                    }
                }
            }
        }
    }

    /// The renderer's order: globals, the light pass, the rest, the instances.
    fn frame_validation(scene: &Scene, chunks: usize) -> Result<(), SceneError> {
        scene.validate_globals()?;
        let (_, mut scan, _, _) = pass(scene, &RenderSettings::default(), false, chunks);
        FrameData::finish_validation(scene, &mut scan)?;
        scene.validate_instances()
    }

    #[test]
    fn errors_are_validate_frames() {
        let n = 200;
        let far = DVec3::new(0.0, 0.0, 2e18);
        let mut cases: Vec<(&str, Scene)> = vec![("valid", mixed_scene(n))];
        let mut add = |name: &'static str, f: &dyn Fn(&mut Scene)| {
            let mut s = mixed_scene(n);
            f(&mut s);
            cases.push((name, s));
        };
        add("NaN diffuse at 150", &|s| s.lights[150].diffuse.y = f64::NAN);
        add("negative specular, named", &|s| {
            s.lights[77].specular.x = -1.0;
            s.lights[77].name = "key".into();
        });
        add("a far light before a bad field", &|s| {
            s.lights[10].kind = LightKind::Point { position: far, attenuation: Attenuation::NONE, range: None };
            s.lights[190].ambient.z = f64::INFINITY;
        });
        add("far light, switched off", &|s| {
            s.lights[3].kind = LightKind::Point { position: far, attenuation: Attenuation::NONE, range: None };
            s.lights[3].on = false;
        });
        add("bad field, switched off", &|s| {
            s.lights[120].diffuse.x = f64::NAN;
            s.lights[120].on = false;
        });
        add("inner > outer", &|s| {
            let l = &mut s.lights[2];
            l.kind = LightKind::Spot {
                position: DVec3::ONE,
                direction: DVec3::NEG_Y,
                attenuation: Attenuation::NONE,
                range: None,
                inner: 0.5,
                outer: 0.4,
            };
        });
        add("zero range", &|s| s.lights[199] = s.lights[199].clone().with_range(Some(0.0)));
        add("zero direction", &|s| {
            s.lights[0].kind = LightKind::Directional { direction: DVec3::ZERO };
        });
        add("attenuation past f32", &|s| {
            s.lights[101].kind =
                LightKind::Point { position: DVec3::ONE, attenuation: Attenuation::new(1e39, 0.0, 0.0), range: None };
        });
        // Each term fits f32; their sum at one pixel does not.
        add("pixel sum overflows", &|s| {
            for l in &mut s.lights[100..] {
                l.diffuse = DVec3::splat(1e37);
            }
        });
        add("bad material before lights", &|s| {
            s.materials[0].diffuse.x = -1.0;
            s.lights[5].diffuse.x = f64::NAN;
        });
        for (name, scene) in &cases {
            let want = scene.validate_frame();
            for chunks in [1, 2, 3] {
                assert_eq!(frame_validation(scene, chunks), want, "{name}, {chunks} chunks");
            }
            if *name != "valid" {
                assert!(want.is_err(), "{name} is a bad scene");
            }
        }
    }

    /// A sum within rounding of the limit goes to the sequential check, which decides.
    #[test]
    fn pixel_sum_at_the_limit_follows_validate_frame() {
        let mut scene = mixed_scene(64);
        let [ka, kd, ks] = scene.max_coefficients();
        let terms = scene.lights.iter().filter(|l| l.on).count() as f64;
        let base = scene.ambient.max_element() * ka;
        for scale in [1.0 - 1e-15, 1.0, 1.0 + 1e-15] {
            let per_light = (crate::scene::MAX_PIXEL_SUM - base) * scale / terms;
            for l in &mut scene.lights {
                let c = per_light / (ka + kd + ks);
                (l.ambient, l.diffuse, l.specular) = (DVec3::splat(c), DVec3::splat(c), DVec3::splat(c));
            }
            let want = scene.validate_frame();
            for chunks in [1, 2, 3] {
                assert_eq!(frame_validation(&scene, chunks), want, "scale {scale}, {chunks} chunks");
            }
        }
    }

    #[test]
    fn copies_merge_adjacent_runs_only() {
        let data = FrameData {
            light_runs: vec![
                LightRun { first: 0, count: 10, dest: 0 },
                LightRun { first: 10, count: 5, dest: 10 },
                LightRun { first: 20, count: 0, dest: 15 },
                LightRun { first: 30, count: 4, dest: 15 },
            ],
            ..Default::default()
        };
        assert_eq!(data.light_copies().collect::<Vec<_>>(), [(0, 0, 15), (30, 15, 4)]);
    }
}
