//! `prepare`: everything a frame does on the CPU before anything is recorded.
//! The scene is validated (its error is the one `Scene::validate_frame`
//! gives), the lights that changed are staged for the light transform, every
//! other upload is gathered into one staging buffer, pipelines are compiled
//! for the frame's keys, buffers grow where the plan asks, and the batches of
//! a tiled frame are planned. List totals that have come back from earlier
//! frames are taken first (without waiting), so the plan grows as soon as it
//! can.

use std::mem::size_of;
use std::time::Duration;
// std's Instant panics on the web; web-time's is std's elsewhere and performance.now() there.
use web_time::Instant;

use super::plan::{self, BatchLimits, FrameCapacities};
use super::{FrameInfo, FrameTiming, ListTotals, RenderTarget, Renderer, TargetShape};
use crate::binning::{Culling, LightingMode, TileGrid};
use crate::clock::thread_cpu_time;
use crate::error::{Error, Result};
use crate::frame::FrameData;
use crate::gpu::tiles::TileNeeds;
use crate::gpu::types::*;
use crate::light_set::gpu::{cutoff_down, intensity_cap};
use crate::light_set::record::{self, TransformPrecision, CAMERA_BYTES, PRECISE_BYTES};
use crate::light_set::Layout;
use crate::passes::layers;
use crate::passes::lighting::{MAX_DIRECTIONAL_LIGHTS, MAX_LIGHTS_PER_PASS};
use crate::scene::Scene;
use crate::scene::{light_distance_ok, light_too_far, LightKind, MAX_PIXEL_SUM};
use crate::settings::LightTransform;
use crate::shader::{BinningKey, HandoffKey, LightingKey, OutputKey};

/// A copy from the frame's upload staging into a buffer, recorded by `encode`.
pub(super) struct UploadCopy {
    pub dst: wgpu::Buffer,
    pub src_offset: u64,
    pub size: u64,
}

/// One batch of a tiled frame.
pub(super) struct BatchPrep {
    pub begin: u32,
    pub count: u32,
    /// First light of the bound window of the light buffers.
    pub light_base: u32,
    /// Where the batch's binning constants are in the upload staging.
    pub params_offset: u64,
}

pub(super) struct TiledPrep {
    pub grid: TileGrid,
    pub bin_key: BinningKey,
    pub batches: Vec<BatchPrep>,
    pub caps: FrameCapacities,
    /// The tile-bounds pass sums `Culling::Auto`'s statistic.
    pub auto: bool,
}

/// The light transform of the frame being prepared.
#[derive(Clone, Copy)]
pub(super) struct TransformPrep {
    pub precision: TransformPrecision,
    /// Records staged for the scatter.
    pub updates: u32,
    /// Places to transform.
    pub places: u32,
    pub view: glam::DMat4,
    /// The GPU-written lights' validation constants (None: none this frame).
    pub gpu: Option<GpuLightParams>,
}

impl Default for TransformPrep {
    fn default() -> Self {
        TransformPrep {
            precision: TransformPrecision::F32Pairs,
            updates: 0,
            places: 0,
            view: glam::DMat4::IDENTITY,
            gpu: None,
        }
    }
}

/// What `prepare` leaves for `encode`.
pub(super) struct Prepared {
    pub info: FrameInfo,
    pub shape: TargetShape,
    pub first_key: LightingKey,
    pub later_key: LightingKey,
    /// None: no colour view, no output pass.
    pub out_key: Option<OutputKey>,
    /// The HDR and depth handoffs asked for.
    pub hdr_key: Option<HandoffKey>,
    pub depth_key: Option<HandoffKey>,
    pub copies: Vec<UploadCopy>,
    pub tiled: Option<TiledPrep>,
    /// The layer buffer's capacity in nodes, on frames with transparent layers.
    pub layers: Option<u64>,
}

/// CPU timing of the frame in progress.
#[derive(Default)]
pub(super) struct TimingState {
    start: Option<Instant>,
    start_cpu: Option<Duration>,
    lights: Duration,
    /// Bytes written into staging memory this frame.
    pub(super) uploaded: u64,
}

impl TimingState {
    fn begin(&mut self) {
        *self = TimingState { start: Some(Instant::now()), start_cpu: thread_cpu_time(), ..Default::default() };
    }

    /// The frame's CPU path ends here (the end of encode, or render's submit).
    pub(super) fn mark_submitted(&mut self, out: &mut FrameTiming) {
        let Some(start) = self.start else { return };
        let to_submit = start.elapsed();
        let cpu = match (self.start_cpu, thread_cpu_time()) {
            (Some(a), Some(b)) => b.saturating_sub(a),
            _ => to_submit,
        };
        *out = FrameTiming { cpu, to_submit, lights: self.lights, upload_bytes: self.uploaded };
    }
}

/// Appends `data` to the frame's uploads (4-byte aligned, as buffer copies need).
fn push_upload(bytes: &mut Vec<u8>, copies: &mut Vec<UploadCopy>, dst: &wgpu::Buffer, data: &[u8]) {
    if data.is_empty() {
        return;
    }
    let src_offset = bytes.len() as u64;
    bytes.extend_from_slice(data);
    bytes.resize(bytes.len().next_multiple_of(4), 0);
    copies.push(UploadCopy { dst: dst.clone(), src_offset, size: data.len() as u64 });
}

impl Renderer {
    /// Prepares one frame of `scene` for `target`: validation, the changed lights,
    /// staging writes, pipelines, buffer growth. The scene is validated first;
    /// on an error nothing is left to encode. [`Self::encode`] records it.
    pub fn prepare(&mut self, scene: &Scene, target: &RenderTarget) -> Result<FrameInfo> {
        self.budget.set_limit(self.settings.memory_budget);
        let r = self.prepare_frame(scene, target);
        if r.is_err() {
            // A frame that failed part-way (a buffer refused by the budget after another grew) binds
            // again next frame; the world-space lights were marked for upload where they were replaced.
            self.stale = true;
        }
        self.lost_or(r, "Renderer::prepare")
    }

    fn prepare_frame(&mut self, scene: &Scene, target: &RenderTarget) -> Result<FrameInfo> {
        self.timing.begin();
        self.prepared = None;
        // A failed frame leaves nothing to read back as if it were the last one.
        self.last_info = None;
        self.check_lost("Renderer::prepare")?;
        self.take_totals();
        self.settings.validate()?;
        if self.settings.arithmetic == crate::settings::Arithmetic::F16 && !self.supports_f16() {
            return Err(Error::Unsupported(
                "`arithmetic`: F16 needs the device feature SHADER_F16, which this device was not created with".into(),
            ));
        }
        // Mesh contents were validated by load_scene; the sizes are checked below.
        // Scene::validate_frame's checks in its order, the lights' from the light set.
        scene.validate_globals()?;
        let lights_start = Instant::now();
        self.build_lights(scene)?;
        self.stats.pipelines_created += self.transform_pass.prepare(&self.device, self.transform.precision)?;
        if self.transform.gpu.is_some() {
            self.stats.pipelines_created += self.gpu_lights_pass.prepare(&self.device, self.transform.precision)?;
        }
        self.timing.lights = lights_start.elapsed();
        self.fit_cpu();
        scene.validate_instances()?;
        self.check_target(target)?;
        match &self.geometry {
            None => return Err(Error::GeometryNotLoaded("call Renderer::load_scene first".into())),
            Some(g) if !g.matches(&scene.meshes) => {
                return Err(Error::GeometryNotLoaded(
                    "the scene's meshes differ from those loaded: call load_scene again".into(),
                ))
            }
            _ => {}
        }
        if !self.textures.as_ref().is_some_and(|t| t.matches(&scene.images)) {
            return Err(Error::GeometryNotLoaded(
                "the scene's images differ from those loaded: call load_scene again".into(),
            ));
        }
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let prepared = self.plan_frame(scene, target);
        let oom = crate::gpu::scope::pop_now(oom);
        let validation = crate::gpu::scope::pop_now(validation);
        let prepared = prepared?;
        if let Some(e) = validation.or(oom) {
            return Err(Error::Gpu { context: "Renderer::prepare", message: e.to_string() });
        }
        let info = prepared.info;
        self.prepared = Some(prepared);
        Ok(info)
    }

    /// The CPU's per-light arrays (the light set's, the kept view-space lights)
    /// follow the GPU buffers' headroom rule: after `SHRINK_AFTER_FRAMES`
    /// frames in a row whose lights fill under a quarter of them, they are cut
    /// to twice the use, so a host that once had a million lights does not
    /// keep their CPU memory (about 0.9 GB at 1,000,000, measured by the soak).
    fn fit_cpu(&mut self) {
        let (used, held) = self.light_set.capacity();
        let small = used * 4 < held && held > 1024;
        self.cpu_small_frames = if small { self.cpu_small_frames + 1 } else { 0 };
        if self.cpu_small_frames >= crate::gpu::target::SHRINK_AFTER_FRAMES {
            self.light_set.fit();
            self.data.fit();
            self.cpu_small_frames = 0;
        }
    }

    /// The list totals that have come back (never waits): the plan grows from
    /// them, and overflowing frames are counted.
    pub(super) fn take_totals(&mut self) {
        for t in self.totals.collect(&self.device) {
            if let Some(r) = t.report.filter(|r| self.latest_gpu_report.is_none_or(|l| l.frame < r.frame)) {
                self.latest_gpu_report = Some(r);
            }
            if let Some(l) = t.layers.filter(|l| self.latest_layers.is_none_or(|x| x.frame < l.frame)) {
                self.latest_layers = Some(l);
            }
            if let Some(l) = t.layers.filter(|l| l.dropped_capacity() > 0) {
                // A quarter more than the frame appended, for the next frame with layers.
                self.layer_nodes = self.layer_nodes.max(l.fragments + l.fragments / 4);
                self.stats.layer_overflows += 1;
            }
            // A brute-force frame's slot carries only the GPU-written lights' report (and layer counters).
            if t.caps.batches == 0 {
                continue;
            }
            let overflowed = plan::overflowed(&t.caps, &t.batches);
            if overflowed {
                self.stats.list_overflows += 1;
            }
            if let Some(a) = t.auto {
                self.auto_culling.observe(a);
            }
            self.plan = plan::grow(self.plan, &t.caps, &t.batches);
            let before = self.plan;
            (self.plan, self.plan_small) = plan::shrink(self.plan, &t.batches, self.plan_small);
            self.plan_shrunk |= self.plan != before;
            let sum = |f: fn(&plan::BatchTotals) -> u64| t.batches.iter().map(f).sum();
            self.latest_totals = Some(ListTotals {
                frame: t.frame,
                batches: t.caps.batches,
                list_entries: sum(|b| b.fine),
                coarse_entries: sum(|b| b.coarse),
                overflowed,
            });
        }
    }

    /// The frame's lights: the scene's synced into the light set (or the
    /// set's own, fed by handles), the rest of [`Scene::validate_frame`]'s
    /// light checks from the set's totals, the directional lights turned on
    /// the CPU, and the changed point/spot records written into staging for
    /// the light transform. The error a scene gets is the one `validate_frame` gives.
    fn build_lights(&mut self, scene: &Scene) -> Result<()> {
        let view = scene.camera.view_matrix();
        if self.transform_staged {
            // The last prepared frame's changed records never reached an encoder: upload everything again.
            self.light_set.mark_all();
        }
        match self.light_set.layout() {
            Layout::Scene => {
                if let Err(e) = self.light_set.sync_scene(&scene.lights) {
                    scene.validate_frame()?;
                    return Err(e.into());
                }
            }
            Layout::Handles if !scene.lights.is_empty() => {
                return Err(Error::Scene(crate::error::SceneError::invalid(
                    "scene",
                    "lights",
                    format!(
                        "has {} lights, but this renderer's lights come from handles (Renderer::lights_mut): \
                         leave scene.lights empty, or add them to the light set",
                        scene.lights.len()
                    ),
                )));
            }
            Layout::Handles => {}
        }
        // Every point and spot light (on or off) within reach of f32 from the camera: the box around them
        // answers, unless it reaches that far; then the lights one by one, in slot order.
        if !self.light_set.totals().surely_near(&view) {
            for (i, l) in self.light_set.positioned() {
                if let LightKind::Point { position, .. } | LightKind::Spot { position, .. } = &l.kind {
                    light_distance_ok(view.transform_point3(*position)).map_err(|d| light_too_far(i, l, d))?;
                }
            }
            // A box grown by lights since moved or removed shrinks to the lights' own.
            self.light_set.recount();
        }
        scene.validate_instance_ranges()?;
        let k = scene.max_coefficients();
        let ambient_term = scene.ambient.max_element() * k[0];
        let mut bound = self.light_set.totals().sum_bound(ambient_term, k);
        // NaN (it cannot be, the intensities are validated) would take the exact check too.
        if bound.is_nan() || bound > MAX_PIXEL_SUM {
            // Near the limit: the exact sequential check, then exact sums for the next frames.
            match self.light_set.layout() {
                Layout::Scene => scene.validate_pixel_sum()?,
                Layout::Handles => self.equivalent_scene(scene).validate_pixel_sum()?,
            }
            self.light_set.recount();
            // The exact sums now: the GPU-written lights' cap is made from them.
            bound = self.light_set.totals().sum_bound(ambient_term, k);
        }

        let totals = self.light_set.totals();
        self.data.dir_lights.clear();
        self.data.dir_lights.extend(self.light_set.directional_view(&view).map(|v| v.to_gpu()));
        let cpu_places = self.light_set.places();
        // GPU-written lights take the places after the CPU's; what they are is not known here, so
        // the frame is planned for the capacity and for every kind and term.
        // (The eye is filled in with the transform's camera, in `plan_frame`.)
        let gpu = self.gpu_lights.as_ref().map(|g| {
            let source_base = match self.light_set.layout() {
                Layout::Scene => scene.lights.len() as u32,
                Layout::Handles => cpu_places,
            };
            GpuLightParams {
                capacity: g.capacity,
                base: cpu_places,
                cutoff: cutoff_down(self.settings.cutoff),
                cap: intensity_cap(bound, g.capacity, k),
                source_base,
                cutoff64: self.settings.cutoff,
                ..Default::default()
            }
        });
        let places = cpu_places
            .checked_add(gpu.map_or(0, |g| g.capacity))
            .ok_or_else(|| Error::Unsupported("the CPU's and the GPU-written lights' places pass u32::MAX".into()))?;
        let any = gpu.is_some();
        self.data.set_lights(
            places,
            totals.local,
            any || totals.spot > 0,
            any || totals.specular > 0,
            any || totals.ambient > 0,
        );
        let culls = FrameData::culls(&self.settings);
        if self.keep_lights {
            self.light_set.view_lights(&view, &mut self.data.view_lights);
            self.data.keep_culling(culls && places > 0, self.settings.cutoff);
        } else {
            self.data.view_lights.directional.clear();
            self.data.view_lights.local.clear();
            self.data.keep_culling(false, self.settings.cutoff);
        }

        // The records that changed, into staging; the camera and counts for the transform.
        let precision = self.transform_precision();
        let cutoff = self.settings.cutoff;
        let n = places as u64;
        // The transform binds its arrays whole (the view-space records are the largest, 96 bytes a light).
        let max_binding = self.device.limits().max_storage_buffer_binding_size;
        if n * size_of::<GpuLight>() as u64 > max_binding {
            return Err(Error::Unsupported(format!(
                "{places} point/spot light places: the light transform binds every light's view-space record at \
                 once, at most {} on this device (max_storage_buffer_binding_size {max_binding} bytes)",
                max_binding / size_of::<GpuLight>() as u64
            )));
        }
        let b = &self.budget;
        // A replaced buffer starts empty: every record again (marked at once, in case the next is refused).
        if self.world.reserve(&self.device, b, n * size_of::<GpuWorldLight>() as u64)? {
            self.light_set.mark_all();
            self.stale = true;
        }
        let precise = (CAMERA_BYTES + PRECISE_BYTES) as u64 + n * PRECISE_BYTES as u64;
        if self.precise.reserve(&self.device, &self.budget, precise)? {
            self.light_set.mark_all();
            self.stale = true;
        }
        let pending = self.light_set.pending(cutoff, precision) as u64;
        let world_bytes = pending * size_of::<GpuWorldLight>() as u64;
        let precise_bytes = pending * PRECISE_BYTES as u64;
        let mut grown = self.updates.reserve(&self.device, &self.budget, world_bytes)?;
        grown |= self.update_precise.reserve(&self.device, &self.budget, precise_bytes)?;
        self.stale |= grown;
        // From here the changed records leave the set: until an encoder copies them, a failure
        // means the next frame sends every record again.
        self.transform_staged = true;
        self.light_staging.trim(world_bytes + precise_bytes);
        // One staging buffer: the world records, then the precise parts (the copies split it).
        let written = if pending == 0 {
            self.light_set.drain_records(cutoff, precision, |_| {});
            0
        } else {
            let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
            let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
            let bytes = world_bytes + precise_bytes;
            let staged = (|| -> Result<usize> {
                let buffer = self.light_staging.acquire(&self.device, &self.budget, bytes)?;
                let mut view = buffer
                    .slice(..bytes)
                    .get_mapped_range_mut()
                    .map_err(|e| Error::Gpu { context: "Renderer::prepare (staging)", message: e.to_string() })?;
                let out = view.slice(..);
                let (worlds, precise) = out.split_at(world_bytes as usize);
                let (mut worlds, _) = worlds.into_chunks::<{ size_of::<GpuWorldLight>() }>();
                let (mut precise, _) = precise.into_chunks::<PRECISE_BYTES>();
                Ok(self.light_set.drain_records(cutoff, precision, |r| {
                    if let (Some(w), Some(p)) = (worlds.split_off_first(), precise.split_off_first()) {
                        w.write(bytemuck::cast(r.world));
                        p.write(r.precise);
                    }
                }))
            })();
            self.light_staging.unmap();
            // The scopes are popped whatever happened, so none is left open on the host's device.
            let oom = crate::gpu::scope::pop_now(oom);
            let validation = crate::gpu::scope::pop_now(validation);
            let count = staged?;
            if let Some(e) = validation.or(oom) {
                return Err(Error::Gpu { context: "Renderer::prepare (staging)", message: e.to_string() });
            }
            debug_assert_eq!(count as u64, pending);
            count as u32
        };
        self.transform = TransformPrep { precision, updates: written, places, view, gpu };
        self.timing.uploaded += world_bytes + precise_bytes;
        Ok(())
    }

    /// The arithmetic of this frame's light transform.
    pub(super) fn transform_precision(&self) -> TransformPrecision {
        let f64_ok = self.device.features().contains(wgpu::Features::SHADER_F64);
        match self.settings.light_transform {
            LightTransform::Auto if f64_ok => TransformPrecision::F64,
            _ => TransformPrecision::F32Pairs,
        }
    }

    /// A scene with the light set's lights in their slots (empty slots as
    /// switched-off directional lights), for the error `validate_frame` gives.
    fn equivalent_scene(&self, scene: &Scene) -> Scene {
        Scene {
            meshes: Vec::new(),
            materials: scene.materials.clone(),
            instances: Vec::new(),
            lights: self.light_set.as_scene_lights(),
            images: Vec::new(),
            ambient: scene.ambient,
            background: scene.background,
            camera: scene.camera,
        }
    }

    /// Lights per window (a multiple of [`Self::light_step`]) when the
    /// frame's lights pass what one storage binding holds; None otherwise.
    fn light_window_for(&self, n_local: u32) -> Option<u32> {
        let mut bytes = self.device.limits().max_storage_buffer_binding_size;
        if let Some(b) = self.settings.max_light_bytes {
            bytes = bytes.min(b);
        }
        let step = self.light_step() as u64;
        let max = (bytes / size_of::<GpuLight>() as u64 / step * step).min(u32::MAX as u64) as u32;
        (n_local > max).then_some(max)
    }

    /// The fewest lights whose shading and culling records both fill whole
    /// steps of the storage-offset alignment (16 for 256-byte alignment).
    fn light_step(&self) -> u32 {
        let align = self.device.limits().min_storage_buffer_offset_alignment.max(1);
        let fits = |k: u32| {
            (k * size_of::<GpuLight>() as u32).is_multiple_of(align)
                && (k * size_of::<GpuCullLight>() as u32).is_multiple_of(align)
        };
        (1..=align).find(|&k| fits(k)).unwrap_or(align)
    }

    /// Words one list binding may hold: the device's limit or `max_list_bytes`.
    fn list_words(&self) -> u64 {
        let mut bytes = self.device.limits().max_storage_buffer_binding_size;
        if let Some(b) = self.settings.max_list_bytes {
            bytes = bytes.min(b);
        }
        bytes / 4
    }

    /// The strategy this frame's lists are built for: the setting's, or auto's choice
    /// (the depth mask where clusters would not fit this size); clusters on a tiled
    /// frame with transparent layers (`layers`) and point or spot lights, whose lists
    /// must hold every light of each cluster's volume, not only those reaching the
    /// opaque surfaces. The lights are synced: `data.n_local` is this frame's.
    fn frame_culling(&self, w: u32, h: u32, layers: bool) -> Result<Culling> {
        if layers && FrameData::culls(&self.settings) && self.data.n_local > 0 {
            self.clusters_fit(w, h).map_err(|e| {
                Error::Target(format!(
                    "transparent layers are lit from cluster lists, which cannot bin this frame: {e}"
                ))
            })?;
            return Ok(Culling::Clusters);
        }
        Ok(match self.settings.culling {
            Culling::Auto => match self.auto_culling.choice() {
                Culling::Clusters if self.clusters_fit(w, h).is_err() => Culling::DepthMask,
                c => c,
            },
            c => c,
        })
    }

    /// Whether the frame draws transparent layers: some instance of a non-empty mesh has
    /// a BLEND material. Gouraud frames draw BLEND surfaces opaque (per-vertex
    /// lighting is an accuracy switch of the opaque path; it has no layers).
    fn frame_layers(&self, scene: &Scene) -> bool {
        self.settings.shading != crate::settings::Shading::Gouraud
            && scene
                .instances
                .iter()
                .any(|i| scene.materials[i.material].is_layer() && !scene.meshes[i.mesh].indices.is_empty())
    }

    fn plan_frame(&mut self, scene: &Scene, target: &RenderTarget) -> Result<Prepared> {
        let (w, h) = (target.width, target.height);
        self.ensure_size(w, h)?;
        if self.settings.culling != Culling::Auto {
            // Auto starts again from the depth mask and new statistics when it is next chosen.
            self.auto_culling = Default::default();
        }
        let layers = self.frame_layers(scene);
        let culling = self.frame_culling(w, h, layers)?;
        self.data.rebuild(scene, &self.settings, culling, w, h);
        self.data.frame.origin = target.origin;
        let data = &self.data;
        let max_binding = self.device.limits().max_storage_buffer_binding_size;
        let light_bytes = data.n_local as u64 * size_of::<GpuLight>() as u64;
        if !data.key().tiled && light_bytes > max_binding {
            return Err(Error::Unsupported(format!(
                "brute-force lighting binds every light at once: the point and spot lights need {light_bytes} bytes, \
                 but the device binds at most {max_binding} bytes per storage buffer (tiled lighting binds them in \
                 windows)"
            )));
        }
        for (what, bytes) in [
            ("directional lights", std::mem::size_of_val(data.dir_lights.as_slice())),
            ("instances", std::mem::size_of_val(data.instances.as_slice())),
            ("materials", std::mem::size_of_val(data.materials.as_slice())),
        ] {
            if bytes as u64 > max_binding {
                return Err(Error::Unsupported(format!(
                    "{what} need {bytes} bytes, but the device binds at most {max_binding} bytes per storage buffer"
                )));
            }
        }
        let base = data.key();
        let tiled = base.tiled;
        let gbuffer_key = data.gbuffer_key;
        let key = |accumulate: bool| {
            let k = LightingKey { accumulate, ..base };
            if self.settings.general_pipeline {
                LightingKey { specular: self.settings.specular.shader_model(), ..k.general() }
            } else {
                k
            }
        };
        let (first_key, later_key) = (key(false), key(true));
        let bin_key = BinningKey { has_spot: self.settings.general_pipeline || base.has_spot };
        let out_key = target.view.map(|_| OutputKey { format: target.format, keep_background: target.keep_background });
        // Only depth reads the G-buffer's layout: an HDR key without it is one pipeline for both.
        let handoff = |v: Option<&wgpu::TextureView>| {
            let format = v?.texture().format();
            Some(HandoffKey { format, compact: gbuffer_key.compact && format.is_depth_stencil_format() })
        };
        let (hdr_key, depth_key) = (handoff(target.hdr), handoff(target.depth));
        let n_local = data.n_local;
        let n_dir = data.dir_lights.len() as u32;
        if n_dir > MAX_DIRECTIONAL_LIGHTS || (!tiled && n_local > MAX_LIGHTS_PER_PASS) {
            return Err(Error::Unsupported(format!(
                "{n_dir} directional and {n_local} point/spot lights: a lighting pass shades at most \
                 {MAX_DIRECTIONAL_LIGHTS} directional lights, and a brute-force frame at most {MAX_LIGHTS_PER_PASS} \
                 point/spot lights (llvmpipe stops a shader's loops after 65,535 iterations; tiled frames batch)"
            )));
        }
        // Gouraud lights each vertex twice (both sides), 8 lights per loop iteration.
        let gouraud_iterations = 2 * (n_dir.div_ceil(8) + 7 + n_local.div_ceil(8) + 7);
        if first_key.gouraud && gouraud_iterations > 65_535 {
            return Err(Error::Unsupported(format!(
                "{n_dir} directional and {n_local} point/spot lights are too many for Gouraud shading, which lights \
                 every vertex with every light on both sides (llvmpipe stops a shader's loops after 65,535 \
                 iterations): use per-pixel shading"
            )));
        }
        self.stats.pipelines_created += self.gbuffer_pass.prepare(&self.device, gbuffer_key)?;
        self.stats.pipelines_created += self.lighting_pass.prepare(&self.device, first_key)? as u64;
        if let Some(k) = out_key {
            self.stats.pipelines_created += self.output_pass.prepare(&self.device, k)? as u64;
        }
        for k in [hdr_key, depth_key].into_iter().flatten() {
            self.stats.pipelines_created += self.handoff_pass.prepare(&self.device, k)? as u64;
        }
        if base.gouraud {
            self.stats.pipelines_created += self.gouraud_pass.prepare(&self.device, first_key)? as u64;
        }
        if tiled {
            self.stats.pipelines_created += self.binning_pass.prepare(&self.device, bin_key)?;
            self.stats.pipelines_created += self.bounds_pass.prepare(&self.device, gbuffer_key.compact)?;
        }
        if layers {
            self.stats.pipelines_created += self.layers_pass.prepare(&self.device, first_key, gbuffer_key)?;
            self.stale |= self.layers_pass.needs_bind();
        }

        let window = if tiled { self.light_window_for(n_local) } else { None };
        let mut grown = false;
        let data = &self.data;
        let budget = &self.budget;
        let mut reserve = |b: &mut crate::gpu::buffer::GrowBuffer, bytes: usize| -> Result<()> {
            grown |= b.reserve(&self.device, budget, bytes as u64)?;
            Ok(())
        };
        reserve(&mut self.materials, std::mem::size_of_val(data.materials.as_slice()))?;
        reserve(&mut self.surfaces, std::mem::size_of_val(data.surfaces.as_slice()))?;
        reserve(&mut self.instances, std::mem::size_of_val(data.instances.as_slice()))?;
        reserve(&mut self.dir_lights, std::mem::size_of_val(data.dir_lights.as_slice()))?;
        // The records themselves are written by the light transform; with windows, room for the
        // last batch's whole window past its offset.
        let local_bytes = window.map_or(light_bytes as usize, |w| (n_local + w) as usize * size_of::<GpuLight>());
        reserve(&mut self.local_lights, local_bytes)?;
        let layer_nodes = if layers {
            let heads = layers::buffer_bytes(w, h, 0);
            if heads + layers::LAYER_WORDS as u64 * 4 > max_binding {
                return Err(Error::Unsupported(format!(
                    "transparent layers at {w}×{h}: the per-pixel list heads alone take {heads} bytes, beyond the \
                     device's max_storage_buffer_binding_size {max_binding}"
                )));
            }
            // Room for what came back, else INITIAL_NODES_PER_PIXEL; at most one binding.
            let want = self.layer_nodes.max(layers::INITIAL_NODES_PER_PIXEL * w as u64 * h as u64);
            reserve(&mut self.layer_buffer, layers::buffer_bytes(w, h, want).min(max_binding) as usize)?;
            Some(layers::capacity(self.layer_buffer.size().min(max_binding), w, h))
        } else {
            None
        };
        self.stale |= grown || window != self.light_window;
        self.light_window = window;
        if gbuffer_key.emissive {
            let made = self.targets.as_mut().expect("sized").gbuffer.ensure_emissive(&self.device, &self.budget)?;
            self.stats.textures_created += made as u64;
            self.stale |= made;
        }
        self.gbuffer_key = gbuffer_key;
        self.instance_meshes.clear();
        self.instance_meshes.extend(scene.instances.iter().map(|i| i.mesh));
        self.instance_layers.clear();
        if layers {
            self.instance_layers.extend(scene.instances.iter().map(|i| scene.materials[i.material].is_layer()));
        }
        self.instance_groups.clear();
        if gbuffer_key.textured {
            let textures = self.textures.as_mut().expect("loaded");
            for inst in &scene.instances {
                let (group, made) =
                    self.gbuffer_pass.material_group(&self.device, textures, &scene.materials[inst.material]);
                self.instance_groups.push(group);
                self.stats.bind_groups_created += made;
            }
        }
        self.frame_counter += 1;
        let mut info = FrameInfo {
            frame: self.frame_counter,
            key: first_key,
            directional_lights: self.data.frame.n_dir,
            local_lights: self.data.local_on,
            lighting: if tiled { LightingMode::Tiled } else { LightingMode::BruteForce },
            grid: None,
            batches: 1,
            culling: self.data.culling,
            layers,
        };
        let tiled_prep = if tiled { Some(self.plan_tiled(w, h, n_local, window, bin_key, &mut info)?) } else { None };
        if tiled_prep.as_ref().is_some_and(|t| t.batches.len() > 1) {
            self.stats.pipelines_created += self.lighting_pass.prepare(&self.device, later_key)? as u64;
        }
        if self.stale {
            self.make_bind_groups();
        }

        // Every other upload, into one staging buffer the frame's commands copy from.
        let mut bytes = std::mem::take(&mut self.upload_bytes);
        bytes.clear();
        let mut copies = Vec::new();
        let data = &self.data;
        push_upload(&mut bytes, &mut copies, &self.frame_buf, bytemuck::bytes_of(&data.frame));
        push_upload(&mut bytes, &mut copies, &self.materials.buffer, bytemuck::cast_slice(&data.materials));
        push_upload(&mut bytes, &mut copies, &self.surfaces.buffer, bytemuck::cast_slice(&data.surfaces));
        push_upload(&mut bytes, &mut copies, &self.instances.buffer, bytemuck::cast_slice(&data.instances));
        push_upload(&mut bytes, &mut copies, &self.dir_lights.buffer, bytemuck::cast_slice(&data.dir_lights));
        // The light transform's constants, and in its f64 form the camera ahead of the precise records.
        let t = &self.transform;
        let (rot, eye_hi, eye_lo) = record::camera_f32(&t.view);
        let params = GpuTransformParams {
            rot_x: rot[0],
            rot_y: rot[1],
            rot_z: rot[2],
            eye_hi,
            count: t.places,
            eye_lo,
            write_cull: tiled as u32,
            updates: t.updates,
            ..Default::default()
        };
        push_upload(&mut bytes, &mut copies, &self.transform_params, bytemuck::bytes_of(&params));
        if t.precision == TransformPrecision::F64 {
            push_upload(&mut bytes, &mut copies, &self.precise.buffer, &record::camera_f64(&t.view));
        }
        if let (Some(g), Some(params)) = (self.gpu_lights.as_ref(), t.gpu) {
            let params = GpuLightParams { eye_hi, eye_lo, ..params };
            push_upload(&mut bytes, &mut copies, &g.params, bytemuck::bytes_of(&params));
        }
        let mut tiled_prep = tiled_prep;
        if let Some(t) = tiled_prep.as_mut() {
            let grid = t.grid;
            let layout = self.tiles.layout;
            for b in &mut t.batches {
                let params = GpuBinParams {
                    proj_scale: data.frame.proj_scale(),
                    proj_offset: data.frame.proj_offset(),
                    near: data.bin_near(),
                    ortho: data.frame.ortho,
                    size: [grid.width, grid.height],
                    tile_size: grid.tile_size,
                    coarse_size: grid.coarse_size,
                    tiles: [grid.tiles_x, grid.tiles_y],
                    coarse: [grid.coarse_x, grid.coarse_y],
                    light_begin: b.begin,
                    light_count: b.count,
                    n_chunks: self.tiles.n_chunks,
                    coarse_capacity: self.tiles.coarse_capacity,
                    fine_capacity: self.tiles.fine_capacity,
                    light_base: b.light_base,
                    bounds_base: layout.bounds_base,
                    mask_base: layout.mask_base,
                    cull_base: layout.cull_base,
                    culling: data.culling.code(),
                    slices: grid.slices,
                    slice_table: if t.auto { data.auto_slices.to_gpu() } else { data.slices.to_gpu() },
                    auto_slices: if t.auto { data.auto_slices.slices() } else { 0 },
                    ..Default::default()
                };
                b.params_offset = bytes.len() as u64;
                bytes.extend_from_slice(bytemuck::bytes_of(&params));
            }
        }
        self.timing.uploaded += bytes.len() as u64;
        self.upload_staging.trim(bytes.len() as u64);
        if !bytes.is_empty() {
            let buffer = self.upload_staging.acquire(&self.device, &self.budget, bytes.len() as u64)?;
            let mut view = buffer
                .slice(..bytes.len() as u64)
                .get_mapped_range_mut()
                .map_err(|e| Error::Gpu { context: "Renderer::prepare (staging)", message: e.to_string() })?;
            view.slice(..).copy_from_slice(&bytes);
            drop(view);
            self.upload_staging.unmap();
        }
        self.upload_bytes = bytes;
        Ok(Prepared {
            info,
            shape: target.shape(),
            first_key,
            later_key,
            out_key,
            hdr_key,
            depth_key,
            copies,
            tiled: tiled_prep,
            layers: layer_nodes,
        })
    }

    /// Plans the batches of a tiled frame and grows the tile buffers for them.
    fn plan_tiled(
        &mut self,
        w: u32,
        h: u32,
        n_local: u32,
        window: Option<u32>,
        bin_key: BinningKey,
        info: &mut FrameInfo,
    ) -> Result<TiledPrep> {
        let grid = TileGrid::for_lights(w, h, self.settings.tile_size, n_local).with_slices(self.data.slices.slices());
        info.grid = Some(grid);
        let limits = BatchLimits { window, light_step: self.light_step(), list_words: self.list_words() };
        let max_coarse = plan::max_coarse_entries(&grid, &limits);
        let batches = plan::plan_batches(&grid, n_local, self.plan.batches, &limits).filter(|_| max_coarse >= 1024);
        let Some(batches) = batches else {
            return Err(Error::Settings(format!(
                "`max_list_bytes`: a list buffer must hold the {} tile offsets of a {w}×{h} frame, 1024 entries and \
                 the overflow data of a batch of lights ({} words a light and {} for the tiles)",
                grid.n_cells() + 1,
                crate::gpu::tiles::CULL_WORDS,
                grid.n_cells() as u64 * crate::gpu::tiles::BOUNDS_WORDS
            )));
        };
        let max_fine = plan::max_fine_entries(&grid, batches.per_batch, &limits);
        let needs = TileNeeds {
            grid,
            lights: n_local + window.unwrap_or(0),
            per_batch: batches.per_batch,
            coarse_capacity: self.plan.coarse_capacity.min(max_coarse as u32),
            fine_capacity: self.plan.fine_capacity.min(max_fine as u32),
            coarse_limit: max_coarse as u32,
            fine_limit: max_fine as u32,
            shrink_lists: self.plan_shrunk,
        };
        self.stale |= self.tiles.ensure(&self.device, &self.budget, &needs)?;
        self.plan_shrunk = false;
        info.batches = batches.batches;
        let per_batch = batches.per_batch;
        let list = (0..batches.batches)
            .map(|b| {
                let begin = b * per_batch;
                BatchPrep {
                    begin,
                    count: per_batch.min(n_local - begin.min(n_local)),
                    light_base: if window.is_some() { begin } else { 0 },
                    params_offset: 0,
                }
            })
            .collect();
        let caps = FrameCapacities {
            batches: batches.batches,
            coarse_capacity: self.tiles.coarse_capacity,
            fine_capacity: self.tiles.fine_capacity,
            max_coarse,
            max_fine,
        };
        let auto = self.settings.culling == crate::binning::Culling::Auto;
        Ok(TiledPrep { grid, bin_key, batches: list, caps, auto })
    }
}
