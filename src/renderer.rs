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
//! Pipelines are compiled on first use of a key and cached; buffers grow only
//! when a frame needs more room; G-buffer and HDR textures are remade only
//! when the target size changes. Every wgpu call a frame makes runs inside
//! error scopes, so a validation failure comes back as [`Error::Gpu`] rather
//! than a panic in the host.

use crate::error::{Error, Result};
use crate::frame::{FrameData, ViewLights};
use crate::geometry::Geometry;
use crate::gpu::readback::{map_read, read_texture};
use crate::gpu::types::*;
use crate::passes::gbuffer::{GBufferPass, GBufferTargets};
use crate::passes::lighting::{LightingPass, HDR_FORMAT};
use crate::passes::output::OutputPass;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::shader::{LightingKey, OutputKey};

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

/// A storage buffer that grows (doubling, capped at the device's binding
/// limit so the whole buffer stays bindable) when a frame needs more room.
struct GrowBuffer {
    label: &'static str,
    usage: wgpu::BufferUsages,
    buffer: wgpu::Buffer,
}

impl GrowBuffer {
    fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages, size: u64) -> Self {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(256),
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        GrowBuffer { label, usage, buffer }
    }

    /// Writes `data`; returns true when the buffer had to be replaced.
    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8]) -> bool {
        let mut grown = false;
        if data.len() as u64 > self.buffer.size() {
            let cap = device.limits().max_storage_buffer_binding_size;
            let size = (data.len() as u64).next_power_of_two().min(cap).max(data.len() as u64);
            *self = GrowBuffer::new(device, self.label, self.usage, size);
            grown = true;
        }
        if !data.is_empty() {
            queue.write_buffer(&self.buffer, 0, data);
        }
        grown
    }
}

/// GPU time of each pass of the last frame, from timestamp queries.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PassTimes {
    pub gbuffer_ms: f64,
    pub lighting_ms: f64,
    pub output_ms: f64,
}

impl PassTimes {
    pub fn total_ms(&self) -> f64 {
        self.gbuffer_ms + self.lighting_ms + self.output_ms
    }
}

const QUERIES: u32 = 6;

struct Timer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f64,
}

impl Timer {
    fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let size = QUERIES as u64 * 8;
        Some(Timer {
            queries: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: QUERIES,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp readback"),
                size,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            }),
            period_ns: queue.get_timestamp_period() as f64,
        })
    }

    fn render_writes(&self, pass: u32) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * pass),
            end_of_pass_write_index: Some(2 * pass + 1),
        }
    }

    fn compute_writes(&self, pass: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * pass),
            end_of_pass_write_index: Some(2 * pass + 1),
        }
    }
}

/// Textures and bind groups that depend on the target size.
struct SizedTargets {
    width: u32,
    height: u32,
    gbuffer: GBufferTargets,
    hdr: wgpu::Texture,
    hdr_view: wgpu::TextureView,
}

struct BindGroups {
    gbuffer: wgpu::BindGroup,
    lighting: wgpu::BindGroup,
    output: wgpu::BindGroup,
}

/// Counters a host or test can watch (e.g. that frames create no pipelines).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RendererStats {
    pub frames: u64,
    pub pipelines_created: u64,
    pub bind_groups_created: u64,
    pub target_resizes: u64,
}

/// What one call of [`Renderer::render`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameInfo {
    /// The lighting variant the frame used.
    pub key: LightingKey,
    pub directional_lights: u32,
    pub local_lights: u32,
}

pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pub settings: RenderSettings,
    gbuffer_pass: GBufferPass,
    lighting_pass: LightingPass,
    output_pass: OutputPass,
    frame_buf: wgpu::Buffer,
    materials: GrowBuffer,
    instances: GrowBuffer,
    dir_lights: GrowBuffer,
    local_lights: GrowBuffer,
    geometry: Option<Geometry>,
    targets: Option<SizedTargets>,
    bind_groups: Option<BindGroups>,
    timer: Option<Timer>,
    instance_meshes: Vec<usize>,
    /// This frame's upload, refilled every frame (allocations kept).
    data: FrameData,
    stats: RendererStats,
}

impl Renderer {
    /// Builds the passes on the host's device. Fails if the device lacks
    /// [`required_features`](crate::gpu::context::required_features) or
    /// [`required_limits`](crate::gpu::context::required_limits).
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, settings: RenderSettings) -> Result<Self> {
        crate::gpu::context::check_device(device)?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let gbuffer_pass = GBufferPass::new(device)?;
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
            instances: GrowBuffer::new(device, "instances", storage, 256),
            dir_lights: GrowBuffer::new(device, "directional lights", storage, 256),
            local_lights: GrowBuffer::new(device, "point and spot lights", storage, 256),
            timer: Timer::new(device, queue),
            device: device.clone(),
            queue: queue.clone(),
            settings,
            gbuffer_pass,
            lighting_pass,
            output_pass,
            frame_buf,
            geometry: None,
            targets: None,
            bind_groups: None,
            instance_meshes: Vec::new(),
            data: FrameData::default(),
            stats: RendererStats { pipelines_created: 1, ..Default::default() },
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

    /// Whether GPU pass times are measured (the device has TIMESTAMP_QUERY).
    pub fn has_timestamps(&self) -> bool {
        self.timer.is_some()
    }

    /// Validates the scene and uploads its meshes. Call again when meshes change;
    /// materials, instances, lights and camera are read anew every frame.
    pub fn load_scene(&mut self, scene: &Scene) -> Result<()> {
        scene.validate()?;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        self.geometry = Some(Geometry::upload(&self.device, &scene.meshes));
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu { context: "load_scene", message: e.to_string() });
        }
        Ok(())
    }

    fn check_target(&self, target: &RenderTarget) -> Result<()> {
        let max = self.device.limits().max_texture_dimension_2d;
        if target.width == 0 || target.height == 0 {
            return Err(Error::Target(format!("size {}×{} has a zero side", target.width, target.height)));
        }
        if target.width > max || target.height > max {
            return Err(Error::Target(format!(
                "size {}×{} exceeds the device's max_texture_dimension_2d {max}",
                target.width, target.height
            )));
        }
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

    fn ensure_size(&mut self, width: u32, height: u32) {
        if self.targets.as_ref().is_some_and(|t| t.width == width && t.height == height) {
            return;
        }
        let hdr = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("hdr"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: HDR_FORMAT,
            usage: wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        self.targets = Some(SizedTargets {
            width,
            height,
            gbuffer: GBufferTargets::new(&self.device, width, height),
            hdr_view: hdr.create_view(&Default::default()),
            hdr,
        });
        self.bind_groups = None;
        self.stats.target_resizes += 1;
    }

    fn make_bind_groups(&mut self) {
        let t = self.targets.as_ref().expect("targets exist");
        fn buf(b: &wgpu::Buffer) -> wgpu::BindingResource<'_> {
            b.as_entire_binding()
        }
        fn entry(binding: u32, resource: wgpu::BindingResource<'_>) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry { binding, resource }
        }
        let gbuffer = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("gbuffer bind group"),
            layout: &self.gbuffer_pass.bind_group_layout,
            entries: &[entry(0, buf(&self.frame_buf)), entry(1, buf(&self.instances.buffer))],
        });
        let lighting = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lighting bind group"),
            layout: &self.lighting_pass.bind_group_layout,
            entries: &[
                entry(0, buf(&self.frame_buf)),
                entry(1, buf(&self.materials.buffer)),
                entry(2, buf(&self.dir_lights.buffer)),
                entry(3, buf(&self.local_lights.buffer)),
                entry(4, wgpu::BindingResource::TextureView(&t.gbuffer.position_view)),
                entry(5, wgpu::BindingResource::TextureView(&t.gbuffer.normal_view)),
                entry(6, wgpu::BindingResource::TextureView(&t.hdr_view)),
            ],
        });
        let output = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("output bind group"),
            layout: &self.output_pass.bind_group_layout,
            entries: &[entry(0, buf(&self.frame_buf)), entry(1, wgpu::BindingResource::TextureView(&t.hdr_view))],
        });
        self.stats.bind_groups_created += 3;
        self.bind_groups = Some(BindGroups { gbuffer, lighting, output });
    }

    /// Renders one frame of `scene` into the host's view. The scene is
    /// validated first; nothing is submitted if it fails.
    pub fn render(&mut self, scene: &Scene, target: &RenderTarget) -> Result<FrameInfo> {
        // Mesh contents were validated by load_scene; the sizes are checked below.
        scene.validate_frame()?;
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
        Ok(info)
    }

    fn encode_frame(&mut self, scene: &Scene, target: &RenderTarget) -> Result<FrameInfo> {
        let (w, h) = (target.width, target.height);
        self.ensure_size(w, h);
        self.data.rebuild(scene, &self.settings, w, h);
        let data = &self.data;
        let max_binding = self.device.limits().max_storage_buffer_binding_size;
        for (what, bytes) in [
            ("point and spot lights", std::mem::size_of_val(data.local_lights.as_slice())),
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
        let key =
            if self.settings.general_pipeline { LightingKey::general(self.settings.specular) } else { data.key() };
        let out_key = OutputKey { format: target.format };
        self.stats.pipelines_created += self.lighting_pass.prepare(&self.device, key)? as u64;
        self.stats.pipelines_created += self.output_pass.prepare(&self.device, out_key)? as u64;

        self.queue.write_buffer(&self.frame_buf, 0, bytemuck::bytes_of(&data.frame));
        let mut grown = false;
        grown |= self.materials.write(&self.device, &self.queue, bytemuck::cast_slice(&data.materials));
        grown |= self.instances.write(&self.device, &self.queue, bytemuck::cast_slice(&data.instances));
        grown |= self.dir_lights.write(&self.device, &self.queue, bytemuck::cast_slice(&data.dir_lights));
        grown |= self.local_lights.write(&self.device, &self.queue, bytemuck::cast_slice(&data.local_lights));
        if grown || self.bind_groups.is_none() {
            self.make_bind_groups();
        }
        self.instance_meshes.clear();
        self.instance_meshes.extend(scene.instances.iter().map(|i| i.mesh));

        let targets = self.targets.as_ref().expect("sized");
        let groups = self.bind_groups.as_ref().expect("made");
        let geometry = self.geometry.as_ref().expect("loaded");
        let timer = self.timer.as_ref();
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("tilelight frame") });
        self.gbuffer_pass.record(
            &mut encoder,
            &targets.gbuffer,
            &groups.gbuffer,
            geometry,
            &self.instance_meshes,
            timer.map(|t| t.render_writes(0)),
        );
        self.lighting_pass.record(&mut encoder, key, &groups.lighting, w, h, timer.map(|t| t.compute_writes(1)));
        self.output_pass.record(&mut encoder, out_key, &groups.output, target.view, timer.map(|t| t.render_writes(2)));
        if let Some(t) = timer {
            encoder.resolve_query_set(&t.queries, 0..QUERIES, &t.resolve, 0);
            encoder.copy_buffer_to_buffer(&t.resolve, 0, &t.readback, 0, QUERIES as u64 * 8);
        }
        self.queue.submit([encoder.finish()]);
        Ok(FrameInfo { key, directional_lights: self.data.frame.n_dir, local_lights: self.data.frame.n_local })
    }

    /// The view-space lights of the last frame, in f64 (what the CPU reference shades with).
    pub fn last_view_lights(&self) -> &ViewLights {
        &self.data.view_lights
    }

    /// GPU time of each pass of the last frame (blocks until it is done);
    /// `None` without TIMESTAMP_QUERY.
    pub fn read_pass_times(&self) -> Result<Option<PassTimes>> {
        let Some(t) = &self.timer else { return Ok(None) };
        let bytes = map_read(&self.device, &t.readback)?;
        let ts: &[u64] = bytemuck::cast_slice(&bytes);
        let ms = |i: usize| ts[2 * i + 1].saturating_sub(ts[2 * i]) as f64 * t.period_ns * 1e-6;
        Ok(Some(PassTimes { gbuffer_ms: ms(0), lighting_ms: ms(1), output_ms: ms(2) }))
    }

    fn sized(&self) -> Result<&SizedTargets> {
        self.targets.as_ref().ok_or_else(|| Error::Readback("nothing rendered yet".into()))
    }

    /// The linear HDR image of the last frame (blocking readback).
    pub fn read_hdr(&self) -> Result<HdrImage> {
        let t = self.sized()?;
        let bytes = read_texture(&self.device, &self.queue, &t.hdr, 16)?;
        Ok(HdrImage { width: t.width, height: t.height, pixels: bytemuck::pod_collect_to_vec(&bytes) })
    }

    /// The G-buffer of the last frame (blocking readback).
    pub fn read_gbuffer(&self) -> Result<GBufferImage> {
        let t = self.sized()?;
        let pos = read_texture(&self.device, &self.queue, &t.gbuffer.position, 16)?;
        let nm = read_texture(&self.device, &self.queue, &t.gbuffer.normal, 16)?;
        Ok(GBufferImage {
            width: t.width,
            height: t.height,
            position: bytemuck::pod_collect_to_vec(&pos),
            normal_material: bytemuck::pod_collect_to_vec(&nm),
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
    /// View-space position xyz as f32 bits, w = 1 where covered.
    pub position: Vec<[u32; 4]>,
    /// Normal xyz as f32 bits, w = material index or [`BACKGROUND`].
    pub normal_material: Vec<[u32; 4]>,
}

impl GBufferImage {
    pub fn material(&self, i: usize) -> Option<usize> {
        let m = self.normal_material[i][3];
        (m != BACKGROUND).then_some(m as usize)
    }

    pub fn normal(&self, i: usize) -> [f32; 3] {
        let n = self.normal_material[i];
        [f32::from_bits(n[0]), f32::from_bits(n[1]), f32::from_bits(n[2])]
    }

    pub fn position(&self, i: usize) -> [f32; 3] {
        let p = self.position[i];
        [f32::from_bits(p[0]), f32::from_bits(p[1]), f32::from_bits(p[2])]
    }
}
