//! `tilelight view`: the scene live in a window, as a host of the engine module
//! would run it. Each frame records tilelight into the frame's encoder
//! (`Renderer::prepare` + `encode` into the swapchain's view), draws the
//! overlays after it, submits and presents; nothing waits for the GPU but a
//! screenshot (the explicit request to read pixels back). Frame rate and GPU
//! ms go in the window's title, not on the image: the title needs no text
//! drawn on the GPU, stays readable over any scene, and leaves screenshots the
//! image `render` makes of the same view. The GPU ms are a recent frame's
//! (`Renderer::pass_times`, a frame or more late, never waited for).
//!
//! X11 only (winit's `x11` feature): no Wayland build dependency.

mod camera;
mod capture;
mod keys;
mod overlay;
mod script;

use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use crate::scene::{SceneName, SceneOptions};
use camera::{Controls, Motion};
use keys::Key;
use script::{Command, Step};
use tilelight::low_level::binning::{Culling, LightingMode, TILE_SIZES};
use tilelight::scene::LightKind;
use tilelight::{AdapterRequest, GpuContext, RenderSettings, RenderTarget, Renderer, Scene};

#[derive(clap::Args)]
pub struct ViewArgs {
    #[command(flatten)]
    scene: SceneOptions,
    /// The window's inner width in physical pixels.
    #[arg(long, default_value_t = 960)]
    width: u32,
    /// The window's inner height in physical pixels.
    #[arg(long, default_value_t = 540)]
    height: u32,
    /// Quit after this many frames.
    #[arg(long)]
    frames: Option<u64>,
    /// Write the last presented frame here (PNG) and its camera beside it (same name, .json).
    #[arg(long, requires = "frames")]
    screenshot: Option<PathBuf>,
    /// Inputs by frame number (see `tilelight view --help-script`).
    #[arg(long)]
    script: Option<PathBuf>,
    /// Print the script format and quit.
    #[arg(long)]
    help_script: bool,
    /// Where F12 and a script's screenshots go.
    #[arg(long, default_value = ".")]
    shots: PathBuf,
    /// Wait for the display's vertical sync (off by default: the frame rate is then the renderer's).
    #[arg(long)]
    vsync: bool,
    #[arg(long, value_enum, default_value = "depth-mask")]
    culling: Culling,
    /// Tile side in pixels: 8, 16 or 32.
    #[arg(long, default_value_t = 16)]
    tile: u32,
    /// After each screenshot print `wait PATH window 0xID` and wait for a line on standard
    /// input before going on (a test grabs the X server's pixels meanwhile).
    #[arg(long, hide = true)]
    wait_on_screenshot: bool,
}

pub fn run(request: &AdapterRequest, a: &ViewArgs) -> Result<()> {
    if a.help_script {
        println!("{}", SCRIPT_HELP);
        return Ok(());
    }
    if a.width == 0 || a.height == 0 {
        bail!("--width and --height must be at least 1");
    }
    let script = match &a.script {
        Some(p) => script::read(p)?,
        None => Vec::new(),
    };
    std::fs::create_dir_all(&a.shots).with_context(|| format!("creating {}", a.shots.display()))?;
    let scene = a.scene.load(a.width, a.height)?;
    scene.validate().context("the scene is invalid")?;
    let settings = RenderSettings { culling: a.culling, tile_size: a.tile, ..Default::default() };
    settings.validate().context("bad view options")?;
    let event_loop = EventLoop::new().map_err(|e| {
        anyhow::anyhow!("cannot open the display ({e}): `view` needs an X server (DISPLAY, e.g. Xvfb :1 &)")
    })?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App::new(request.clone(), a, scene, settings, script);
    event_loop.run_app(&mut app).context("the event loop")?;
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    app.summary();
    Ok(())
}

const SCRIPT_HELP: &str = "A script is one command a line, FRAME COMMAND ARGS, frames from 1, # comments:
  1 key plus          a key pressed once (names: plus minus b t c m tab space f12 h escape w a s d q e)
  2 hold w 10         a key held for 10 frames
  3 drag 120 -40      a left-button drag of (dx, dy) pixels
  4 wheel 2           wheel lines (positive: nearer; fly camera: faster)
  5 resize 200 120    the window's inner size in physical pixels
  6 screenshot NAME   NAME.png and NAME.json (its camera) in --shots";

/// Everything made once the window exists.
struct Live {
    window: Arc<Window>,
    ctx: GpuContext,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
    overlay: overlay::Overlay,
    /// Why a screenshot cannot be taken of this surface (None: it can).
    no_capture: Option<String>,
}

struct App {
    request: AdapterRequest,
    options: SceneOptions,
    size: (u32, u32),
    frames: Option<u64>,
    screenshot: Option<PathBuf>,
    shots: PathBuf,
    vsync: bool,
    wait_on_screenshot: bool,
    scene: Scene,
    settings: RenderSettings,
    /// The last settings a frame was prepared with: where a refused change goes back to.
    good_settings: RenderSettings,
    script: Vec<Step>,
    live: Option<Live>,
    controls: Controls,
    /// The sphere scene turns its camera (builtin::sphere_camera) until paused or taken over.
    turning: bool,
    turn_frame: u64,
    frame: u64,
    keys_down: HashSet<Key>,
    /// Script holds: key and the last frame it is held.
    holds: Vec<(Key, u64)>,
    dragging: Option<(f64, f64)>,
    help: bool,
    heatmap: bool,
    shots_taken: u64,
    /// Screenshots to take of the next frame presented.
    pending_shots: Vec<PathBuf>,
    last_tick: Instant,
    fps_since: (Instant, u64),
    fps: f64,
    /// When the last frame was presented, and each later frame's wall time and GPU ms.
    last_presented: Option<Instant>,
    frame_ms: Vec<f64>,
    gpu_ms: Vec<f64>,
    last_timed: u64,
    error: Option<anyhow::Error>,
}

impl App {
    fn new(request: AdapterRequest, a: &ViewArgs, scene: Scene, settings: RenderSettings, script: Vec<Step>) -> App {
        let options = SceneOptions { file: a.scene.file.clone(), ..a.scene };
        let turning = a.scene.file.is_none() && matches!(a.scene.scene, SceneName::Sphere);
        App {
            request,
            controls: Controls::new(&scene.camera),
            turn_frame: a.scene.frame,
            options,
            size: (a.width, a.height),
            frames: a.frames,
            screenshot: a.screenshot.clone(),
            shots: a.shots.clone(),
            vsync: a.vsync,
            wait_on_screenshot: a.wait_on_screenshot,
            scene,
            settings,
            good_settings: settings,
            script,
            live: None,
            turning,
            frame: 0,
            keys_down: HashSet::new(),
            holds: Vec::new(),
            dragging: None,
            help: false,
            heatmap: false,
            shots_taken: 0,
            pending_shots: Vec::new(),
            last_tick: Instant::now(),
            fps_since: (Instant::now(), 0),
            fps: 0.0,
            last_presented: None,
            frame_ms: Vec::new(),
            gpu_ms: Vec::new(),
            last_timed: 0,
            error: None,
        }
    }

    fn fail(&mut self, el: &ActiveEventLoop, e: anyhow::Error) {
        self.error = Some(e);
        el.exit();
    }

    fn start(&mut self, el: &ActiveEventLoop) -> Result<Live> {
        let attrs = Window::default_attributes()
            .with_title("tilelight")
            .with_inner_size(PhysicalSize::new(self.size.0, self.size.1));
        let window = Arc::new(el.create_window(attrs).context("creating the window")?);
        let ctx = GpuContext::new(&self.request)?;
        let surface = ctx.instance.create_surface(window.clone()).context("creating the window's surface")?;
        let caps = surface.get_capabilities(&ctx.adapter);
        if caps.formats.is_empty() {
            bail!("the adapter {} cannot present to this window", ctx.adapter_name());
        }
        // sRGB where offered: the output pass encodes into it as into the PNG's target.
        let format = caps.formats.iter().copied().find(|f| f.is_srgb()).unwrap_or(caps.formats[0]);
        let present_mode = if self.vsync {
            wgpu::PresentMode::AutoVsync
        } else {
            [wgpu::PresentMode::Immediate, wgpu::PresentMode::Mailbox]
                .into_iter()
                .find(|m| caps.present_modes.contains(m))
                .unwrap_or(wgpu::PresentMode::AutoNoVsync)
        };
        // COPY_SRC where offered: a screenshot copies the presented texture itself.
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | (caps.usages & wgpu::TextureUsages::COPY_SRC);
        let inner = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            width: inner.width.max(1),
            height: inner.height.max(1),
            present_mode,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes[0],
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&ctx.device, &config);
        let mut renderer = Renderer::new(&ctx.device, &ctx.queue, self.settings)?;
        renderer.keep_lights = false;
        renderer.load_scene(&self.scene)?;
        let overlay = overlay::Overlay::new(&ctx.device, format);
        println!(
            "tilelight view: {} on {}, {}×{} (scale factor {}), {:?}; H for help",
            scene_name(&self.options),
            ctx.adapter_name(),
            config.width,
            config.height,
            window.scale_factor(),
            present_mode
        );
        let no_capture = if !usage.contains(wgpu::TextureUsages::COPY_SRC) {
            Some(format!("the surface's textures cannot be copied (usages {:?})", caps.usages))
        } else if !capture::eight_bit(format) {
            Some(format!("its format {format:?} is not 8 bits a channel"))
        } else {
            None
        };
        Ok(Live { window, ctx, surface, config, renderer, overlay, no_capture })
    }

    fn reconfigure(&mut self, w: u32, h: u32) {
        if let Some(l) = self.live.as_mut() {
            if w > 0 && h > 0 {
                l.config.width = w;
                l.config.height = h;
                l.surface.configure(&l.ctx.device, &l.config);
            }
        }
    }

    fn press(&mut self, el: &ActiveEventLoop, key: Key) {
        match key {
            Key::More | Key::Fewer => {
                let n = self.scene.lights.iter().filter(|l| !matches!(l.kind, LightKind::Directional { .. })).count();
                let want = if key == Key::More { (n * 2).clamp(1, 1 << 22) } else { (n / 2).max(1) };
                match self.options.lights_at(want) {
                    Some(lights) => {
                        self.options.lights = Some(want);
                        self.scene.lights = lights;
                        println!("{want} point and spot lights");
                    }
                    None => println!("this scene's lights are its own (stress, sphere and colonnade take a count)"),
                }
            }
            Key::Lighting => {
                self.settings.lighting = match self.settings.lighting {
                    LightingMode::Tiled => LightingMode::BruteForce,
                    LightingMode::BruteForce => LightingMode::Tiled,
                };
                println!("lighting: {}", self.settings.lighting.name());
            }
            Key::TileSize => {
                let i = TILE_SIZES.iter().position(|&t| t == self.settings.tile_size).unwrap_or(0);
                self.settings.tile_size = TILE_SIZES[(i + 1) % TILE_SIZES.len()];
                println!("tile size: {}", self.settings.tile_size);
            }
            Key::Culling => {
                let order = [Culling::DepthMask, Culling::Clusters, Culling::Auto, Culling::Tiles];
                let i = order.iter().position(|&c| c == self.settings.culling).unwrap_or(0);
                self.settings.culling = order[(i + 1) % order.len()];
                println!("culling: {}", self.settings.culling.name());
            }
            Key::Heatmap => self.heatmap = !self.heatmap,
            Key::CameraMode => {
                self.turning = false;
                self.controls.toggle_mode();
                println!("camera: {:?}", self.controls.mode);
            }
            Key::Pause => {
                if matches!(self.options.scene, SceneName::Sphere) && self.options.file.is_none() {
                    self.turning = !self.turning;
                    if self.turning {
                        self.controls.follow(&tilelight::builtin::sphere_camera(self.turn_frame));
                    }
                }
            }
            Key::Screenshot => {
                self.shots_taken += 1;
                let name = format!("tilelight-{}", self.shots_taken);
                self.pending_shots.push(self.shots.join(format!("{name}.png")));
            }
            Key::Help => {
                self.help = !self.help;
                if self.help {
                    println!("{}", keys::help_lines().join("\n"));
                }
            }
            Key::Quit => el.exit(),
            Key::Forward | Key::Back | Key::Left | Key::Right | Key::Down | Key::Up => {}
        }
    }
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[v.len() / 2]
}

fn scene_name(o: &SceneOptions) -> String {
    match &o.file {
        Some(p) => p.display().to_string(),
        None => match o.scene {
            SceneName::Lab => "lab".into(),
            SceneName::Stress => "stress".into(),
            SceneName::Sphere => "sphere".into(),
            SceneName::Colonnade => "colonnade".into(),
        },
    }
}

impl App {
    /// What the run measured: frames per second from presented frame to presented
    /// frame (the first frame's compile left out), and the GPU ms that came back.
    fn summary(&self) {
        if self.frame_ms.is_empty() {
            return;
        }
        let ms = median(&self.frame_ms);
        println!(
            "{} frames: median {ms:.1} ms from one presented frame to the next ({:.2} fps), median GPU {:.1} ms ({} frames timed)",
            self.frame,
            1e3 / ms,
            median(&self.gpu_ms),
            self.gpu_ms.len()
        );
    }

    /// This frame's script steps, applied as the keys and mouse would be.
    fn run_script(&mut self, el: &ActiveEventLoop) {
        while self.script.first().is_some_and(|s| s.frame <= self.frame) {
            let step = self.script.remove(0);
            match step.command {
                Command::Key(k) if k.held() => self.holds.push((k, self.frame)),
                Command::Key(k) => self.press(el, k),
                Command::Hold(k, n) if k.held() => self.holds.push((k, self.frame + n - 1)),
                Command::Hold(k, _) => self.press(el, k),
                Command::Drag(dx, dy) => self.drag(dx, dy),
                Command::Wheel(lines) => self.wheel(lines),
                Command::Resize(w, h) => {
                    if let Some(l) = &self.live {
                        let _ = l.window.request_inner_size(PhysicalSize::new(w, h));
                    }
                }
                Command::Screenshot(name) => self.pending_shots.push(self.shots.join(format!("{name}.png"))),
            }
        }
    }

    fn drag(&mut self, dx: f64, dy: f64) {
        self.turning = false;
        self.controls.drag(dx, dy);
    }

    fn wheel(&mut self, lines: f64) {
        self.turning = false;
        self.controls.wheel(lines);
    }

    fn motion(&self) -> Motion {
        let held =
            |k: Key| self.keys_down.contains(&k) || self.holds.iter().any(|&(h, until)| h == k && until >= self.frame);
        let axis = |plus: Key, minus: Key| held(plus) as i32 as f64 - held(minus) as i32 as f64;
        Motion {
            forward: axis(Key::Forward, Key::Back),
            right: axis(Key::Right, Key::Left),
            up: axis(Key::Up, Key::Down),
        }
    }

    /// One frame: script, camera, render into the swapchain, overlays, present.
    fn redraw(&mut self, el: &ActiveEventLoop) -> Result<()> {
        // The swapchain texture first: a frame that cannot be drawn (resized, lost) is not
        // counted, so its script steps, flight and turn happen on the frame that is.
        let Some(l) = self.live.as_mut() else { return Ok(()) };
        let mut reconfigure = false;
        let texture = match l.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) => t,
            wgpu::CurrentSurfaceTexture::Suboptimal(t) => {
                // Presented as it is; configured again at the window's size after the present.
                reconfigure = true;
                t
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => return Ok(()),
            wgpu::CurrentSurfaceTexture::Outdated => {
                let size = l.window.inner_size();
                l.config.width = size.width.max(1);
                l.config.height = size.height.max(1);
                l.surface.configure(&l.ctx.device, &l.config);
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Lost => {
                // A new surface on the same window.
                l.surface = l.ctx.instance.create_surface(l.window.clone()).context("recreating the surface")?;
                l.surface.configure(&l.ctx.device, &l.config);
                println!("the surface was lost: made again");
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Validation => bail!("the surface failed validation"),
        };
        self.frame += 1;
        self.run_script(el);
        // A scripted run moves by frames (1/30 s each), a person's by the clock.
        let now = Instant::now();
        let dt = if self.script.is_empty() && self.holds.is_empty() {
            now.duration_since(self.last_tick).as_secs_f64().min(0.25)
        } else {
            1.0 / 30.0
        };
        self.last_tick = now;
        let m = self.motion();
        if m != Motion::default() {
            self.turning = false;
        }
        self.controls.fly(m, dt);
        self.holds.retain(|&(_, until)| until > self.frame);
        if self.turning {
            self.turn_frame += 1;
            let c = tilelight::builtin::sphere_camera(self.turn_frame);
            self.controls.follow(&c);
        }
        self.scene.camera = self.controls.camera();
        let last = self.frames.is_some_and(|n| self.frame >= n);
        if last {
            if let Some(p) = &self.screenshot {
                self.pending_shots.push(p.clone());
            }
        }
        let Some(l) = self.live.as_mut() else { return Ok(()) };
        if !self.pending_shots.is_empty() {
            if let Some(why) = &l.no_capture {
                bail!("cannot take a screenshot of this window: {why}");
            }
        }
        let view = texture.texture.create_view(&wgpu::TextureViewDescriptor::default());
        let (w, h) = (texture.texture.width(), texture.texture.height());
        let target = RenderTarget::from_view(&view);
        if l.renderer.settings != self.settings {
            l.renderer.settings = self.settings;
        }
        if let Err(e) = l.renderer.prepare(&self.scene, &target) {
            // A key's change the renderer refuses (a size clusters cannot bin, a budget):
            // said, and undone, rather than the end of the session.
            if self.settings == self.good_settings {
                return Err(e.into());
            }
            println!("{e}: back to the previous settings");
            self.settings = self.good_settings;
            l.renderer.settings = self.settings;
            l.renderer.prepare(&self.scene, &target)?;
        }
        self.good_settings = self.settings;
        let mut encoder =
            l.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("view frame") });
        let info = l.renderer.encode(&mut encoder, &target)?;
        if self.heatmap {
            l.renderer.encode_heatmap(&mut encoder, &target)?;
        }
        if self.help {
            l.overlay.draw(&l.ctx.device, &l.ctx.queue, &mut encoder, &view, (w, h), &keys::help_lines());
        }
        let shots = std::mem::take(&mut self.pending_shots);
        let copy = (!shots.is_empty()).then(|| capture::copy(&l.ctx.device, &mut encoder, &texture.texture));
        l.ctx.queue.submit([encoder.finish()]);
        if let Some(copy) = copy {
            // The one wait of the viewer: the host asked for the pixels.
            let png = copy.read(&l.ctx.device)?;
            for path in &shots {
                capture::write(path, &png, &self.scene.camera)?;
                println!(
                    "screenshot {} ({w}×{h}, frame {}, {} culling)",
                    path.display(),
                    self.frame,
                    info.culling.name()
                );
            }
        }
        l.window.pre_present_notify();
        l.ctx.queue.present(texture);
        if reconfigure {
            let size = l.window.inner_size();
            l.config.width = size.width.max(1);
            l.config.height = size.height.max(1);
            l.surface.configure(&l.ctx.device, &l.config);
        }
        if self.wait_on_screenshot && !shots.is_empty() {
            use std::io::BufRead;
            // One line printed and one read per screenshot, so a test's answers stay in step.
            for path in &shots {
                println!("wait {} window 0x{:x}", path.display(), capture::x_window(&l.window).unwrap_or(0));
                let mut line = String::new();
                std::io::stdin().lock().read_line(&mut line).context("waiting on standard input")?;
            }
        }
        let now = Instant::now();
        if let Some(t) = self.last_presented.replace(now) {
            self.frame_ms.push(now.duration_since(t).as_secs_f64() * 1e3);
        }
        self.update_title(&info);
        if last {
            el.exit();
        }
        Ok(())
    }

    fn update_title(&mut self, info: &tilelight::FrameInfo) {
        let Some(l) = self.live.as_mut() else { return };
        let times = l.renderer.pass_times();
        if let Some((frame, t)) = times.filter(|&(f, _)| f > self.last_timed) {
            self.last_timed = frame;
            self.gpu_ms.push(t.total_ms());
        }
        let (since, frames) = self.fps_since;
        let secs = since.elapsed().as_secs_f64();
        if secs >= 1.0 || self.frame <= 2 {
            self.fps = (self.frame - frames) as f64 / secs.max(1e-9);
            self.fps_since = (Instant::now(), self.frame);
        } else if !self.frame.is_multiple_of(4) {
            return;
        }
        let gpu = match times {
            Some((_, t)) => format!(
                "GPU {:.1} ms (bounds {:.1}, binning {:.1}, lighting {:.1})",
                t.total_ms(),
                t.bounds_ms,
                t.binning_ms,
                t.lighting_ms
            ),
            None => "GPU ms: no timestamps".into(),
        };
        let lists = match info.lighting {
            LightingMode::Tiled => format!("{} tile {}", info.culling.name(), self.settings.tile_size),
            LightingMode::BruteForce => "brute force".into(),
        };
        l.window.set_title(&format!(
            "tilelight — {} — {:.1} fps — {gpu} — {} lights — {lists} — H: help",
            scene_name(&self.options),
            self.fps,
            info.local_lights + info.directional_lights,
        ));
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.live.is_some() {
            return;
        }
        match self.start(el) {
            Ok(l) => {
                l.window.request_redraw();
                self.live = Some(l);
                self.last_tick = Instant::now();
                self.fps_since = (Instant::now(), 0);
            }
            Err(e) => self.fail(el, e),
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => el.exit(),
            // Keys released while another window had the focus never come back: none stays held.
            WindowEvent::Focused(false) => self.keys_down.clear(),
            WindowEvent::Resized(size) => self.reconfigure(size.width, size.height),
            WindowEvent::ScaleFactorChanged { scale_factor, .. } => {
                // The Resized that follows gives the new physical size; the image is rendered at it.
                println!("scale factor {scale_factor}");
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let Some(key) = Key::from_winit(event.physical_key) else { return };
                match event.state {
                    ElementState::Pressed if key.held() => {
                        self.keys_down.insert(key);
                    }
                    ElementState::Pressed if !event.repeat => self.press(el, key),
                    ElementState::Released => {
                        self.keys_down.remove(&key);
                    }
                    _ => {}
                }
            }
            WindowEvent::MouseInput { state, button: MouseButton::Left, .. } => {
                self.dragging = (state == ElementState::Pressed).then_some((f64::NAN, f64::NAN));
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let Some((x, y)) = self.dragging {
                    if x.is_finite() {
                        self.drag(position.x - x, position.y - y);
                    }
                    self.dragging = Some((position.x, position.y));
                }
            }
            WindowEvent::MouseWheel { delta, .. } => match delta {
                MouseScrollDelta::LineDelta(_, y) => self.wheel(y as f64),
                MouseScrollDelta::PixelDelta(p) => self.wheel(p.y / 40.0),
            },
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(el) {
                    self.fail(el, e);
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _el: &ActiveEventLoop) {
        if let Some(l) = &self.live {
            l.window.request_redraw();
        }
    }
}
