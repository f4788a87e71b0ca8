//! The light pass ([`FrameData::rebuild_lights`]): every scene light read
//! once, validated (by the scene's own checks, called in one direction),
//! turned into a [`ViewLight`] on the stack and from that into its shading
//! record ([`GpuLight`]), influence radii and culling record
//! ([`GpuCullLight`]), which are written straight into the staging memory the
//! GPU copies from (see [`staging`](super::staging) for the stores).
//!
//! The lights are split into contiguous chunks, one per core, and a chunk
//! writes its records from the slot of its first light on, so no chunk waits
//! for another's count: the copies into the storage buffers close the gaps
//! left by directional and switched-off lights ([`FrameData::light_copies`]).
//! The f64 view-space lights are kept only where asked for (`keep`: the
//! reference, the dump and the tests read them).

use std::time::{Duration, Instant};

use glam::{DMat3, DMat4};
use wgpu::WriteOnly;

use super::staging::{prefetch, stream, stream_fence, Slots};
use super::FrameData;
use crate::binning::radius::largest_reach;
use crate::binning::{cull_light, influence_radius, LightRadii};
use crate::error::SceneError;
use crate::gpu::types::*;
use crate::scene::{light_distance_ok, light_too_far, Light, LightKind, Scene};
use crate::settings::RenderSettings;
use crate::view_lights::{ViewLight, ViewLightKind};

pub(super) const LIGHT_BYTES: usize = std::mem::size_of::<GpuLight>();
pub(super) const CULL_BYTES: usize = std::mem::size_of::<GpuCullLight>();

/// Lights read ahead of the one being written (see [`prefetch`]).
const PREFETCH_AHEAD: usize = 8;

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
pub(super) struct LightChunk {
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
    pub(super) fn rebuild_lights_in(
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
}
