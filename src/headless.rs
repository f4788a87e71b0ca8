//! An offscreen target for when there is no host: the CLI and the tests
//! render into it exactly as a host would into its own view.

use crate::error::{Error, Result};
use crate::gpu::readback::read_texture;
use crate::renderer::RenderTarget;

/// A colour texture to render into without a window, and read back.
pub struct Offscreen {
    /// RENDER_ATTACHMENT | COPY_SRC | COPY_DST.
    pub texture: wgpu::Texture,
    /// Its whole view.
    pub view: wgpu::TextureView,
    /// Its format.
    pub format: wgpu::TextureFormat,
}

impl Offscreen {
    /// An offscreen colour target; panics where [`Offscreen::try_new`] fails
    /// (tests and examples with sizes known to fit).
    pub fn new(device: &wgpu::Device, width: u32, height: u32, format: wgpu::TextureFormat) -> Self {
        Self::try_new(device, width, height, format).unwrap_or_else(|e| panic!("Offscreen::new: {e}"))
    }

    /// An offscreen colour target, or [`Error::Target`] for a size the device
    /// cannot hold ([`check_target_size`](crate::gpu::target::check_target_size);
    /// the tile-size part is the renderer's), checked before any texture is made.
    pub fn try_new(device: &wgpu::Device, width: u32, height: u32, format: wgpu::TextureFormat) -> Result<Self> {
        crate::gpu::target::check_target_size(&device.limits(), width, height, &[])?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen target"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            // COPY_DST: a host (or a test) may copy its own pixels into the frame after tilelight's.
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        if let Some(e) = crate::gpu::scope::pop_now(scope) {
            return Err(Error::Target(format!("{width}×{height} {format:?}: {e}")));
        }
        Ok(Offscreen { view: texture.create_view(&Default::default()), texture, format })
    }

    /// The target to hand to [`Renderer::prepare`](crate::Renderer::prepare) or [`render`](crate::Renderer::render).
    pub fn target(&self) -> RenderTarget<'_> {
        RenderTarget { format: self.format, ..RenderTarget::from_view(&self.view) }
    }

    /// Reads the target back as an image (8-bit RGBA or BGRA formats; waits for the GPU).
    pub fn read_rgba8(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<image::RgbaImage> {
        read_rgba8(device, queue, &self.texture)
    }
}

/// Reads any 8-bit RGBA or BGRA colour texture with COPY_SRC back as an RGBA
/// image (BGRA swapped), for hosts and tests with targets of their own. Waits
/// for the GPU.
pub fn read_rgba8(device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture) -> Result<image::RgbaImage> {
    use wgpu::TextureFormat as F;
    let bgra = match texture.format() {
        F::Rgba8Unorm | F::Rgba8UnormSrgb => false,
        F::Bgra8Unorm | F::Bgra8UnormSrgb => true,
        f => return Err(Error::Readback(format!("{f:?} is not an 8-bit RGBA/BGRA format"))),
    };
    let mut bytes = read_texture(device, queue, texture, 4)?;
    if bgra {
        for px in bytes.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    image::RgbaImage::from_raw(texture.width(), texture.height(), bytes)
        .ok_or_else(|| Error::Readback("size mismatch".into()))
}
