//! The engine module: renders a [`Scene`] with the host's device and queue,
//! recording into the host's command encoder, frame after frame.
//!
//! ```text
//! let mut r = Renderer::new(&device, &queue, RenderSettings::default())?;
//! r.load_scene(&scene)?;                        // meshes and images → GPU, once
//! loop {
//!     scene.camera.eye = …; scene.lights[2].on = false;   // any per-frame change
//!     let target = RenderTarget::from_view(&view);  // or a viewport, HDR and depth views
//!     r.prepare(&scene, &target)?;              // CPU work and staging writes
//!     r.encode(&mut encoder, &target)?;         // every pass, into the host's encoder
//!     // … the host's own passes …
//!     queue.submit([encoder.finish()]);          // when the host likes
//! }
//! ```
//! ([`Renderer::render`] does the three in one call.)
//!
//! A frame: G-buffer; then, for a tiled frame with point or spot lights, tile
//! bounds and, per batch of lights, binning and tiled lighting; otherwise one
//! brute-force lighting pass; then the output pass into the host's view. Each
//! pass carries a label ("lighting pass", …) that wgpu turns into a debug
//! marker; no encoder-level group wraps them (it crashes lavapipe, see encode.rs).
//!
//! Nothing waits for the GPU. Every upload goes through staging buffers the
//! renderer keeps mapped and copies from inside the host's encoder (so all
//! batches, and several frames, may be recorded before one submit); the
//! host's submit maps them again (`map_buffer_on_submit`). The list totals
//! come back the same way, a frame or more late, and grow the list buffers
//! for later frames. A frame whose lists did not fit is still exact: the
//! lighting of every tile of a batch whose lists overflowed walks its coarse
//! tile's light mask, sized on the CPU from the light count, with the fine
//! test (see shaders/lighting.wgsl), and gives the image a large enough
//! renderer gives, bit for bit (tests/binning.rs).
//!
//! Pipelines are compiled on first use of a key and cached; buffers grow
//! when a frame needs more room; G-buffer and HDR textures are made at the
//! first frame's size, with headroom once the size changes, and remade only
//! when a frame outgrows them or 60 frames in a row use under a quarter of
//! them (`gpu::target::target_capacity`), not whenever the size changes; the
//! buffers, the list plan and the staging rings shrink by the same rule, and
//! `RenderSettings::memory_budget` caps them all (`gpu::budget`). Every wgpu call runs inside error scopes, so
//! a validation failure comes back as [`Error::Gpu`] rather than a panic in
//! the host, and a lost device as [`Error::DeviceLost`].

mod encode;
mod gpu_lights;
mod heatmap;
mod host_lists;
pub(crate) mod plan;
mod prepare;
mod readback;
mod targets;
mod totals;

use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::binning::{LightingMode, TileGrid};
use crate::error::{Error, Result};
use crate::frame::FrameData;
use crate::geometry::Geometry;
use crate::gpu::buffer::GrowBuffer;
use crate::gpu::tiles::TileBuffers;
pub use crate::gpu::timer::PassTimes;
use crate::gpu::timer::Timer;
use crate::gpu::types::*;
use crate::gpu::upload::UploadRing;
pub use crate::images::{oct_decode_f64, CompactDecode, GBufferImage, HdrImage};
use crate::light_set::record::TransformPrecision;
use crate::light_set::LightSet;
use crate::passes::binning::BinningPass;
use crate::passes::gbuffer::GBufferPass;
use crate::passes::gouraud::GouraudPass;
use crate::passes::gpu_lights::GpuLightsPass;
use crate::passes::handoff::HandoffPass;
pub use crate::passes::handoff::{DEPTH_FORMATS, HDR_FORMATS};
use crate::passes::light_transform::LightTransformPass;
use crate::passes::lighting::LightingPass;
use crate::passes::output::OutputPass;
use crate::passes::tile_bounds::TileBoundsPass;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::shader::{GBufferKey, LightingKey};
use crate::texture::Textures;
pub use host_lists::light_lists_wgsl;
use plan::TilePlan;
use prepare::Prepared;
use totals::Totals;

/// Where a frame goes: the host's colour view (tonemapped), and on request
/// the linear HDR image and the depth in views of the host's, all at the
/// frame's rectangle (a viewport) of their textures.
///
/// `hdr` takes [`HDR_FORMATS`]: `Rgba16Float` keeps 11 significant bits
/// (relative error ≤ 2⁻¹¹ ≈ 4.9e-4 where the GPU rounds to nearest, 2⁻¹⁰ on
/// llvmpipe, which truncates; values clamped to ±65504), `Rgba32Float` the
/// f32 values exactly (tests/host_images.rs checks both). Its alpha is coverage: 1 where geometry, 0 where
/// the background shows. `depth` takes [`DEPTH_FORMATS`] and is written in the
/// camera's convention: reversed Z (near 1, far 0) for a look-at camera, the
/// host's [`DepthConvention`](crate::scene::DepthConvention) for its own
/// matrices; the far plane's depth where no geometry covers. It is computed
/// from the G-buffer's f32 view-space z, so a host pass drawn after tilelight
/// with depth testing is hidden behind the scene's surfaces (a host redrawing
/// the same surfaces should test with a small bias).
#[derive(Clone, Copy)]
pub struct RenderTarget<'a> {
    /// What the output pass tonemaps into (mip 0, one layer); None skips the
    /// output pass (a host that tonemaps `hdr` itself).
    pub view: Option<&'a wgpu::TextureView>,
    /// The view's format: an sRGB, linear unorm or float colour format.
    pub format: wgpu::TextureFormat,
    /// Pixels; the frame is rendered at this size.
    pub width: u32,
    /// Pixels.
    pub height: u32,
    /// Top-left of the frame's rectangle in `view`, `hdr` and `depth`; the
    /// pixels outside it are left untouched.
    pub origin: [u32; 2],
    /// Leave the view's pixels where no geometry covers (a host-drawn sky)
    /// instead of writing the scene's background there.
    pub keep_background: bool,
    /// A float colour view to receive the linear HDR image (before exposure and tonemapping).
    pub hdr: Option<&'a wgpu::TextureView>,
    /// A depth view to receive the frame's depth.
    pub depth: Option<&'a wgpu::TextureView>,
}

impl<'a> RenderTarget<'a> {
    /// A target covering mip 0 of the view's texture, in the texture's format.
    pub fn from_view(view: &'a wgpu::TextureView) -> Self {
        let t = view.texture();
        RenderTarget { view: Some(view), format: t.format(), ..Self::without_view(t.width(), t.height()) }
    }

    /// A `width`×`height` frame with no colour view: no output pass; give it
    /// [`Self::with_hdr`] or [`Self::with_depth`] to get something back.
    pub fn without_view(width: u32, height: u32) -> Self {
        RenderTarget {
            view: None,
            format: wgpu::TextureFormat::Rgba8UnormSrgb,
            width,
            height,
            origin: [0, 0],
            keep_background: false,
            hdr: None,
            depth: None,
        }
    }

    /// Renders into the `width`×`height` rectangle at (x, y) of the views (a
    /// split screen, an eye of a side-by-side stereo target).
    pub fn viewport(self, x: u32, y: u32, width: u32, height: u32) -> Self {
        RenderTarget { origin: [x, y], width, height, ..self }
    }

    /// Hands back the linear HDR image into `view` (see the type's docs).
    pub fn with_hdr(self, view: &'a wgpu::TextureView) -> Self {
        RenderTarget { hdr: Some(view), ..self }
    }

    /// Writes the frame's depth into `view` (see the type's docs).
    pub fn with_depth(self, view: &'a wgpu::TextureView) -> Self {
        RenderTarget { depth: Some(view), ..self }
    }

    /// Leaves the view's pixels where no geometry covers.
    pub fn keeping_background(self) -> Self {
        RenderTarget { keep_background: true, ..self }
    }

    /// What `prepare` specialized for and `encode` must be given again.
    fn shape(&self) -> TargetShape {
        let format = |v: Option<&wgpu::TextureView>| v.map(|v| v.texture().format());
        TargetShape {
            size: [self.width, self.height],
            origin: self.origin,
            view: self.view.map(|_| self.format),
            keep_background: self.keep_background,
            hdr: format(self.hdr),
            depth: format(self.depth),
        }
    }
}

/// A target's sizes and formats, without its views.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct TargetShape {
    size: [u32; 2],
    origin: [u32; 2],
    view: Option<wgpu::TextureFormat>,
    keep_background: bool,
    hdr: Option<wgpu::TextureFormat>,
    depth: Option<wgpu::TextureFormat>,
}

/// Counters a host or test can watch (e.g. that frames create no pipelines).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RendererStats {
    /// Frames encoded.
    pub frames: u64,
    /// Pipelines compiled so far (each specialization key once).
    pub pipelines_created: u64,
    /// Bind groups made so far (again only when a buffer grows or the size changes).
    pub bind_groups_created: u64,
    /// Times the internal targets were reallocated for a new size (they are
    /// made with headroom: see `gpu::target::target_capacity`).
    pub target_resizes: u64,
    /// Textures made for the internal targets (G-buffer, depth, emission, HDR pair).
    pub textures_created: u64,
    /// Tiled frames whose lists did not fit their buffers (shaded through the
    /// overflow path): counted when their totals come back, a frame or more
    /// after they were encoded (the next `prepare` after the GPU finished them).
    pub list_overflows: u64,
    /// Frames whose transparent layers outgrew the layer buffer (fragments
    /// dropped, counted in [`LayerTotals`]): counted when their counters come back.
    pub layer_overflows: u64,
    /// GPU memory held by the tiled path: lists, masks, bounds, culling records, scan scratch.
    pub list_bytes: u64,
}

/// What one prepared frame does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameInfo {
    /// The frame's number (the first frame is 1): what [`ListTotals::frame`] refers to.
    pub frame: u64,
    /// The lighting variant the frame used (of its first batch).
    pub key: LightingKey,
    /// Switched-on directional lights.
    pub directional_lights: u32,
    /// Switched-on point and spot lights.
    pub local_lights: u32,
    /// Tiled or brute force, as run: a frame without point or spot lights runs
    /// no binning and reports `BruteForce` (there is nothing to bin).
    pub lighting: LightingMode,
    /// The tile grid of a tiled frame.
    pub grid: Option<TileGrid>,
    /// Batches of lights (1 unless the lists would pass the binding limit).
    pub batches: u32,
    /// The strategy the frame's lists were built for: the setting's, or under
    /// `Culling::Auto` the one [`Renderer::auto_culling`] chose for it. A tiled
    /// frame with transparent layers runs clusters whatever the setting (their
    /// lists hold every light of a cluster's volume; see docs/transparency.md).
    pub culling: crate::binning::Culling,
    /// BLEND surfaces were drawn as transparent layers.
    pub layers: bool,
}

/// What a frame's transparent layers needed, as read back from the GPU (the
/// counters of shaders/shared/layers.wgsl): nothing is dropped silently.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LayerTotals {
    /// The frame (see [`FrameInfo::frame`]).
    pub frame: u64,
    /// BLEND fragments in front of the opaque surfaces with alpha > 0.
    pub fragments: u64,
    /// Nodes the frame's layer buffer held: fragments past it were dropped
    /// (the buffer grows for a later frame).
    pub capacity: u64,
    /// Layers left out at pixels holding more than `passes::layers::MAX_LAYERS`
    /// (the farthest ones).
    pub dropped_deep: u64,
    /// The most layers one pixel held.
    pub max_per_pixel: u32,
}

impl LayerTotals {
    /// From the buffer's first words (fragments, dropped, most at a pixel).
    pub fn from_words(frame: u64, capacity: u64, words: &[u32]) -> Self {
        let w = |i: usize| words.get(i).copied().unwrap_or(0);
        LayerTotals { frame, fragments: w(0) as u64, capacity, dropped_deep: w(1) as u64, max_per_pixel: w(2) }
    }

    /// Fragments that found no room in the buffer.
    pub fn dropped_capacity(&self) -> u64 {
        self.fragments.saturating_sub(self.capacity)
    }

    /// Every layer of the frame was composited.
    pub fn complete(&self) -> bool {
        self.dropped_capacity() == 0 && self.dropped_deep == 0
    }
}

/// What a tiled frame's lists held, as read back from the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ListTotals {
    /// The frame (see [`FrameInfo::frame`]).
    pub frame: u64,
    /// Batches of lights the frame ran.
    pub batches: u32,
    /// Entries of the fine lists, summed over batches (u32::MAX per batch
    /// where a cut coarse list made the fine total unknowable).
    pub list_entries: u64,
    /// As `list_entries`, for the coarse tiles' lists.
    pub coarse_entries: u64,
    /// The lists did not fit: some tiles were shaded through the overflow path.
    pub overflowed: bool,
}

/// Where the time of the last [`Renderer::prepare`] + [`Renderer::encode`]
/// (and, through [`Renderer::render`], its submit) went, and what it uploaded.
///
/// `cpu` is the calling thread's own clock on Unix
/// (`CLOCK_THREAD_CPUTIME_ID`), so time the thread sleeps — inside a
/// `queue.submit` the driver holds back, say — is not in it; elsewhere, the
/// wall time. `lights` is the wall time of the frame's light work (the scene's
/// lights compared with the renderer's, the changed ones validated and
/// staged, the checks, the directional lights), part of `cpu`. `to_submit`
/// is the wall time from the start of `prepare` to the end of `encode` (and
/// `render`'s submit): what the host's thread spends in tilelight. Nothing in
/// it waits for the GPU.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTiming {
    /// The calling thread's CPU time.
    pub cpu: Duration,
    /// Wall time in tilelight on the host's thread, up to the submit.
    pub to_submit: Duration,
    /// Wall time of the frame's light work.
    pub lights: Duration,
    /// Bytes the CPU wrote for the GPU this frame (staging memory): the
    /// changed lights' records, the frame's constants, materials, instances,
    /// directional lights, binning constants.
    pub upload_bytes: u64,
}

/// The engine module: made once on the host's device, fed a scene each frame.
/// It keeps its buffers, pipelines and targets between frames and grows them
/// only when a frame needs more; see `docs/engine.md` for the calls in order.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The settings the next frame is prepared with (changing one may compile
    /// a pipeline on that frame).
    pub settings: RenderSettings,
    /// Keep the last frame's lights on the CPU in f64 view space, with their
    /// influence radii and the CPU twin's culling records, for
    /// [`Self::last_view_lights`], [`Self::last_radii`] and
    /// [`Self::last_cpu_culling`] (the reference, the dump, the tests). On by
    /// default. On, every frame turns every light into view space on the CPU
    /// (256 bytes a light: a 192-byte `ViewLight`, 16 bytes of radii, the
    /// 48-byte record; its cost: BENCHMARKS.md); off, a frame's CPU work on
    /// lights is in proportion to the lights that changed. A host that
    /// renders many lights turns it off.
    pub keep_lights: bool,
    /// Opt-in, off by default: [`Self::render`] waits for a tiled frame's list
    /// totals and, where its lists overflowed, renders it again with grown
    /// buffers, so that [`Self::read_tile_lists`] can read whole lists (the
    /// CLI's heatmap and dump, the binning tests). The image needs no redo:
    /// an overflowing frame is shaded exactly by the overflow path.
    pub redo_overflow: bool,
    gbuffer_pass: GBufferPass,
    gouraud_pass: GouraudPass,
    bounds_pass: TileBoundsPass,
    binning_pass: BinningPass,
    lighting_pass: LightingPass,
    layers_pass: crate::passes::layers::LayersPass,
    /// The transparent layers' lists (shaders/shared/layers.wgsl), sized on frames with layers.
    layer_buffer: GrowBuffer,
    /// Nodes the next frame with layers makes room for (grown from what came back).
    layer_nodes: u64,
    /// The newest layer counters that came back.
    latest_layers: Option<LayerTotals>,
    /// What a host's own pass binds to read the lists (`light_lists_bind_group`).
    light_lists_layout: wgpu::BindGroupLayout,
    /// Made on request, dropped whenever the bind groups are remade.
    light_lists_group: Option<wgpu::BindGroup>,
    output_pass: OutputPass,
    handoff_pass: HandoffPass,
    transform_pass: LightTransformPass,
    gpu_lights_pass: GpuLightsPass,
    /// Made on the first `time_bare_pass`.
    bare_pass: Option<crate::passes::bare::BarePass>,
    /// Made on the first `encode_heatmap`.
    heatmap_pass: Option<crate::passes::heatmap::HeatmapPass>,
    /// The GPU memory its frames hold, and `settings.memory_budget`'s limit on it.
    budget: crate::gpu::budget::Budget,
    /// The buffer a host's shaders write lights into, when enabled.
    gpu_lights: Option<gpu_lights::GpuLightBuffers>,
    /// The newest validation report that came back.
    latest_gpu_report: Option<crate::light_set::gpu::GpuLightReport>,
    /// The GPU-written lights' capacity of the last encoded frame (None: it had none).
    last_gpu_capacity: Option<u32>,
    frame_buf: wgpu::Buffer,
    transform_params: wgpu::Buffer,
    /// The lights, and the CPU's account of what the GPU holds of them.
    light_set: LightSet,
    /// World-space records and their precise parts, kept between frames.
    world: GrowBuffer,
    precise: GrowBuffer,
    /// This frame's changed records, scattered into `world` and `precise`.
    updates: GrowBuffer,
    update_precise: GrowBuffer,
    transform: prepare::TransformPrep,
    /// A frame's changed records sit in staging and no encoder has copied
    /// them yet (a frame that failed after its light work, or was prepared
    /// and never encoded): the next frame uploads every record.
    transform_staged: bool,
    materials: GrowBuffer,
    surfaces: GrowBuffer,
    instances: GrowBuffer,
    dir_lights: GrowBuffer,
    local_lights: GrowBuffer,
    /// Staging for the changed lights' world records and precise parts, and
    /// for everything else a frame uploads (see `gpu::upload`).
    light_staging: UploadRing,
    upload_staging: UploadRing,
    /// This frame's small uploads, gathered before they go into `upload_staging`.
    upload_bytes: Vec<u8>,
    tiles: TileBuffers,
    plan: TilePlan,
    /// Frames in a row whose lists used under a quarter of the plan (`plan::shrink`).
    plan_small: [u32; 2],
    /// The plan shrank since the tile buffers last grew to it.
    plan_shrunk: bool,
    totals: Totals,
    /// The newest list totals that came back.
    latest_totals: Option<ListTotals>,
    /// `Culling::Auto`'s choice, from the statistics that came back.
    auto_culling: crate::binning::AutoCulling,
    geometry: Option<Geometry>,
    textures: Option<Textures>,
    targets: Option<targets::SizedTargets>,
    /// Frames in a row that used under a quarter of the targets' pixels (they shrink after enough).
    small_frames: u32,
    /// Frames in a row whose lights used under a quarter of the CPU's per-light arrays.
    cpu_small_frames: u32,
    /// Bind groups need remaking (a buffer was replaced or the size changed).
    stale: bool,
    timer: Option<Timer>,
    instance_meshes: Vec<usize>,
    /// Each instance's material bind group in the G-buffer pass (textured frames).
    instance_groups: Vec<usize>,
    /// Each instance is a BLEND layer (empty on frames without layers).
    instance_layers: Vec<bool>,
    /// What the last frame's G-buffer pass was specialized for.
    gbuffer_key: GBufferKey,
    /// This frame's upload, refilled every frame (allocations kept).
    data: FrameData,
    /// The frame prepared and not yet encoded.
    prepared: Option<Prepared>,
    /// Frames prepared so far (the next frame's number is one more).
    frame_counter: u64,
    /// The HDR image the last frame ended in.
    last_hdr: usize,
    last_info: Option<FrameInfo>,
    /// The capacities the last tiled frame ran with (for a direct read of its totals).
    last_caps: Option<plan::FrameCapacities>,
    /// The last tiled frame summed `Culling::Auto`'s statistic (for a direct read of it).
    last_auto: bool,
    /// The last frame's layer buffer capacity (nodes), when it drew layers (for a direct read).
    last_layers: Option<u64>,
    stats: RendererStats,
    /// Lights per window of the light buffers when they pass the binding
    /// limit (each batch binds its window by a dynamic offset); None: bound whole.
    light_window: Option<u32>,
    timing: prepare::TimingState,
    last_timing: FrameTiming,
    /// Set by the device's lost callback: the reason.
    lost: Arc<Mutex<Option<String>>>,
}

impl Renderer {
    /// Builds the passes on the host's device. Fails if the device lacks
    /// [`required_features`](crate::gpu::context::required_features) or
    /// [`required_limits`](crate::gpu::context::required_limits).
    ///
    /// wgpu holds one device-lost callback per device: the renderer installs
    /// its own (so that every later call can return [`Error::DeviceLost`]),
    /// replacing any the host set before; [`Self::device_lost`] tells the host.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, settings: RenderSettings) -> Result<Self> {
        crate::gpu::context::check_device(device)?;
        settings.validate()?;
        let lost = Arc::new(Mutex::new(None));
        let flag = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut l) = flag.lock() {
                *l = Some(format!("{reason:?}: {message}"));
            }
        });
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let gbuffer_pass = GBufferPass::new(device)?;
        let gouraud_pass = GouraudPass::new(device);
        let bounds_pass = TileBoundsPass::new(device)?;
        let binning_pass = BinningPass::new(device)?;
        let lighting_pass = LightingPass::new(device);
        let layers_pass = crate::passes::layers::LayersPass::new(device, gbuffer_pass.material_layout());
        let output_pass = OutputPass::new(device);
        let handoff_pass = HandoffPass::new(device);
        let storage = wgpu::BufferUsages::STORAGE;
        let budget = crate::gpu::budget::Budget::default();
        let frame_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniforms"),
            size: std::mem::size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let r = Renderer {
            materials: GrowBuffer::new(device, &budget, "materials", storage, 256),
            surfaces: GrowBuffer::new(device, &budget, "material surfaces", storage, 256),
            instances: GrowBuffer::new(device, &budget, "instances", storage, 256),
            dir_lights: GrowBuffer::new(device, &budget, "directional lights", storage, 256),
            local_lights: GrowBuffer::new(
                device,
                &budget,
                "point and spot lights",
                storage | wgpu::BufferUsages::COPY_SRC,
                256,
            ),
            light_staging: UploadRing::new("changed lights' records"),
            world: GrowBuffer::new(device, &budget, "world-space lights", storage, 256),
            precise: GrowBuffer::new(device, &budget, "world-space lights' positions and radii", storage, 256),
            updates: GrowBuffer::new(device, &budget, "changed lights", storage, 256),
            update_precise: GrowBuffer::new(device, &budget, "changed lights' positions and radii", storage, 256),
            transform: Default::default(),
            transform_staged: false,
            light_set: LightSet::default(),
            transform_params: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("light transform uniforms"),
                size: std::mem::size_of::<GpuTransformParams>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            transform_pass: LightTransformPass::new(device),
            gpu_lights_pass: GpuLightsPass::new(device),
            heatmap_pass: None,
            bare_pass: None,
            budget: budget.clone(),
            gpu_lights: None,
            latest_gpu_report: None,
            last_gpu_capacity: None,
            upload_staging: UploadRing::new("frame uploads"),
            upload_bytes: Vec::new(),
            tiles: TileBuffers::new(device, &budget),
            plan: TilePlan::default(),
            plan_small: [0, 0],
            plan_shrunk: false,
            totals: Totals::default(),
            latest_totals: None,
            auto_culling: Default::default(),
            timer: Timer::new(device, queue),
            device: device.clone(),
            queue: queue.clone(),
            settings,
            keep_lights: true,
            redo_overflow: false,
            gbuffer_pass,
            gouraud_pass,
            bounds_pass,
            binning_pass,
            lighting_pass,
            layers_pass,
            layer_buffer: GrowBuffer::new(
                device,
                &budget,
                "transparent layers",
                storage | wgpu::BufferUsages::COPY_SRC,
                256,
            ),
            layer_nodes: 0,
            latest_layers: None,
            light_lists_layout: host_lists::layout(device),
            light_lists_group: None,
            output_pass,
            handoff_pass,
            frame_buf,
            geometry: None,
            textures: None,
            targets: None,
            small_frames: 0,
            cpu_small_frames: 0,
            stale: true,
            instance_meshes: Vec::new(),
            instance_groups: Vec::new(),
            instance_layers: Vec::new(),
            gbuffer_key: GBufferKey::default(),
            data: FrameData::default(),
            prepared: None,
            frame_counter: 0,
            last_hdr: 0,
            last_info: None,
            last_caps: None,
            last_auto: false,
            last_layers: None,
            light_window: None,
            timing: prepare::TimingState::default(),
            last_timing: FrameTiming::default(),
            // The scan's 4 pipelines are made up front (BinningPass::new); the rest in prepare.
            stats: RendererStats { pipelines_created: 4, ..Default::default() },
            lost,
        };
        if let Some(e) = crate::gpu::scope::pop_now(scope) {
            return Err(Error::Gpu { context: "Renderer::new", message: e.to_string() });
        }
        Ok(r)
    }

    /// The device it was made on.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue it was made with.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// Sizes the tiled path's lists for at least `coarse` coarse-list and
    /// `fine` fine-list entries a batch from the next frame on (the device's
    /// binding limits still cap them; 60 frames in a row needing under a
    /// quarter of them shrink them back to the need, as every buffer does). Without it a
    /// frame whose lists outgrow the buffers is shaded exactly but through
    /// the overflow path, every pixel walking its coarse tile's light mask:
    /// on llvmpipe at 1280×720 it made the 8,192-light stress case (fixed
    /// density, 1 + 2 frames) take 40.2 s against 18.4 s with its lists
    /// reserved: the first frame overflows, the next ones fit. A host that
    /// knows its lists will be long (or the bench, from its model) reserves
    /// them up front.
    pub fn reserve_lists(&mut self, coarse: u32, fine: u32) {
        self.plan.coarse_capacity = self.plan.coarse_capacity.max(coarse);
        self.plan.fine_capacity = self.plan.fine_capacity.max(fine);
    }

    /// [`Self::reserve_lists`] from an estimate of what the frame's point and
    /// spot lights (`scene`'s, or the light set's when it is fed by handles) take
    /// in `target` at the current settings ([`estimate_tile_lists`](crate::binning::estimate_tile_lists),
    /// with a quarter again as much room): for a host that has just switched
    /// to a scene with many lights, so that its first frames fit their lists.
    /// O(lights) on the CPU. Returns the (coarse, fine) entries reserved.
    pub fn reserve_lists_for(&mut self, scene: &Scene, target: &RenderTarget) -> (u32, u32) {
        let (w, h, tile, cutoff) = (target.width, target.height, self.settings.tile_size, self.settings.cutoff);
        // Scene-fed, the set holds the last frame's copy of the scene's lights: the scene's count.
        let (coarse, fine) = match self.light_set.layout() {
            crate::light_set::Layout::Scene => {
                crate::binning::estimate_tile_lists(scene, &scene.lights, w, h, tile, cutoff)
            }
            crate::light_set::Layout::Handles => {
                let lights = self.light_set.iter().map(|(_, l)| l);
                crate::binning::estimate_tile_lists(scene, lights, w, h, tile, cutoff)
            }
        };
        let room = |n: u64| (n + n / 4).min(u32::MAX as u64 / 2) as u32;
        let (coarse, fine) = (room(coarse), room(fine));
        self.reserve_lists(coarse, fine);
        (coarse, fine)
    }

    /// Its counters so far.
    pub fn stats(&self) -> RendererStats {
        self.stats
    }

    /// GPU memory its frames hold now, in bytes: what `RenderSettings::memory_budget`
    /// limits (light, tile and list buffers, targets, staging rings, the GPU-written
    /// lights' buffer; not the scene's meshes and images).
    pub fn gpu_bytes(&self) -> u64 {
        self.budget.held()
    }

    /// [`Self::gpu_bytes`] per resource, by the names `Error::OutOfMemory` gives them.
    pub fn gpu_bytes_by_resource(&self) -> Vec<(&'static str, u64)> {
        self.budget.by_resource()
    }

    /// Whether [`Arithmetic::F16`](crate::settings::Arithmetic::F16) can run (the device has SHADER_F16).
    pub fn supports_f16(&self) -> bool {
        self.device.features().contains(wgpu::Features::SHADER_F16)
    }

    /// Whether GPU pass times are measured (the device has TIMESTAMP_QUERY).
    pub fn has_timestamps(&self) -> bool {
        self.timer.is_some()
    }

    /// Why the device was lost, once wgpu has said so (None while it works).
    pub fn device_lost(&self) -> Option<String> {
        self.lost.lock().ok().and_then(|l| l.clone())
    }

    /// [`Error::DeviceLost`] for `call` once the device is gone. wgpu reports a
    /// loss when the device is polled, so this polls (without waiting).
    fn check_lost(&self, call: &'static str) -> Result<()> {
        if let Some(message) = crate::gpu::scope::take_late() {
            return Err(Error::Gpu { context: "a call before this one", message });
        }
        if self.device_lost().is_none() {
            let _ = self.device.poll(wgpu::PollType::Poll);
        }
        match self.device_lost() {
            Some(reason) => Err(Error::DeviceLost { call, reason }),
            None => Ok(()),
        }
    }

    /// A failed call on a device that turns out to be lost (wgpu reports the
    /// loss only when the device is polled) fails as [`Error::DeviceLost`].
    fn lost_or<T>(&self, r: Result<T>, call: &'static str) -> Result<T> {
        match r {
            Err(Error::Gpu { .. }) | Err(Error::Readback(_)) => match self.check_lost(call) {
                Err(lost) => Err(lost),
                Ok(()) => r,
            },
            r => r,
        }
    }

    /// Validates the scene and uploads its meshes and images (with their mip
    /// chains). Call again when meshes or images change; materials (their
    /// textures included), instances, lights and camera are read anew every
    /// frame. An image larger than the device's `max_texture_dimension_2d` is
    /// an [`Error::Texture`] naming it, and nothing is loaded.
    pub fn load_scene(&mut self, scene: &Scene) -> Result<()> {
        self.check_lost("Renderer::load_scene")?;
        scene.validate()?;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let textures = Textures::upload(&self.device, &self.queue, &scene.images);
        let textures = match textures {
            Ok(t) => t,
            Err(e) => {
                let _ = crate::gpu::scope::pop_now(scope);
                return Err(e);
            }
        };
        self.geometry = Some(Geometry::upload(&self.device, &scene.meshes));
        self.textures = Some(textures);
        self.gbuffer_pass.clear_material_groups();
        if let Some(e) = crate::gpu::scope::pop_now(scope) {
            return Err(Error::Gpu { context: "load_scene", message: e.to_string() });
        }
        Ok(())
    }

    /// One frame in one call: [`Self::prepare`], [`Self::encode`] into an
    /// encoder of its own, and a submit. Never waits for the GPU (unless
    /// [`Self::redo_overflow`] asks it to).
    pub fn render(&mut self, scene: &Scene, target: &RenderTarget) -> Result<FrameInfo> {
        let mut info = self.render_once(scene, target)?;
        if self.redo_overflow && info.grid.is_some() {
            // Each redo at least doubles a capacity or adds batches.
            for _ in 0..8 {
                match self.read_list_totals() {
                    Ok(t) if !t.overflowed => break,
                    Ok(_) => info = self.render_once(scene, target)?,
                    // Totals that did not come back (seen once in tests/accuracy.rs, not yet
                    // understood): the frame stands as shaded, through the overflow path if needed.
                    Err(Error::Readback(_)) => break,
                    Err(e) => return Err(e),
                }
            }
        }
        Ok(info)
    }

    fn render_once(&mut self, scene: &Scene, target: &RenderTarget) -> Result<FrameInfo> {
        self.prepare(scene, target)?;
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("tilelight frame") });
        let info = self.encode(&mut encoder, target);
        if info.is_ok() {
            self.queue.submit([encoder.finish()]);
        }
        let error = crate::gpu::scope::pop_now(validation);
        let info = info?;
        if let Some(e) = error {
            return Err(Error::Gpu { context: "Renderer::render", message: e.to_string() });
        }
        self.check_lost("Renderer::render")?;
        self.timing.mark_submitted(&mut self.last_timing);
        Ok(info)
    }

    /// Compiles the pipelines a frame of `scene` into `target` will use under
    /// the current settings, and makes the internal targets, buffers and bind
    /// groups it needs, so that the first frame of a new key (a new target
    /// format, a spot light switched on, a settings change) does not stall
    /// the host while llvmpipe or a driver compiles. Nothing is left to
    /// encode and no frame is counted; returns how many pipelines it compiled.
    /// Only the keys of this scene's current state are compiled: a later
    /// change that needs another (the first spot light, say) compiles then.
    /// Like a `prepare`, it ends what the readbacks (`read_hdr`, …) can read
    /// of the frame before it.
    pub fn prepare_pipelines(&mut self, scene: &Scene, target: &RenderTarget) -> Result<u64> {
        let before = self.stats.pipelines_created;
        self.prepare(scene, target)?;
        self.prepared = None;
        self.frame_counter -= 1;
        Ok(self.stats.pipelines_created - before)
    }

    /// CPU time of the last frame up to the end of its encode (or render's
    /// submit), and where it went (see [`FrameTiming`]).
    pub fn last_timing(&self) -> FrameTiming {
        self.last_timing
    }

    /// Test hook: writes `light`'s world-space record straight into place
    /// `place` of the GPU's arrays, behind the light set's back (so a test can
    /// tell which places a later frame uploads: any it uploads again loses
    /// this). Needs a frame before it (the arrays and their precision).
    #[doc(hidden)]
    pub fn overwrite_gpu_light(&mut self, place: u32, light: &crate::scene::Light) {
        let Some((cutoff, precision)) = self.light_set.uploaded_for() else { return };
        let r = crate::light_set::record::record(light, place, place, f64::from_bits(cutoff), precision);
        let world = place as u64 * std::mem::size_of::<GpuWorldLight>() as u64;
        let camera = if precision == TransformPrecision::F64 { crate::light_set::record::CAMERA_BYTES } else { 0 };
        let precise = (camera + place as usize * crate::light_set::record::PRECISE_BYTES) as u64;
        self.queue.write_buffer(&self.world.buffer, world, bytemuck::bytes_of(&r.world));
        self.queue.write_buffer(&self.precise.buffer, precise, &r.precise);
    }

    /// Whether the last frame's light transform ran in f64 (see [`crate::settings::LightTransform`]).
    pub fn lights_are_f64(&self) -> bool {
        self.transform.precision == TransformPrecision::F64
    }

    /// Uploads every light again at the next frame: for a host that dropped
    /// an encoder unsubmitted, whose frame's light changes never reached the GPU.
    pub fn resend_lights(&mut self) {
        self.light_set.mark_all();
    }

    /// The renderer's lights: the scene's as of the last frame, or those fed by handles.
    pub fn lights(&self) -> &LightSet {
        &self.light_set
    }

    /// The light set, for lights fed by handles ([`LightSet::add`] and the
    /// rest; see `crate::light_set`). The first call turns the renderer over
    /// to handles: the scene's lights it held are dropped, and from then on
    /// a frame's `scene.lights` must be empty.
    pub fn lights_mut(&mut self) -> &mut LightSet {
        self.light_set.use_handles();
        &mut self.light_set
    }
}
