//! The smallest windowed host: a winit window with a wgpu surface, tilelight
//! recorded into each frame's encoder (`prepare` + `encode` into the swapchain's
//! view), submit, present; the camera circles the lab. Nothing waits for the
//! GPU. `tilelight view` is the full viewer; this is what an engine copies.
//!
//!     cargo run --release --example window [-- --frames N]

use std::sync::Arc;

use anyhow::Result;
use glam::DVec3;
use tilelight::{builtin, AdapterRequest, GpuContext, RenderSettings, RenderTarget, Renderer, Scene};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

struct Live {
    window: Arc<Window>,
    ctx: GpuContext,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
}

struct App {
    scene: Scene,
    live: Option<Live>,
    frame: u64,
    frames: Option<u64>,
    error: Option<anyhow::Error>,
}

impl App {
    fn start(&self, el: &ActiveEventLoop) -> Result<Live> {
        let window = Arc::new(el.create_window(Window::default_attributes().with_title("tilelight window"))?);
        let ctx = GpuContext::new(&AdapterRequest::from_env())?;
        let surface = ctx.instance.create_surface(window.clone())?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&ctx.adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| anyhow::anyhow!("the adapter cannot present to this window"))?;
        // An sRGB format where offered: tilelight's output pass encodes into it.
        let caps = surface.get_capabilities(&ctx.adapter);
        config.format = caps.formats.iter().copied().find(|f| f.is_srgb()).unwrap_or(config.format);
        surface.configure(&ctx.device, &config);
        let mut renderer = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default())?;
        renderer.load_scene(&self.scene)?;
        Ok(Live { window, ctx, surface, config, renderer })
    }

    fn redraw(&mut self, el: &ActiveEventLoop) -> Result<()> {
        let Some(l) = self.live.as_mut() else { return Ok(()) };
        let texture = match l.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            // Resized or lost: configure again and draw the next frame.
            _ => {
                l.surface.configure(&l.ctx.device, &l.config);
                return Ok(());
            }
        };
        self.frame += 1;
        let angle = self.frame as f64 * 0.02;
        self.scene.camera.eye = DVec3::new(6.0 * angle.sin(), 3.0, 6.0 * angle.cos());
        let view = texture.texture.create_view(&Default::default());
        let target = RenderTarget::from_view(&view);
        l.renderer.prepare(&self.scene, &target)?;
        let mut encoder = l.ctx.device.create_command_encoder(&Default::default());
        l.renderer.encode(&mut encoder, &target)?;
        // … the host's own passes would go here, into the same encoder …
        l.ctx.queue.submit([encoder.finish()]);
        l.window.pre_present_notify();
        l.ctx.queue.present(texture);
        if self.frames.is_some_and(|n| self.frame >= n) {
            println!("{} frames presented", self.frame);
            el.exit();
        }
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.live.is_none() {
            match self.start(el) {
                Ok(l) => self.live = Some(l),
                Err(e) => {
                    self.error = Some(e);
                    el.exit();
                }
            }
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => {
                if let Some(l) = self.live.as_mut() {
                    (l.config.width, l.config.height) = (size.width, size.height);
                    l.surface.configure(&l.ctx.device, &l.config);
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(el) {
                    self.error = Some(e);
                    el.exit();
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        if let Some(l) = &self.live {
            l.window.request_redraw();
        }
    }
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let frames = args.iter().position(|a| a == "--frames").and_then(|i| args.get(i + 1)?.parse().ok());
    let mut app = App { scene: builtin::lab(), live: None, frame: 0, frames, error: None };
    EventLoop::new()?.run_app(&mut app)?;
    app.error.map_or(Ok(()), Err)
}
