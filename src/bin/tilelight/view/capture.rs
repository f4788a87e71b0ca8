//! Screenshots: the presented texture copied into a buffer in the frame's own
//! encoder (before `present`), read back once that frame is done, written as a
//! PNG with the camera beside it (`NAME.json`, what `render --camera-file` reads).

use std::path::Path;

use anyhow::{Context, Result};
use winit::raw_window_handle::{HasWindowHandle, RawWindowHandle};

use tilelight::scene::Camera;

pub struct Shot {
    buffer: wgpu::Buffer,
    width: u32,
    height: u32,
    padded_row: u32,
    bgra: bool,
}

/// Records the copy of `texture` (a COPY_SRC swapchain texture) into a readback buffer.
pub fn copy(device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) -> Shot {
    let (width, height) = (texture.width(), texture.height());
    let padded_row = (width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("screenshot readback"),
        size: padded_row as u64 * height as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded_row),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    let bgra = matches!(texture.format(), wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb);
    Shot { buffer, width, height, padded_row, bgra }
}

impl Shot {
    /// Waits for the frame (submitted) and returns its pixels as RGBA.
    pub fn read(&self, device: &wgpu::Device) -> Result<image::RgbaImage> {
        let (tx, rx) = std::sync::mpsc::channel();
        self.buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        device.poll(wgpu::PollType::wait_indefinitely()).context("waiting for the screenshot's frame")?;
        rx.recv().context("the screenshot's mapping")?.context("mapping the screenshot")?;
        let view = self.buffer.get_mapped_range(..).context("reading the screenshot")?;
        let mut img = image::RgbaImage::new(self.width, self.height);
        for (y, row) in view.chunks_exact(self.padded_row as usize).enumerate() {
            for x in 0..self.width as usize {
                let p = &row[4 * x..4 * x + 4];
                let rgba = if self.bgra { [p[2], p[1], p[0], 255] } else { [p[0], p[1], p[2], 255] };
                img.put_pixel(x as u32, y as u32, image::Rgba(rgba));
            }
        }
        drop(view);
        self.buffer.unmap();
        Ok(img)
    }
}

/// Writes `path` (PNG) and its camera as `path` with the extension `.json`.
pub fn write(path: &Path, img: &image::RgbaImage, camera: &Camera) -> Result<()> {
    tilelight::export::write_png(path, img)?;
    crate::camera_file::write(&path.with_extension("json"), camera, img.width(), img.height())
}

/// The window's X11 id, for a test that grabs it from the X server.
pub fn x_window(window: &winit::window::Window) -> Option<u64> {
    match window.window_handle().ok()?.as_raw() {
        RawWindowHandle::Xlib(h) => Some(h.window),
        RawWindowHandle::Xcb(h) => Some(h.window.get() as u64),
        _ => None,
    }
}

/// Whether screenshots can read `format` as 4 bytes of 8-bit channels.
pub fn eight_bit(format: wgpu::TextureFormat) -> bool {
    use wgpu::TextureFormat as F;
    matches!(format, F::Rgba8Unorm | F::Rgba8UnormSrgb | F::Bgra8Unorm | F::Bgra8UnormSrgb)
}
