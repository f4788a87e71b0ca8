//! tilelight in the browser (docs/browser.md): one [`App`] per canvas, driven
//! by `web/main.js`. The page is a host like `examples/window.rs`: it opens
//! its own WebGPU device on the canvas's adapter, records tilelight into each
//! frame's encoder and presents; nothing in a frame waits for the GPU (a page
//! cannot block its thread). Scenes are the CLI's (`tilelight render --scene
//! lab|stress|sphere`, seed 1), so a canvas can be compared with a native
//! render pixel for pixel (tests/browser.rs); glTF files come as bytes from
//! the page (embedded buffers and images only: there is no file system).
//!
//! Natively this crate is empty: everything is behind `target_arch = "wasm32"`.
#![cfg(target_arch = "wasm32")]

use std::sync::atomic::{AtomicU64, Ordering};
// wgpu's callbacks must be Send; the page has one thread, so these never contend.
use std::sync::{Arc, Mutex};

use glam::{DQuat, DVec3};
use tilelight::builtin::{self, SphereParams, StressParams};
use tilelight::{gltf, Culling, FrameInfo, LightKind, LightingMode, RenderSettings, RenderTarget, Renderer, Scene};
use wasm_bindgen::prelude::*;

/// `tilelight render`'s default `--seed`: the page's scenes equal the CLI's.
const SEED: u64 = 1;
/// The tile sizes the renderer takes, in the viewer's order.
const TILE_SIZES: [u32; 3] = [8, 16, 32];
/// Frames the page's GPU time is the median of.
const TIMED_FRAMES: usize = 30;
/// Frames the page lets the GPU be behind by.
const IN_FLIGHT: u64 = 2;

fn js(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

/// Which scene is shown, and what it is rebuilt from when the light count changes.
enum Source {
    Lab,
    Stress,
    Sphere,
    /// A dropped file as loaded (its own lights), and the bounds lights are scattered in.
    Gltf {
        name: String,
        scene: Box<Scene>,
        bounds: Option<(DVec3, DVec3)>,
    },
}

/// A canvas and the renderer drawing into it.
#[wasm_bindgen]
pub struct App {
    surface: wgpu::Surface<'static>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    config: wgpu::SurfaceConfiguration,
    /// The sRGB view of the canvas's format: tilelight's output pass encodes into it, as into
    /// the Rgba8UnormSrgb target of `tilelight render`.
    view_format: wgpu::TextureFormat,
    adapter: String,
    renderer: Renderer,
    source: Source,
    scene: Scene,
    /// The scene's own camera, before the drag.
    base_camera: tilelight::Camera,
    /// Point and spot lights asked for (stress, sphere; added to a glTF file's own).
    lights: usize,
    settings: RenderSettings,
    /// The last settings a frame was prepared with: a change the renderer refuses is undone.
    good_settings: RenderSettings,
    heatmap: bool,
    /// The sphere scene's camera turns as bevy's does (and as `tilelight view`'s).
    turning: bool,
    turn_frame: u64,
    /// Camera yaw and pitch added by dragging, radians.
    drag: (f64, f64),
    frame: u64,
    /// The lists are sized from an estimate before the next frame (a new scene, light
    /// count, size or tile size): without it the first frames after a jump to many
    /// lights overflow, which on SwiftShader costs about 30 s at 100,000 lights.
    reserve: bool,
    info: Option<FrameInfo>,
    last_timed: u64,
    gpu_ms: Vec<f64>,
    passes: Option<tilelight::PassTimes>,
    /// When each frame's GPU work was done (performance.now(), ms), from
    /// `on_submitted_work_done`: their spacing is the frame time a GPU-bound page
    /// gets, timestamps or not.
    done: Arc<Mutex<Vec<f64>>>,
    /// Frames submitted, and frames whose work was done: a page that submits more than
    /// [`IN_FLIGHT`] ahead of its GPU only grows the queue (and the latency).
    submitted: u64,
    finished: Arc<AtomicU64>,
    notes: Vec<String>,
}

#[wasm_bindgen]
impl App {
    /// Opens WebGPU on `canvas` (its current width and height) and shows the lab.
    pub async fn create(canvas: web_sys::HtmlCanvasElement) -> Result<App, JsError> {
        // wasm32 aborts on a panic (catch_unwind catches nothing there): say what it was
        // in the console before the module traps and the page stops.
        std::panic::set_hook(Box::new(|info| web_sys::console::error_1(&format!("tilelight: {info}").into())));
        let (width, height) = (canvas.width().max(1), canvas.height().max(1));
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::BROWSER_WEBGPU;
        let instance = wgpu::Instance::new(desc);
        let surface = instance.create_surface(wgpu::SurfaceTarget::Canvas(canvas)).map_err(js)?;
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: Some(&surface),
                apply_limit_buckets: false,
            })
            .await
            .map_err(|e| {
                js(format!(
                    "this browser gives no WebGPU adapter ({e}). Chrome/Chromium 113+ has WebGPU; headless \
                     Chromium needs --enable-unsafe-webgpu (and --use-webgpu-adapter=swiftshader without a GPU)"
                ))
            })?;
        let (device, queue) = tilelight::open_device(&adapter).await.map_err(js)?;
        let caps = surface.get_capabilities(&adapter);
        let format = *caps.formats.first().ok_or_else(|| js("the canvas offers no format"))?;
        let view_format = format.add_srgb_suffix();
        let alpha_mode = if caps.alpha_modes.contains(&wgpu::CompositeAlphaMode::Opaque) {
            wgpu::CompositeAlphaMode::Opaque
        } else {
            caps.alpha_modes[0]
        };
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width,
            height,
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode,
            view_formats: if view_format == format { vec![] } else { vec![view_format] },
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&device, &config);
        let settings = RenderSettings::default();
        let renderer = Renderer::new(&device, &queue, settings).map_err(js)?;
        let mut app = App {
            surface,
            device,
            queue,
            config,
            view_format,
            adapter: tilelight::low_level::gpu::context::describe(&adapter.get_info()),
            renderer,
            source: Source::Lab,
            scene: builtin::lab(),
            base_camera: builtin::lab().camera,
            lights: 1024,
            settings,
            good_settings: settings,
            heatmap: false,
            turning: false,
            turn_frame: 0,
            drag: (0.0, 0.0),
            frame: 0,
            reserve: true,
            info: None,
            last_timed: 0,
            gpu_ms: Vec::new(),
            passes: None,
            done: Default::default(),
            submitted: 0,
            finished: Default::default(),
            notes: Vec::new(),
        };
        app.rebuild()?;
        Ok(app)
    }

    /// Shows `lab`, `stress` or `sphere` with `lights` point lights (the lab has its own
    /// eight). The camera goes back to the scene's own.
    pub fn set_scene(&mut self, name: &str, lights: u32) -> Result<(), JsError> {
        let source = match name {
            "lab" => Source::Lab,
            "stress" => Source::Stress,
            "sphere" => Source::Sphere,
            other => return Err(js(format!("unknown scene {other:?} (lab, stress, sphere)"))),
        };
        let source = std::mem::replace(&mut self.source, source);
        let count = std::mem::replace(&mut self.lights, lights as usize);
        if let Err(e) = self.rebuild() {
            self.source = source;
            self.lights = count;
            return Err(e);
        }
        self.drag = (0.0, 0.0);
        self.turn_frame = 0;
        Ok(())
    }

    /// Changes the point and spot lights of stress, sphere or a glTF file (lights scattered
    /// in its bounds, as `tilelight render FILE --add-lights N`); the camera stays.
    pub fn set_lights(&mut self, lights: u32) -> Result<(), JsError> {
        let count = std::mem::replace(&mut self.lights, lights as usize);
        self.rebuild().inspect_err(|_| self.lights = count)
    }

    /// Loads glTF or GLB bytes the user dropped; returns the loader's notes and warnings,
    /// one per line. Nothing changes when the file is refused.
    pub fn load_gltf(&mut self, bytes: &[u8], name: &str) -> Result<String, JsError> {
        let options = gltf::LoadOptions {
            aspect: self.config.width as f64 / self.config.height.max(1) as f64,
            max_texture_size: self.device.limits().max_texture_dimension_2d,
            ..Default::default()
        };
        let loaded = gltf::load_slice(bytes, None, name, &options).map_err(js)?;
        let previous = std::mem::replace(
            &mut self.source,
            Source::Gltf { name: name.to_string(), scene: Box::new(loaded.scene), bounds: loaded.bounds },
        );
        let count = std::mem::replace(&mut self.lights, 0);
        if let Err(e) = self.rebuild() {
            self.source = previous;
            self.lights = count;
            self.rebuild()?;
            return Err(e);
        }
        self.drag = (0.0, 0.0);
        let lines: Vec<String> = loaded.notes.iter().chain(&loaded.warnings).cloned().collect();
        Ok(lines.join("\n"))
    }

    /// The adapter's name as the page's `GPUAdapterInfo` gives it (wgpu reads only its
    /// description, which browsers leave empty).
    pub fn set_adapter_name(&mut self, name: &str) {
        if !name.is_empty() {
            self.adapter = format!("{name} (WebGPU)");
        }
    }

    /// Tiled lists (`true`) or every light at every pixel.
    pub fn set_tiled(&mut self, tiled: bool) {
        self.settings.lighting = if tiled { LightingMode::Tiled } else { LightingMode::BruteForce };
    }

    /// Fine tile side: 8, 16 or 32 pixels.
    pub fn set_tile_size(&mut self, size: u32) -> Result<(), JsError> {
        if !TILE_SIZES.contains(&size) {
            return Err(js(format!("tile size {size}: 8, 16 or 32")));
        }
        self.settings.tile_size = size;
        self.reserve = true;
        Ok(())
    }

    /// `depth-mask`, `clusters`, `auto` or `tiles`.
    pub fn set_culling(&mut self, name: &str) -> Result<(), JsError> {
        self.settings.culling = match name {
            "depth-mask" => Culling::DepthMask,
            "clusters" => Culling::Clusters,
            "auto" => Culling::Auto,
            "tiles" => Culling::Tiles,
            other => return Err(js(format!("culling {other:?}: depth-mask, clusters, auto or tiles"))),
        };
        self.reserve = true;
        Ok(())
    }

    /// The overlay of list lengths per tile (`tilelight view`'s M key).
    pub fn set_heatmap(&mut self, on: bool) {
        self.heatmap = on;
    }

    /// Turns the sphere scene's camera as bevy's `many_lights` does.
    pub fn set_turning(&mut self, on: bool) {
        self.turning = on;
    }

    /// Turns the camera by a drag of (`dx`, `dy`) pixels: about the point it looks at
    /// for lab, stress and glTF files, about the eye inside the sphere.
    pub fn drag(&mut self, dx: f64, dy: f64) {
        let k = std::f64::consts::PI / self.config.height.max(1) as f64;
        self.drag.0 -= dx * k;
        self.drag.1 = (self.drag.1 - dy * k).clamp(-1.4, 1.4);
    }

    /// The canvas was resized (device pixels).
    pub fn resize(&mut self, width: u32, height: u32) {
        if width > 0 && height > 0 && (width, height) != (self.config.width, self.config.height) {
            self.config.width = width;
            self.config.height = height;
            self.surface.configure(&self.device, &self.config);
            self.reserve = true;
        }
    }

    /// Renders and presents one frame (call it from `requestAnimationFrame`); `false`
    /// when it drew nothing because the GPU is [`IN_FLIGHT`] frames behind.
    pub fn frame(&mut self) -> Result<bool, JsError> {
        if self.submitted >= self.finished.load(Ordering::Relaxed) + IN_FLIGHT {
            return Ok(false);
        }
        let texture = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            // Lost or outdated: configure again and draw the next frame.
            _ => {
                self.surface.configure(&self.device, &self.config);
                return Ok(false);
            }
        };
        if self.turning && matches!(self.source, Source::Sphere) {
            self.turn_frame += 1;
        }
        self.scene.camera = self.camera();
        let view = texture
            .texture
            .create_view(&wgpu::TextureViewDescriptor { format: Some(self.view_format), ..Default::default() });
        let target = RenderTarget { format: self.view_format, ..RenderTarget::from_view(&view) };
        self.renderer.settings = self.settings;
        if std::mem::take(&mut self.reserve) {
            self.renderer.reserve_lists_for(&self.scene, &target);
        }
        if let Err(e) = self.renderer.prepare(&self.scene, &target) {
            // A change the renderer refuses (a size clusters cannot bin): said, and undone.
            if self.settings == self.good_settings {
                return Err(js(e));
            }
            self.notes.push(format!("{e}: back to the previous settings"));
            self.settings = self.good_settings;
            self.renderer.settings = self.settings;
            self.renderer.prepare(&self.scene, &target).map_err(js)?;
        }
        self.good_settings = self.settings;
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("page frame") });
        let info = self.renderer.encode(&mut encoder, &target).map_err(js)?;
        if self.heatmap {
            self.renderer.encode_heatmap(&mut encoder, &target).map_err(js)?;
        }
        self.queue.submit([encoder.finish()]);
        self.submitted += 1;
        let (done, finished) = (self.done.clone(), self.finished.clone());
        self.queue.on_submitted_work_done(move || {
            finished.fetch_add(1, Ordering::Relaxed);
            let now = web_sys::window().and_then(|w| w.performance()).map_or(0.0, |p| p.now());
            let mut d = done.lock().unwrap_or_else(|e| e.into_inner());
            d.push(now);
            if d.len() > TIMED_FRAMES + 1 {
                d.remove(0);
            }
        });
        self.queue.present(texture);
        self.frame += 1;
        self.info = Some(info);
        if let Some((frame, t)) = self.renderer.pass_times().filter(|&(f, _)| f > self.last_timed) {
            self.last_timed = frame;
            self.gpu_ms.push(t.total_ms());
            if self.gpu_ms.len() > TIMED_FRAMES {
                self.gpu_ms.remove(0);
            }
            self.passes = Some(t);
        }
        Ok(true)
    }

    /// What the page shows beside the canvas, as JSON: adapter, scene, lights, lists,
    /// the median GPU time of the last frames (where the browser offers timestamps).
    pub fn status(&mut self) -> String {
        let mut gpu = self.gpu_ms.clone();
        gpu.sort_by(f64::total_cmp);
        let median = (!gpu.is_empty()).then(|| gpu[gpu.len() / 2]);
        let done = self.done.lock().unwrap_or_else(|e| e.into_inner());
        let mut spacing: Vec<f64> = done.windows(2).map(|w| w[1] - w[0]).collect();
        spacing.sort_by(f64::total_cmp);
        let frame_ms = (!spacing.is_empty()).then(|| spacing[spacing.len() / 2]);
        drop(done);
        let info = self.info.as_ref();
        let local = self.scene.lights.iter().filter(|l| !matches!(l.kind, LightKind::Directional { .. })).count();
        let lists = info.map(|i| match (self.settings.lighting, i.grid) {
            (LightingMode::Tiled, Some(_)) => {
                format!("{} culling, {}-px tiles", i.culling.name(), self.settings.tile_size)
            }
            (LightingMode::Tiled, None) => "no point/spot lights to bin".to_string(),
            (LightingMode::BruteForce, _) => "brute force".to_string(),
        });
        let passes = self.passes.map(|t| {
            serde_json::json!({
                "gbuffer": t.gbuffer_ms, "bounds": t.bounds_ms, "binning": t.binning_ms,
                "lighting": t.lighting_ms, "layers": t.layers_ms, "output": t.output_ms,
            })
        });
        serde_json::json!({
            "adapter": self.adapter,
            "timestamps": self.renderer.has_timestamps(),
            "scene": self.scene_name(),
            "lights": local,
            "directional": self.scene.lights.len() - local,
            "width": self.config.width,
            "height": self.config.height,
            "frame": self.frame,
            "lists": lists,
            "gpu_ms": median,
            "frame_ms": frame_ms,
            "frames_timed": spacing.len(),
            "passes": passes,
            "notes": std::mem::take(&mut self.notes),
        })
        .to_string()
    }
}

impl App {
    fn scene_name(&self) -> String {
        match &self.source {
            Source::Lab => "lab".into(),
            Source::Stress => "stress".into(),
            Source::Sphere => "sphere".into(),
            Source::Gltf { name, .. } => name.clone(),
        }
    }

    /// The scene as `tilelight render` builds it, and loaded into the renderer.
    fn rebuild(&mut self) -> Result<(), JsError> {
        let n = self.lights;
        let scene = match &self.source {
            Source::Lab => builtin::lab(),
            Source::Stress => {
                builtin::stress(StressParams { lights: n, seed: SEED, radius: 3.0, ..Default::default() })
            }
            Source::Sphere => builtin::sphere_lights(SphereParams { lights: n, seed: SEED, ..Default::default() }),
            Source::Gltf { scene, bounds, .. } => {
                let mut s = (**scene).clone();
                if let (Some(b), true) = (bounds, n > 0) {
                    builtin::scatter_lights(&mut s, *b, n, SEED);
                }
                s
            }
        };
        self.renderer.load_scene(&scene).map_err(js)?;
        self.base_camera = scene.camera;
        self.scene = scene;
        self.reserve = true;
        Ok(())
    }

    /// The scene's camera turned by the drag (and the sphere's by its turn).
    fn camera(&self) -> tilelight::Camera {
        let base = match &self.source {
            Source::Sphere => builtin::sphere_camera(self.turn_frame),
            _ => self.base_camera,
        };
        let (yaw, pitch) = self.drag;
        if yaw == 0.0 && pitch == 0.0 {
            return base;
        }
        let mut c = base;
        c.view = None;
        let forward = (c.target - c.eye).normalize_or_zero();
        let right = forward.cross(c.up).normalize_or_zero();
        let turn = DQuat::from_axis_angle(c.up.normalize_or_zero(), yaw) * DQuat::from_axis_angle(right, pitch);
        match &self.source {
            // Inside the sphere the eye stays and the view turns.
            Source::Sphere => c.target = c.eye + turn * (c.target - c.eye),
            _ => c.eye = c.target + turn * (c.eye - c.target),
        }
        c.up = turn * c.up;
        c
    }
}
