//! Copies textures and buffers back to the CPU (blocking): for tests, dumps
//! and PNGs; the frame loop only maps the few bytes of binning totals.

use crate::error::{Error, Result};

/// Reads the whole of mip 0 of a 2D texture; rows tightly packed.
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    bytes_per_pixel: u32,
) -> Result<Vec<u8>> {
    read_texture_region(device, queue, texture, bytes_per_pixel, [texture.width(), texture.height()])
}

/// Reads the top-left `size` pixels of mip 0 of a 2D texture (the part of
/// the renderer's images, made with headroom, that a frame used); rows tightly packed.
pub fn read_texture_region(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    bytes_per_pixel: u32,
    size: [u32; 2],
) -> Result<Vec<u8>> {
    let [w, h] = size;
    let unpadded = w * bytes_per_pixel;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let padded = unpadded.div_ceil(align) * align;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("tilelight readback"),
        size: padded as u64 * h as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder =
        device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("tilelight readback") });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    queue.submit([encoder.finish()]);
    let data = map_read(device, &buffer)?;
    let mut out = Vec::with_capacity((unpadded * h) as usize);
    for row in data.chunks(padded as usize) {
        out.extend_from_slice(&row[..unpadded as usize]);
    }
    Ok(out)
}

/// Blocks until the device's submitted work is done. A browser page cannot block
/// (the map callbacks run on its event loop, after the call returns): there it is
/// `Error::Unsupported`, and a page uses the readbacks that do not wait.
pub fn wait_for_gpu(device: &wgpu::Device) -> Result<()> {
    #[cfg(target_arch = "wasm32")]
    {
        let _ = device;
        Err(Error::Unsupported(
            "waiting for the GPU: a browser page cannot block; use the readbacks that do not wait \
             (Renderer::list_totals, pass_times, layer_totals)"
                .into(),
        ))
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        device.poll(wgpu::PollType::wait_indefinitely()).map(|_| ()).map_err(|e| Error::Readback(e.to_string()))
    }
}

/// Maps a MAP_READ buffer, waits, and copies its contents out.
pub fn map_read(device: &wgpu::Device, buffer: &wgpu::Buffer) -> Result<Vec<u8>> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    wait_for_gpu(device)?;
    rx.recv().map_err(|e| Error::Readback(e.to_string()))?.map_err(|e| Error::Readback(e.to_string()))?;
    let data = {
        let view = buffer.get_mapped_range(..).map_err(|e| Error::Readback(e.to_string()))?;
        view.to_vec()
    };
    buffer.unmap();
    Ok(data)
}

/// Copies the first `size` bytes of a COPY_SRC buffer back (blocking).
pub fn read_buffer(device: &wgpu::Device, queue: &wgpu::Queue, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
    read_buffer_range(device, queue, buffer, 0, size.next_multiple_of(4).max(4).min(buffer.size()))
}

/// Copies `size` bytes at `offset` of a COPY_SRC buffer back (blocking).
pub fn read_buffer_range(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    buffer: &wgpu::Buffer,
    offset: u64,
    size: u64,
) -> Result<Vec<u8>> {
    let size = size.next_multiple_of(4).max(4);
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("tilelight buffer readback"),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder =
        device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("tilelight buffer readback") });
    encoder.copy_buffer_to_buffer(buffer, offset, &staging, 0, size);
    queue.submit([encoder.finish()]);
    map_read(device, &staging)
}

/// A readback buffer's place in its round trip, shared with the callback that
/// `map_buffer_on_submit` runs: free, taken (pending: a frame copies into it, its
/// mapping asked for at the host's submit), or mapped and ready to read. What the
/// list totals (`renderer::totals`) and the pass times (`gpu::timer`) ride on back
/// from the GPU without waiting. A mapping that failed frees the buffer.
#[derive(Clone, Debug, Default)]
pub struct MapState(std::sync::Arc<std::sync::atomic::AtomicU8>);

const MAP_FREE: u8 = 0;
const MAP_PENDING: u8 = 1;
const MAP_READY: u8 = 2;
const MAP_FAILED: u8 = 3;

impl MapState {
    fn get(&self) -> u8 {
        self.0.load(std::sync::atomic::Ordering::Acquire)
    }

    fn set(&self, v: u8) {
        self.0.store(v, std::sync::atomic::Ordering::Release);
    }

    pub fn is_free(&self) -> bool {
        self.get() == MAP_FREE
    }

    pub fn is_pending(&self) -> bool {
        self.get() == MAP_PENDING
    }

    pub fn is_ready(&self) -> bool {
        self.get() == MAP_READY
    }

    /// Taken by a frame: not free until its mapping comes back (a frame whose encoder is
    /// dropped unsubmitted leaves it pending; its owner replaces such buffers).
    pub fn take(&self) {
        self.set(MAP_PENDING);
    }

    /// Maps `..size` of `buffer` once `encoder`'s submission is done.
    pub fn map_on_submit(&self, encoder: &wgpu::CommandEncoder, buffer: &wgpu::Buffer, size: u64) {
        let state = self.clone();
        encoder.map_buffer_on_submit(buffer, wgpu::MapMode::Read, ..size, move |r| {
            state.set(if r.is_ok() { MAP_READY } else { MAP_FAILED });
        });
    }

    /// The first `size` bytes of `buffer` once its mapping has come back (the buffer is
    /// unmapped and free again); None while it is free or pending, or when the mapping
    /// failed (the buffer is free again then too).
    pub fn take_mapped(&self, buffer: &wgpu::Buffer, size: u64) -> Option<Vec<u8>> {
        match self.get() {
            MAP_READY => {
                let bytes = buffer.slice(..size).get_mapped_range().ok().map(|v| v.to_vec());
                buffer.unmap();
                self.set(MAP_FREE);
                bytes
            }
            MAP_FAILED => {
                self.set(MAP_FREE);
                None
            }
            _ => None,
        }
    }
}
