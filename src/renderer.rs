//! The engine module: renders a [`Scene`] into a texture view the host owns,
//! with the host's device and queue, frame after frame.
//!
//! ```text
//! let mut r = Renderer::new(&device, &queue, RenderSettings::default())?;
//! r.load_scene(&scene)?;                      // meshes → GPU, once
//! loop {
//!     scene.camera.eye = …; scene.lights[2].on = false;   // any per-frame change
//!     r.render(&scene, &RenderTarget { view: &view, format, width, height })?;
//! }
//! ```
//!
//! A frame: G-buffer; then, for a tiled frame with point or spot lights, tile
//! bounds and, per batch of lights, binning and tiled lighting; otherwise one
//! brute-force lighting pass; then the output pass. After a tiled frame the
//! renderer reads back the list totals (a few bytes): a frame whose lists
//! outgrew their buffers is redone with larger ones, so nothing is ever
//! dropped, and lists that would pass the storage-binding limit make the
//! lights go in batches that accumulate into the same HDR image.
//!
//! Pipelines are compiled on first use of a key and cached; buffers grow only
//! when a frame needs more room; G-buffer and HDR textures are remade only
//! when the target size changes. Every wgpu call a frame makes runs inside
//! error scopes, so a validation failure comes back as [`Error::Gpu`] rather
//! than a panic in the host.

use crate::binning::{LightingMode, TileGrid, TileLists};
use crate::error::{Error, Result};
use crate::frame::{FrameData, LightOutput, ViewLights};
use crate::geometry::Geometry;
use crate::gpu::buffer::GrowBuffer;
use crate::gpu::readback::{map_read, read_buffer, read_texture};
use crate::gpu::tiles::{TileBuffers, TileNeeds, TOTALS_PER_BATCH};
pub use crate::gpu::timer::PassTimes;
use crate::gpu::timer::{PassKind, Timer};
use crate::gpu::types::*;
use crate::gpu::upload::UploadRing;
use crate::passes::binning::BinningPass;
use crate::passes::gbuffer::{GBufferPass, GBufferTargets};
use crate::passes::gouraud::{GouraudPass, GouraudResources};
use crate::passes::lighting::{
    LightingPass, LightingResources, HDR_FORMAT, MAX_DIRECTIONAL_LIGHTS, MAX_LIGHTS_PER_PASS,
};
use crate::passes::output::OutputPass;
use crate::passes::tile_bounds::{TileBoundsPass, TileBoundsResources};
use crate::scene::Scene;
use crate::settings::{GBufferPrecision, RenderSettings};
use crate::shader::{BinningKey, GBufferKey, LightingKey, OutputKey};
use crate::texture::Textures;
use std::mem::size_of;
use std::time::{Duration, Instant};

/// The host's view and what it is.
pub struct RenderTarget<'a> {
    pub view: &'a wgpu::TextureView,
    /// The view's format: an sRGB, linear unorm or float colour format.
    pub format: wgpu::TextureFormat,
    pub width: u32,
    pub height: u32,
}

impl<'a> RenderTarget<'a> {
    /// A target covering mip 0 of the view's texture, in the texture's format.
    pub fn from_view(view: &'a wgpu::TextureView) -> Self {
        let t = view.texture();
        RenderTarget { view, format: t.format(), width: t.width(), height: t.height() }
    }
}

/// Textures that depend on the target size.
struct SizedTargets {
    width: u32,
    height: u32,
    gbuffer: GBufferTargets,
    /// Two HDR images: batches of lights alternate, each adding to the other's result.
    hdr: [wgpu::Texture; 2],
    hdr_views: [wgpu::TextureView; 2],
}

/// Counters a host or test can watch (e.g. that frames create no pipelines).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RendererStats {
    pub frames: u64,
    pub pipelines_created: u64,
    pub bind_groups_created: u64,
    pub target_resizes: u64,
    /// Tiled frames that were redone because a list buffer was too small.
    pub list_overflows: u64,
    /// GPU memory held by the tiled path: lists, masks, bounds, culling records, scan scratch.
    pub list_bytes: u64,
}

/// What one call of [`Renderer::render`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameInfo {
    /// The lighting variant the frame used (of its first batch).
    pub key: LightingKey,
    pub directional_lights: u32,
    pub local_lights: u32,
    /// Tiled or brute force, as run: a frame without point or spot lights runs
    /// no binning and reports `BruteForce` (there is nothing to bin).
    pub lighting: LightingMode,
    /// The tile grid of a tiled frame.
    pub grid: Option<TileGrid>,
    /// Batches of lights (1 unless the lists would pass the binding limit).
    pub batches: u32,
    /// Entries of the fine and coarse lists, summed over batches.
    pub list_entries: u64,
    pub coarse_entries: u64,
    /// How many times this frame was redone because a list overflowed.
    pub redone: u32,
}

/// Sizes the tiled path keeps between frames: they only grow.
#[derive(Clone, Copy, Debug, Default)]
struct TilePlan {
    batches: u32,
    coarse_capacity: u32,
    fine_capacity: u32,
}

pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pub settings: RenderSettings,
    /// Keep the last frame's lights on the CPU in f64 view space, with their
    /// influence radii and culling records, for [`Self::last_view_lights`],
    /// [`Self::last_radii`] and [`Self::last_binning_inputs`] (the reference,
    /// the dump, the binning mirror). On by default. Off, a frame keeps
    /// nothing per light but what it uploads; on, it writes 256 bytes more a
    /// light (a 192-byte `ViewLight`, 16 bytes of radii, the 48-byte record),
    /// 256 MB a frame at a million lights (its cost: BENCHMARKS.md).
    pub keep_lights: bool,
    /// Threads the light pass may split a frame's lights over (a thread per
    /// 16,384 lights at most): the machine's cores (at most 8) by default.
    pub light_threads: usize,
    gbuffer_pass: GBufferPass,
    gouraud_pass: GouraudPass,
    bounds_pass: TileBoundsPass,
    binning_pass: BinningPass,
    lighting_pass: LightingPass,
    output_pass: OutputPass,
    frame_buf: wgpu::Buffer,
    materials: GrowBuffer,
    surfaces: GrowBuffer,
    instances: GrowBuffer,
    dir_lights: GrowBuffer,
    local_lights: GrowBuffer,
    /// Staging for the point and spot lights' shading and culling records (see `gpu::upload`).
    light_staging: UploadRing,
    cull_staging: UploadRing,
    tiles: TileBuffers,
    plan: TilePlan,
    geometry: Option<Geometry>,
    textures: Option<Textures>,
    targets: Option<SizedTargets>,
    /// Bind groups need remaking (a buffer was replaced or the size changed).
    stale: bool,
    timer: Option<Timer>,
    instance_meshes: Vec<usize>,
    /// Each instance's material bind group in the G-buffer pass (textured frames).
    instance_groups: Vec<usize>,
    /// What the last frame's G-buffer pass was specialized for.
    gbuffer_key: GBufferKey,
    /// This frame's upload, refilled every frame (allocations kept).
    data: FrameData,
    /// The HDR image the last frame ended in, and whether its lists can be read back.
    last_hdr: usize,
    last_info: Option<FrameInfo>,
    stats: RendererStats,
    /// Lights per window of the light buffers when they pass the binding
    /// limit (each batch binds its window by a dynamic offset); None: bound whole.
    light_window: Option<u32>,
    /// CPU timing of the frame in progress and of the last one.
    frame_start: Instant,
    frame_start_cpu: Option<Duration>,
    waited: Duration,
    /// This frame's waits for the light pass's helper threads, and their CPU time.
    helper_wait: Duration,
    helper_cpu: Duration,
    lights_time: Duration,
    last_timing: FrameTiming,
}

/// Where the time of the last [`Renderer::render`] went, up to the submit of
/// its last command buffer.
///
/// The light pass splits a frame's lights over the machine's cores: `cpu`
/// counts the calling thread's own CPU time plus the time it waited for its
/// helper threads after finishing its share (their work is on the frame's
/// path: the CPU time from start to submit with the helpers' share counted
/// as its wall time); `helpers` is the helpers' own CPU time, so
/// `cpu − (wait for helpers) + helpers` is all the CPU work of the frame.
/// `lights` is the wall time of the light pass (validation of the lights and
/// their records written into staging memory), part of `cpu`.
///
/// `cpu` is the CPU time the calling thread consumed from the call's start
/// (validation included) to that submit: the thread's own clock on Unix
/// (`CLOCK_THREAD_CPUTIME_ID`), so time the thread sleeps — in the blocking
/// readback, or inside a `queue.submit` the driver holds back until earlier
/// work is done — is not in it; elsewhere, the wall time less `wait`.
/// `wait` is the blocking readback of the list totals: a tiled frame reads
/// them back (a few bytes) before it submits the output pass, to redo a frame
/// whose lists overflowed rather than show it. `to_submit` is the wall time
/// from the call's start to the last submit, all of it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTiming {
    pub cpu: Duration,
    pub wait: Duration,
    pub to_submit: Duration,
    pub helpers: Duration,
    pub lights: Duration,
}

/// The calling thread's CPU clock, where the platform has one.
pub(crate) fn thread_cpu_time() -> Option<Duration> {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: clock_gettime writes one timespec through a valid pointer.
        let ok = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } == 0;
        ok.then(|| Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32))
    }
    #[cfg(not(unix))]
    {
        None
    }
}

/// Copies this frame's staged light records of `record` bytes each from
/// `staging` into `dst`, closing the gaps between the light pass's runs.
fn record_light_copies(
    encoder: &mut wgpu::CommandEncoder,
    data: &FrameData,
    staging: Option<&wgpu::Buffer>,
    dst: &wgpu::Buffer,
    record: u64,
) {
    let Some(src) = staging else { return };
    for (first, dest, count) in data.light_copies() {
        encoder.copy_buffer_to_buffer(src, first as u64 * record, dst, dest as u64 * record, count as u64 * record);
    }
}

const LIGHT_RECORD: u64 = size_of::<GpuLight>() as u64;
const CULL_RECORD: u64 = size_of::<GpuCullLight>() as u64;

/// First capacities: a frame that needs more overflows once and is redone.
const INITIAL_COARSE_ENTRIES: u32 = 4096;
const INITIAL_FINE_ENTRIES: u32 = 16384;
/// Redos allowed before a frame gives up (each at least doubles a capacity or the batches).
const MAX_ATTEMPTS: u32 = 8;

impl Renderer {
    /// Builds the passes on the host's device. Fails if the device lacks
    /// [`required_features`](crate::gpu::context::required_features) or
    /// [`required_limits`](crate::gpu::context::required_limits).
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, settings: RenderSettings) -> Result<Self> {
        crate::gpu::context::check_device(device)?;
        settings.validate()?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let gbuffer_pass = GBufferPass::new(device)?;
        let gouraud_pass = GouraudPass::new(device);
        let bounds_pass = TileBoundsPass::new(device)?;
        let binning_pass = BinningPass::new(device)?;
        let lighting_pass = LightingPass::new(device);
        let output_pass = OutputPass::new(device);
        let storage = wgpu::BufferUsages::STORAGE;
        let frame_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniforms"),
            size: std::mem::size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let r = Renderer {
            materials: GrowBuffer::new(device, "materials", storage, 256),
            surfaces: GrowBuffer::new(device, "material surfaces", storage, 256),
            instances: GrowBuffer::new(device, "instances", storage, 256),
            dir_lights: GrowBuffer::new(device, "directional lights", storage, 256),
            local_lights: GrowBuffer::new(device, "point and spot lights", storage, 256),
            light_staging: UploadRing::new("point and spot lights' shading records"),
            cull_staging: UploadRing::new("point and spot lights' culling records"),
            tiles: TileBuffers::new(device),
            plan: TilePlan { batches: 1, coarse_capacity: INITIAL_COARSE_ENTRIES, fine_capacity: INITIAL_FINE_ENTRIES },
            timer: Timer::new(device, queue),
            device: device.clone(),
            queue: queue.clone(),
            settings,
            keep_lights: true,
            light_threads: crate::frame::light_threads(),
            gbuffer_pass,
            gouraud_pass,
            bounds_pass,
            binning_pass,
            lighting_pass,
            output_pass,
            frame_buf,
            geometry: None,
            textures: None,
            targets: None,
            stale: true,
            instance_meshes: Vec::new(),
            instance_groups: Vec::new(),
            gbuffer_key: GBufferKey::default(),
            data: FrameData::default(),
            last_hdr: 0,
            last_info: None,
            light_window: None,
            frame_start: Instant::now(),
            frame_start_cpu: None,
            waited: Duration::ZERO,
            helper_wait: Duration::ZERO,
            helper_cpu: Duration::ZERO,
            lights_time: Duration::ZERO,
            last_timing: FrameTiming::default(),
            // The G-buffer, tile bounds (2) and scan (5) pipelines are made up front.
            stats: RendererStats { pipelines_created: 8, ..Default::default() },
        };
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu { context: "Renderer::new", message: e.to_string() });
        }
        Ok(r)
    }

    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    pub fn stats(&self) -> RendererStats {
        self.stats
    }

    /// Whether [`Arithmetic::F16`](crate::settings::Arithmetic::F16) can run (the device has SHADER_F16).
    pub fn supports_f16(&self) -> bool {
        self.device.features().contains(wgpu::Features::SHADER_F16)
    }

    /// Whether GPU pass times are measured (the device has TIMESTAMP_QUERY).
    pub fn has_timestamps(&self) -> bool {
        self.timer.is_some()
    }

    /// Validates the scene and uploads its meshes and images (with their mip
    /// chains). Call again when meshes or images change; materials (their
    /// textures included), instances, lights and camera are read anew every
    /// frame. An image larger than the device's `max_texture_dimension_2d` is
    /// an [`Error::Texture`] naming it, and nothing is loaded.
    pub fn load_scene(&mut self, scene: &Scene) -> Result<()> {
        scene.validate()?;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let textures = Textures::upload(&self.device, &self.queue, &scene.images);
        let textures = match textures {
            Ok(t) => t,
            Err(e) => {
                let _ = pollster::block_on(scope.pop());
                return Err(e);
            }
        };
        self.geometry = Some(Geometry::upload(&self.device, &scene.meshes));
        self.textures = Some(textures);
        self.gbuffer_pass.clear_material_groups();
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu { context: "load_scene", message: e.to_string() });
        }
        Ok(())
    }

    fn check_target(&self, target: &RenderTarget) -> Result<()> {
        let limits = self.device.limits();
        crate::gpu::target::check_target_size(&limits, target.width, target.height, &[self.settings.tile_size])?;
        let tex = target.view.texture();
        if (tex.width(), tex.height()) != (target.width, target.height) {
            return Err(Error::Target(format!(
                "size {}×{} given, but the view's texture is {}×{}",
                target.width,
                target.height,
                tex.width(),
                tex.height()
            )));
        }
        if tex.format().remove_srgb_suffix() != target.format.remove_srgb_suffix() {
            return Err(Error::Target(format!(
                "format {:?} given, but the view's texture is {:?}",
                target.format,
                tex.format()
            )));
        }
        let float_color = matches!(target.format.sample_type(None, None), Some(wgpu::TextureSampleType::Float { .. }));
        if target.format.is_depth_stencil_format() || !float_color {
            return Err(Error::Target(format!(
                "format {:?} is not a colour format tilelight can write",
                target.format
            )));
        }
        Ok(())
    }

    /// Makes the sized targets for this size and G-buffer layout unless they exist.
    fn ensure_size(&mut self, width: u32, height: u32) {
        let compact = self.settings.gbuffer == GBufferPrecision::Compact;
        if self.targets.as_ref().is_some_and(|t| t.width == width && t.height == height && t.gbuffer.compact == compact)
        {
            return;
        }
        let hdr = |label| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: HDR_FORMAT,
                usage: wgpu::TextureUsages::STORAGE_BINDING
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        };
        let hdr = [hdr("hdr 0"), hdr("hdr 1")];
        self.targets = Some(SizedTargets {
            width,
            height,
            gbuffer: GBufferTargets::new(&self.device, width, height, compact),
            hdr_views: [hdr[0].create_view(&Default::default()), hdr[1].create_view(&Default::default())],
            hdr,
        });
        self.stale = true;
        self.stats.target_resizes += 1;
    }

    fn make_bind_groups(&mut self) {
        let t = self.targets.as_ref().expect("targets exist");
        let hdr = [&t.hdr_views[0], &t.hdr_views[1]];
        let mut n =
            self.gbuffer_pass.bind(&self.device, &self.frame_buf, &self.instances.buffer, &self.surfaces.buffer);
        n += self.gouraud_pass.bind(
            &self.device,
            &GouraudResources {
                frame: &self.frame_buf,
                instances: &self.instances.buffer,
                materials: &self.materials.buffer,
                dir_lights: &self.dir_lights.buffer,
                local_lights: &self.local_lights.buffer,
            },
        );
        n += self.lighting_pass.bind(
            &self.device,
            &LightingResources {
                frame: &self.frame_buf,
                materials: &self.materials.buffer,
                dir_lights: &self.dir_lights.buffer,
                local_lights: &self.local_lights.buffer,
                local_window: self.light_window.map(|n| n as u64 * std::mem::size_of::<GpuLight>() as u64),
                batch: &self.tiles.params,
                tile_lists: &self.tiles.fine_lists.buffer,
                position: &t.gbuffer.position_view,
                normal: &t.gbuffer.normal_view,
                emissive: &t.gbuffer.emissive_view,
                hdr,
            },
        );
        n += self.output_pass.bind(&self.device, &self.frame_buf, hdr);
        n += self.bounds_pass.bind(
            &self.device,
            &TileBoundsResources {
                params: &self.tiles.params,
                position: &t.gbuffer.position_view,
                normal: &t.gbuffer.normal_view,
                fine_bounds: &self.tiles.fine_bounds.buffer,
                coarse_bounds: &self.tiles.coarse_bounds.buffer,
            },
        );
        self.tiles.cull_window = self.light_window.map(|n| n as u64 * std::mem::size_of::<GpuCullLight>() as u64);
        n += self.binning_pass.bind(&self.device, &self.queue, &self.tiles);
        self.stats.bind_groups_created += n;
        self.stats.list_bytes = self.tiles.bytes() + self.binning_pass.scratch_bytes();
        self.stale = false;
    }

    /// Renders one frame of `scene` into the host's view. The scene is
    /// validated first; nothing is submitted if it fails.
    pub fn render(&mut self, scene: &Scene, target: &RenderTarget) -> Result<FrameInfo> {
        self.frame_start = Instant::now();
        self.frame_start_cpu = thread_cpu_time();
        self.waited = Duration::ZERO;
        self.helper_wait = Duration::ZERO;
        self.helper_cpu = Duration::ZERO;
        self.lights_time = Duration::ZERO;
        // A failed frame leaves nothing to read back as if it were the last one.
        self.last_info = None;
        self.settings.validate()?;
        if self.settings.arithmetic == crate::settings::Arithmetic::F16 && !self.supports_f16() {
            return Err(Error::Unsupported(
                "`arithmetic`: F16 needs the device feature SHADER_F16, which this device was not created with".into(),
            ));
        }
        // Mesh contents were validated by load_scene; the sizes are checked below.
        // Scene::validate_frame's checks in its order, the lights' in the light pass.
        scene.validate_globals()?;
        let lights_start = Instant::now();
        self.build_lights(scene)?;
        self.lights_time = lights_start.elapsed();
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
        let info = self.encode_frame(scene, target);
        let oom = pollster::block_on(oom.pop());
        let validation = pollster::block_on(validation.pop());
        let info = info?;
        if let Some(e) = validation.or(oom) {
            return Err(Error::Gpu { context: "Renderer::render", message: e.to_string() });
        }
        self.stats.frames += 1;
        self.last_info = Some(info);
        Ok(info)
    }

    /// The light pass (`FrameData::rebuild_lights`) into this frame's staging
    /// memory, and the rest of [`Scene::validate_frame`] but the instances'
    /// own checks: the error a scene gets is the one `validate_frame` gives.
    fn build_lights(&mut self, scene: &Scene) -> Result<()> {
        let culls = FrameData::culls(&self.settings);
        let (light_bytes, cull_bytes) = LightOutput::sizes(scene.lights.len(), culls);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let mut scan = {
            let mut acquire = |ring: &mut UploadRing, bytes: u64| -> Result<Option<wgpu::BufferViewMut>> {
                if bytes == 0 {
                    return Ok(None);
                }
                let (buffer, waited) = ring.acquire(&self.device, bytes)?;
                self.waited += waited;
                let view = buffer
                    .slice(..bytes)
                    .get_mapped_range_mut()
                    .map_err(|e| Error::Gpu { context: "Renderer::render (staging)", message: e.to_string() })?;
                Ok(Some(view))
            };
            let staged = acquire(&mut self.light_staging, light_bytes)
                .and_then(|l| Ok((l, acquire(&mut self.cull_staging, cull_bytes)?)));
            let (mut light_view, mut cull_view) = match staged {
                Ok(views) => views,
                Err(e) => {
                    // A bad scene is reported as such before any limit of the device.
                    scene.validate_frame()?;
                    return Err(e);
                }
            };
            let mut none: [u8; 0] = [];
            let shading = match light_view.as_mut() {
                Some(v) => v.slice(..),
                None => wgpu::WriteOnly::from_mut(&mut none[..]),
            };
            let out = LightOutput { shading, cull: cull_view.as_mut().map(|v| v.slice(..)) };
            self.data.rebuild_lights(scene, &self.settings, self.keep_lights, self.light_threads, out)
        };
        self.light_staging.unmap();
        self.cull_staging.unmap();
        let oom = pollster::block_on(oom.pop());
        if let Some(e) = pollster::block_on(validation.pop()).or(oom) {
            return Err(Error::Gpu { context: "Renderer::render (staging)", message: e.to_string() });
        }
        self.helper_wait += scan.helper_wait;
        self.helper_cpu += scan.helper_cpu;
        Ok(FrameData::finish_validation(scene, &mut scan)?)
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

    /// CPU time of the last frame up to its last submit, and the waits (see [`FrameTiming`]).
    pub fn last_timing(&self) -> FrameTiming {
        self.last_timing
    }

    /// Marks the frame's last submit (see [`FrameTiming`]).
    /// The staging buffers go back to be mapped for a later frame.
    fn mark_submitted(&mut self) {
        self.light_staging.recall();
        self.cull_staging.recall();
        let to_submit = self.frame_start.elapsed();
        let cpu = match (self.frame_start_cpu, thread_cpu_time()) {
            (Some(a), Some(b)) => b.saturating_sub(a) + self.helper_wait,
            _ => to_submit.saturating_sub(self.waited),
        };
        self.last_timing =
            FrameTiming { cpu, wait: self.waited, to_submit, helpers: self.helper_cpu, lights: self.lights_time };
    }

    /// The largest list (in entries, after its header) a storage binding can hold.
    fn max_list_entries(&self, header: usize) -> u64 {
        let mut bytes = self.device.limits().max_storage_buffer_binding_size;
        if let Some(b) = self.settings.max_list_bytes {
            bytes = bytes.min(b);
        }
        (bytes / 4).saturating_sub(header as u64 + 1).min(u32::MAX as u64)
    }

    fn encode_frame(&mut self, scene: &Scene, target: &RenderTarget) -> Result<FrameInfo> {
        let (w, h) = (target.width, target.height);
        self.ensure_size(w, h);
        self.data.rebuild(scene, &self.settings, w, h);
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
        let out_key = OutputKey { format: target.format };
        self.stats.pipelines_created += self.gbuffer_pass.prepare(&self.device, gbuffer_key)?;
        self.stats.pipelines_created += self.lighting_pass.prepare(&self.device, first_key)? as u64;
        self.stats.pipelines_created += self.output_pass.prepare(&self.device, out_key)? as u64;
        if base.gouraud {
            self.stats.pipelines_created += self.gouraud_pass.prepare(&self.device, first_key)? as u64;
        }
        if tiled {
            self.stats.pipelines_created += self.binning_pass.prepare(&self.device, bin_key)?;
            self.stats.pipelines_created += self.bounds_pass.prepare(&self.device, gbuffer_key.compact)?;
        }

        self.queue.write_buffer(&self.frame_buf, 0, bytemuck::bytes_of(&data.frame));
        let mut grown = false;
        grown |= self.materials.write(&self.device, &self.queue, bytemuck::cast_slice(&data.materials));
        grown |= self.surfaces.write(&self.device, &self.queue, bytemuck::cast_slice(&data.surfaces));
        grown |= self.instances.write(&self.device, &self.queue, bytemuck::cast_slice(&data.instances));
        grown |= self.dir_lights.write(&self.device, &self.queue, bytemuck::cast_slice(&data.dir_lights));
        let n_local = self.data.n_local;
        let window = if tiled { self.light_window_for(n_local) } else { None };
        if let Some(w) = window {
            // Room for the last batch's whole window past its offset.
            grown |= self.local_lights.reserve(&self.device, (n_local + w) as u64 * size_of::<GpuLight>() as u64);
        }
        // The records themselves are copied from staging in the frame's first command buffer.
        grown |= self.local_lights.reserve(&self.device, light_bytes);
        self.stale |= grown || window != self.light_window;
        self.light_window = window;
        if gbuffer_key.emissive {
            self.stale |= self.targets.as_mut().expect("sized").gbuffer.ensure_emissive(&self.device);
        }
        self.gbuffer_key = gbuffer_key;
        self.instance_meshes.clear();
        self.instance_meshes.extend(scene.instances.iter().map(|i| i.mesh));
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
        let n_dir = self.data.dir_lights.len() as u32;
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
        let mut info = FrameInfo {
            key: first_key,
            directional_lights: self.data.frame.n_dir,
            local_lights: n_local,
            lighting: if tiled { LightingMode::Tiled } else { LightingMode::BruteForce },
            grid: None,
            batches: 1,
            list_entries: 0,
            coarse_entries: 0,
            redone: 0,
        };
        if !tiled {
            if self.stale {
                self.make_bind_groups();
            }
            self.submit_brute(first_key, out_key, target);
            self.mark_submitted();
            return Ok(info);
        }

        let grid = TileGrid::for_lights(w, h, self.settings.tile_size, n_local);
        info.grid = Some(grid);
        let max_coarse = self.max_list_entries(grid.n_coarse());
        let max_fine = self.max_list_entries(grid.n_tiles());
        if max_coarse < 1024 || max_fine < 1024 {
            return Err(Error::Settings(format!(
                "`max_list_bytes`: a list buffer must hold the {} tile offsets of a {w}×{h} frame and 1024 entries",
                grid.n_tiles() + 1
            )));
        }
        for attempt in 0..MAX_ATTEMPTS {
            // No batch may hold more lights than one lighting pass can loop over, nor
            // (past the storage-binding limit) more than one window of the light buffers.
            let min_batches = n_local.div_ceil(MAX_LIGHTS_PER_PASS).max(window.map_or(1, |w| n_local.div_ceil(w)));
            let wanted = self.plan.batches.max(min_batches);
            let mut per_batch = n_local.div_ceil(wanted.clamp(1, n_local.max(1)));
            if let Some(w) = window {
                // Window offsets must stay aligned: whole steps of lights per batch.
                per_batch = per_batch.next_multiple_of(self.light_step()).min(w);
            }
            // No empty last batch: the batch count follows from the batch size.
            let batches = n_local.div_ceil(per_batch.max(1)).max(1);
            if batches > 1 {
                self.stats.pipelines_created += self.lighting_pass.prepare(&self.device, later_key)? as u64;
            }
            let needs = TileNeeds {
                grid,
                lights: n_local + window.unwrap_or(0),
                n_chunks: per_batch.div_ceil(32),
                coarse_capacity: self.plan.coarse_capacity,
                fine_capacity: self.plan.fine_capacity,
                coarse_limit: max_coarse as u32,
                fine_limit: max_fine as u32,
                batches,
            };
            self.stale |= self.tiles.ensure(&self.device, &needs);
            if self.stale {
                self.make_bind_groups();
            }
            self.submit_tiled(&grid, batches, per_batch, first_key, later_key, bin_key);
            // Read back what each batch's lists needed (saturated at u32::MAX: "more than that").
            let blocked = Instant::now();
            let bytes = map_read(&self.device, &self.tiles.totals)?;
            self.waited += blocked.elapsed();
            let totals: &[u32] = bytemuck::cast_slice(&bytes);
            let (mut coarse_need, mut fine_need) = (0u64, 0u64);
            info.list_entries = 0;
            info.coarse_entries = 0;
            for b in 0..batches as usize {
                let (c, f) = (totals[2 * b] as u64, totals[2 * b + 1] as u64);
                coarse_need = coarse_need.max(c);
                fine_need = fine_need.max(f);
                info.coarse_entries += c;
                info.list_entries += f;
            }
            info.batches = batches;
            info.redone = attempt;
            let coarse_ok = coarse_need <= self.tiles.coarse_capacity as u64;
            let fine_ok = fine_need <= self.tiles.fine_capacity as u64;
            if coarse_ok && fine_ok {
                // Only a frame whose lists were whole reaches the host's view.
                self.submit_output(out_key, target);
                self.mark_submitted();
                return Ok(info);
            }
            self.stats.list_overflows += 1;
            // A fine total is only trustworthy once its coarse lists were whole.
            if coarse_need > max_coarse || (coarse_ok && fine_need > max_fine) {
                let ratio = (coarse_need as f64 / max_coarse as f64).max(fine_need as f64 / max_fine as f64);
                // Lists grow about linearly with the lights per batch; 10 % spare for uneven batches.
                self.plan.batches = ((batches as f64 * ratio * 1.1).ceil() as u32).max(batches + 1);
            }
            let grow = |need: u64, max: u64, cap: u32| (need + need / 4 + 1024).max(cap as u64).min(max) as u32;
            self.plan.coarse_capacity = grow(coarse_need, max_coarse, self.plan.coarse_capacity);
            if coarse_ok {
                self.plan.fine_capacity = grow(fine_need, max_fine, self.plan.fine_capacity);
            }
        }
        Err(Error::Unsupported(format!("the light lists still overflowed after {MAX_ATTEMPTS} attempts")))
    }

    /// The output pass (and the frame's timestamps) into the host's view, from the image the frame ended in.
    fn submit_output(&mut self, out_key: OutputKey, target: &RenderTarget) {
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("tilelight output") });
        let mut timer = self.timer.as_mut();
        self.output_pass.record(
            &mut encoder,
            out_key,
            self.last_hdr,
            target.view,
            timer.as_deref_mut().and_then(|t| t.render_writes(PassKind::Output)),
        );
        if let Some(t) = timer {
            t.resolve(&mut encoder);
        }
        self.queue.submit([encoder.finish()]);
    }

    fn submit_brute(&mut self, key: LightingKey, out_key: OutputKey, target: &RenderTarget) {
        let t = self.targets.as_ref().expect("sized");
        let geometry = self.geometry.as_ref().expect("loaded");
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("tilelight frame") });
        let lights = &self.local_lights.buffer;
        record_light_copies(&mut encoder, &self.data, self.light_staging.current(), lights, LIGHT_RECORD);
        let mut timer = self.timer.as_mut();
        if let Some(t) = timer.as_deref_mut() {
            t.begin_frame();
        }
        // A Gouraud frame lights per vertex in place of the G-buffer pass (timed as it).
        let writes = timer.as_deref_mut().and_then(|t| t.render_writes(PassKind::GBuffer));
        if key.gouraud {
            self.gouraud_pass.record(&mut encoder, key, &t.gbuffer, geometry, &self.instance_meshes, writes);
        } else {
            self.gbuffer_pass.record(
                &mut encoder,
                self.gbuffer_key,
                &t.gbuffer,
                geometry,
                &self.instance_meshes,
                &self.instance_groups,
                writes,
            );
        }
        self.lighting_pass.record(
            &mut encoder,
            key,
            0,
            0,
            t.width,
            t.height,
            timer.as_deref_mut().and_then(|t| t.compute_writes(PassKind::Lighting)),
        );
        self.output_pass.record(
            &mut encoder,
            out_key,
            0,
            target.view,
            timer.as_deref_mut().and_then(|t| t.render_writes(PassKind::Output)),
        );
        if let Some(t) = timer {
            t.resolve(&mut encoder);
        }
        self.queue.submit([encoder.finish()]);
        self.last_hdr = 0;
    }

    #[allow(clippy::too_many_arguments)]
    fn submit_tiled(
        &mut self,
        grid: &TileGrid,
        batches: u32,
        per_batch: u32,
        first_key: LightingKey,
        later_key: LightingKey,
        bin_key: BinningKey,
    ) {
        let t = self.targets.as_ref().expect("sized");
        let geometry = self.geometry.as_ref().expect("loaded");
        let n_local = self.data.n_local;
        let proj = self.data.frame.proj;
        let near = self.data.near;
        let mut timer = self.timer.as_mut();
        if let Some(t) = timer.as_deref_mut() {
            t.begin_frame();
        }
        for b in 0..batches {
            let begin = b * per_batch;
            let count = per_batch.min(n_local - begin.min(n_local));
            let light_base = if self.light_window.is_some() { begin } else { 0 };
            let params = GpuBinParams {
                proj_scale: [proj[0][0], proj[1][1]],
                near,
                ortho: self.data.frame.ortho,
                size: [grid.width, grid.height],
                tile_size: grid.tile_size,
                coarse_size: grid.coarse_size,
                tiles: [grid.tiles_x, grid.tiles_y],
                coarse: [grid.coarse_x, grid.coarse_y],
                light_begin: begin,
                light_count: count,
                n_chunks: self.tiles.n_chunks,
                coarse_capacity: self.tiles.coarse_capacity,
                fine_capacity: self.tiles.fine_capacity,
                light_base,
                ..Default::default()
            };
            self.queue.write_buffer(&self.tiles.params, 0, bytemuck::bytes_of(&params));
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("tilelight frame batch") });
            if b == 0 {
                // Every attempt: the culling buffer may have been remade for it.
                let (data, lights, culls) = (&self.data, &self.local_lights.buffer, &self.tiles.cull.buffer);
                record_light_copies(&mut encoder, data, self.light_staging.current(), lights, LIGHT_RECORD);
                record_light_copies(&mut encoder, data, self.cull_staging.current(), culls, CULL_RECORD);
                self.gbuffer_pass.record(
                    &mut encoder,
                    self.gbuffer_key,
                    &t.gbuffer,
                    geometry,
                    &self.instance_meshes,
                    &self.instance_groups,
                    timer.as_deref_mut().and_then(|t| t.render_writes(PassKind::GBuffer)),
                );
                self.bounds_pass.record(
                    &mut encoder,
                    grid,
                    self.gbuffer_key.compact,
                    timer.as_deref_mut().and_then(|t| t.compute_writes(PassKind::TileBounds)),
                );
            }
            self.binning_pass.record(
                &mut encoder,
                bin_key,
                &self.tiles,
                count,
                light_base * size_of::<GpuCullLight>() as u32,
                timer.as_deref_mut().and_then(|t| t.compute_writes(PassKind::Binning)),
            );
            let out = (b % 2) as usize;
            self.lighting_pass.record(
                &mut encoder,
                if b == 0 { first_key } else { later_key },
                out,
                light_base * size_of::<GpuLight>() as u32,
                t.width,
                t.height,
                timer.as_deref_mut().and_then(|t| t.compute_writes(PassKind::Lighting)),
            );
            let words = grid.n_coarse() as u64 * self.tiles.n_chunks as u64;
            let slot = b as u64 * TOTALS_PER_BATCH * 4;
            encoder.copy_buffer_to_buffer(&self.tiles.mask_offsets.buffer, words * 4, &self.tiles.totals, slot, 4);
            encoder.copy_buffer_to_buffer(
                &self.tiles.fine_lists.buffer,
                grid.n_tiles() as u64 * 4,
                &self.tiles.totals,
                slot + 4,
                4,
            );
            self.last_hdr = out;
            self.queue.submit([encoder.finish()]);
        }
    }

    /// The view-space lights of the last frame, in f64 (what the CPU reference
    /// shades with); empty unless [`Self::keep_lights`] was on for it.
    pub fn last_view_lights(&self) -> &ViewLights {
        &self.data.view_lights
    }

    /// What the last frame did (None before the first).
    pub fn last_frame(&self) -> Option<FrameInfo> {
        self.last_info
    }

    /// The influence radii (f64) binning used for each point/spot light of the
    /// last tiled frame; empty unless [`Self::keep_lights`] was on for it.
    pub fn last_radii(&self) -> &[crate::binning::LightRadii] {
        &self.data.radii
    }

    /// The culling records and binning constants of the last tiled frame's
    /// single batch (what the CPU mirror needs to repeat the binning); None
    /// unless [`Self::keep_lights`] was on for it.
    pub fn last_binning_inputs(&self) -> Option<(TileGrid, GpuBinParams, &[GpuCullLight])> {
        let info = self.last_info.filter(|i| i.batches == 1)?;
        if self.data.cull_lights.len() != self.data.n_local as usize {
            return None;
        }
        let grid = info.grid?;
        let proj = self.data.frame.proj;
        let params = GpuBinParams {
            proj_scale: [proj[0][0], proj[1][1]],
            near: self.data.near,
            ortho: self.data.frame.ortho,
            size: [grid.width, grid.height],
            tile_size: grid.tile_size,
            coarse_size: grid.coarse_size,
            tiles: [grid.tiles_x, grid.tiles_y],
            coarse: [grid.coarse_x, grid.coarse_y],
            light_begin: 0,
            light_count: self.data.cull_lights.len() as u32,
            n_chunks: self.tiles.n_chunks,
            coarse_capacity: self.tiles.coarse_capacity,
            fine_capacity: self.tiles.fine_capacity,
            ..Default::default()
        };
        Some((grid, params, &self.data.cull_lights))
    }

    /// The fine tile lists of the last frame (blocking readback), indices into
    /// the frame's point/spot lights ([`ViewLights::local`]). Only for a tiled
    /// frame of one batch: with batches, each batch's lists replace the last.
    pub fn read_tile_lists(&self) -> Result<TileLists> {
        let info = self.last_info.ok_or_else(|| Error::Readback("nothing rendered yet".into()))?;
        let grid = info.grid.ok_or_else(|| Error::Readback("the last frame was not tiled".into()))?;
        if info.batches != 1 {
            return Err(Error::Readback(format!(
                "the last frame ran in {} batches of lights; lists are kept only for one",
                info.batches
            )));
        }
        let n = grid.n_tiles();
        let total = info.list_entries as usize;
        let words = read_buffer(&self.device, &self.queue, &self.tiles.fine_lists.buffer, (n + 1 + total) as u64 * 4)?;
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&words);
        let bounds_size = std::mem::size_of::<GpuTileBounds>() as u64;
        let bounds = read_buffer(&self.device, &self.queue, &self.tiles.fine_bounds.buffer, n as u64 * bounds_size)?;
        let bounds: Vec<GpuTileBounds> = bytemuck::pod_collect_to_vec(&bounds);
        Ok(TileLists {
            grid,
            offsets: words[..=n].to_vec(),
            entries: words[n + 1..].to_vec(),
            covered: bounds.iter().map(|b| b.covered).collect(),
        })
    }

    /// GPU time of each pass of the last frame (blocks until it is done);
    /// `None` without TIMESTAMP_QUERY.
    pub fn read_pass_times(&self) -> Result<Option<PassTimes>> {
        match &self.timer {
            None => Ok(None),
            Some(t) => t.read(&self.device).map(Some),
        }
    }

    fn sized(&self) -> Result<&SizedTargets> {
        self.targets.as_ref().ok_or_else(|| Error::Readback("nothing rendered yet".into()))
    }

    /// The linear HDR image of the last frame (blocking readback).
    pub fn read_hdr(&self) -> Result<HdrImage> {
        let t = self.sized()?;
        let bytes = read_texture(&self.device, &self.queue, &t.hdr[self.last_hdr], 16)?;
        Ok(HdrImage { width: t.width, height: t.height, pixels: bytemuck::pod_collect_to_vec(&bytes) })
    }

    /// The G-buffer of the last frame (blocking readback).
    pub fn read_gbuffer(&self) -> Result<GBufferImage> {
        let t = self.sized()?;
        let texel = if t.gbuffer.compact { 8 } else { 16 };
        let pos = read_texture(&self.device, &self.queue, &t.gbuffer.position, texel)?;
        let nm = read_texture(&self.device, &self.queue, &t.gbuffer.normal, texel)?;
        let emissive = if self.gbuffer_key.emissive {
            let bits: Vec<[u32; 4]> =
                bytemuck::pod_collect_to_vec(&read_texture(&self.device, &self.queue, &t.gbuffer.emissive, 16)?);
            Some(bits.iter().map(|p| p.map(f32::from_bits)).collect())
        } else {
            None
        };
        if !t.gbuffer.compact {
            return Ok(GBufferImage {
                width: t.width,
                height: t.height,
                position: bytemuck::pod_collect_to_vec(&pos),
                normal_material: bytemuck::pod_collect_to_vec(&nm),
                emissive,
                compact: None,
            });
        }
        // The compact layout, spread into the full one's slots: see GBufferImage::compact.
        let spread = |bytes: &[u8]| -> Vec<[u32; 4]> {
            let xy: Vec<[u32; 2]> = bytemuck::pod_collect_to_vec(bytes);
            xy.iter().map(|&[x, y]| [x, 0, 0, y]).collect()
        };
        let proj = self.data.frame.proj;
        Ok(GBufferImage {
            width: t.width,
            height: t.height,
            position: spread(&pos),
            normal_material: spread(&nm),
            emissive,
            compact: Some(CompactDecode { proj_scale: [proj[0][0], proj[1][1]], ortho: self.data.frame.ortho != 0 }),
        })
    }
}

/// Linear HDR RGBA f32, row-major from the top-left.
#[derive(Clone, Debug)]
pub struct HdrImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 4]>,
}

/// The G-buffer as the lighting pass read it.
#[derive(Clone, Debug)]
pub struct GBufferImage {
    pub width: u32,
    pub height: u32,
    /// View-space position xyz as f32 bits; w ≠ 0 exactly where covered: the
    /// pixel's colour, sRGB-encoded RGB8 with alpha byte 0xFF (0xFFFFFFFF, white,
    /// in an untextured frame).
    pub position: Vec<[u32; 4]>,
    /// Normal xyz as f32 bits, w = material index or [`BACKGROUND`].
    pub normal_material: Vec<[u32; 4]>,
    /// Emitted linear radiance per pixel (RGB, A = 1), from the emission pass;
    /// `None` where the frame had no emitting material (all zero).
    pub emissive: Option<Vec<[f32; 4]>>,
    /// The frame wrote the compact layout (shaders/shared/gbuffer_compact.wgsl):
    /// `position[i]` is then [view z bits, 0, 0, colour] and `normal_material[i]`
    /// [octahedral normal bits, 0, 0, material], and these constants rebuild P.
    pub compact: Option<CompactDecode>,
}

/// What rebuilds a compact pixel's position: the projection's x and y scales as the GPU had them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompactDecode {
    pub proj_scale: [f32; 2],
    pub ortho: bool,
}

/// f32 roundings allowed in the GPU's decode of a compact pixel: the
/// position's six operations (pixel centre to NDC, times depth, over the
/// scale) and the normal's unpack, fold and normalize, with room to spare.
const COMPACT_POSITION_ROUNDINGS: f64 = 8.0;
const COMPACT_NORMAL_ROUNDINGS: f64 = 16.0;

/// 2x16 snorm to f32 pair as unpack2x16snorm does (max(i/32767, −1)).
fn unpack_snorm16x2(bits: u32) -> [f64; 2] {
    let c = |h: u32| ((h as u16 as i16) as f64 / 32767.0).max(-1.0);
    [c(bits & 0xffff), c(bits >> 16)]
}

/// The octahedral decode of gbuffer_compact.wgsl in f64 (unit length).
pub fn oct_decode_f64(bits: u32) -> glam::DVec3 {
    let [ex, ey] = unpack_snorm16x2(bits);
    let mut n = glam::DVec3::new(ex, ey, 1.0 - ex.abs() - ey.abs());
    let t = (-n.z).max(0.0);
    n.x += if n.x >= 0.0 { -t } else { t };
    n.y += if n.y >= 0.0 { -t } else { t };
    n.normalize()
}

impl GBufferImage {
    pub fn material(&self, i: usize) -> Option<usize> {
        let m = self.normal_material[i][3];
        (m != BACKGROUND).then_some(m as usize)
    }

    /// The normal as the lighting pass read it: f32 bits, or (compact) the
    /// octahedral decode rounded to f32 (the GPU's own decode may differ by a few ulps).
    pub fn normal(&self, i: usize) -> [f32; 3] {
        if self.compact.is_some() {
            return self.normal_f64(i).as_vec3().to_array();
        }
        let n = self.normal_material[i];
        [f32::from_bits(n[0]), f32::from_bits(n[1]), f32::from_bits(n[2])]
    }

    /// The position as the lighting pass read it: f32 bits, or (compact) rebuilt
    /// from depth and rounded to f32 (the GPU's own decode may differ by a few ulps).
    pub fn position(&self, i: usize) -> [f32; 3] {
        if self.compact.is_some() {
            return self.position_f64(i).as_vec3().to_array();
        }
        let p = self.position[i];
        [f32::from_bits(p[0]), f32::from_bits(p[1]), f32::from_bits(p[2])]
    }

    /// The stored normal, exactly: the f32 values, or the compact bits decoded in f64.
    pub fn normal_f64(&self, i: usize) -> glam::DVec3 {
        match self.compact {
            None => glam::Vec3::from(self.normal(i)).as_dvec3(),
            Some(_) => oct_decode_f64(self.normal_material[i][0]),
        }
    }

    /// The stored position, exactly: the f32 values, or the point at the stored
    /// depth on pixel i's centre ray, in f64 from the same f32 inputs the GPU has.
    pub fn position_f64(&self, i: usize) -> glam::DVec3 {
        let Some(c) = self.compact else { return glam::Vec3::from(self.position(i)).as_dvec3() };
        let (x, y) = ((i as u32 % self.width) as f64, (i as u32 / self.width) as f64);
        let ndc_x = (x + 0.5) / self.width as f64 * 2.0 - 1.0;
        let ndc_y = 1.0 - (y + 0.5) / self.height as f64 * 2.0;
        let z = f32::from_bits(self.position[i][0]) as f64;
        let depth = if c.ortho { 1.0 } else { -z };
        glam::DVec3::new(ndc_x * depth / c.proj_scale[0] as f64, ndc_y * depth / c.proj_scale[1] as f64, z)
    }

    /// How far the GPU's f32 decode of pixel i may be from [`Self::position_f64`]
    /// (absolute, view units) and [`Self::normal_f64`] (radians): 0 for the full layout.
    pub fn decode_error(&self, i: usize) -> (f64, f64) {
        let Some(c) = self.compact else { return (0.0, 0.0) };
        let u = f32::EPSILON as f64 / 2.0;
        let p = self.position_f64(i);
        let depth = if c.ortho { 1.0 } else { p.z.abs() };
        let inv_scale = (1.0 / c.proj_scale[0] as f64).max(1.0 / c.proj_scale[1] as f64);
        let p_err = COMPACT_POSITION_ROUNDINGS * u * (depth * inv_scale + p.x.abs() + p.y.abs());
        (p_err, COMPACT_NORMAL_ROUNDINGS * u)
    }

    /// The pixel's colour c (linear RGB, decoded from its sRGB bytes exactly as
    /// the lighting pass decodes them, but in f64; white in an untextured frame).
    pub fn color(&self, i: usize) -> glam::DVec3 {
        let w = self.position[i][3];
        let byte = |k: u32| crate::texture::srgb8_to_linear((w >> (8 * k)) as u8);
        glam::DVec3::new(byte(0), byte(1), byte(2))
    }

    /// The pixel's emitted radiance (zero without an emission pass).
    pub fn emission(&self, i: usize) -> glam::DVec3 {
        self.emissive
            .as_ref()
            .map_or(glam::DVec3::ZERO, |e| glam::DVec3::new(e[i][0] as f64, e[i][1] as f64, e[i][2] as f64))
    }
}
