//! Images → GPU textures at `load_scene`: one sRGB texture per image with its
//! full mip chain, built on the CPU by a 2×2 box filter in linear light (so a
//! minified checker greys out instead of darkening, as filtering in sRGB
//! would), plus the samplers the materials name, made on first use.
//!
//! Also the sRGB transfer functions the G-buffer's packed colour uses on the
//! CPU side (its readers decode exactly what the lighting pass decodes).

use std::collections::HashMap;

use crate::error::{Error, Result};
use crate::scene::{Filter, Image, Sampler, Wrap};

pub const TEXTURE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// sRGB-encoded value in [0, 1] → linear (IEC 61966-2-1).
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear value → sRGB-encoded, clamped to [0, 1].
pub fn linear_to_srgb(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.0031308 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// One 8-bit sRGB code → linear, from a table (exact f64 values; 255 → 1 exactly).
pub fn srgb8_to_linear(code: u8) -> f64 {
    static TABLE: std::sync::OnceLock<[f64; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| srgb_to_linear(i as f64 / 255.0)))[code as usize]
}

/// The lighting pass's decode table: code k → the f32 nearest [`srgb8_to_linear`]`(k)`,
/// as 64 vec4s (WGSL's uniform array stride). A table rather than the shader's
/// `pow`: WGSL allows `pow` an error of tens of ULPs (it inherits exp2's and
/// log2's), and GL's llvmpipe was 5 ULPs off on a vertex-coloured pixel, past the
/// reference bound; a table is the correctly rounded value on every adapter.
pub fn srgb8_table_f32() -> [f32; 256] {
    std::array::from_fn(|i| srgb8_to_linear(i as u8) as f32)
}

/// The number of mip levels of a full chain down to 1×1.
pub fn mip_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// The next mip level: each texel the mean of the (up to) 2×2 texels above it,
/// colour averaged in linear light and re-encoded, alpha averaged as is.
/// Odd sides: the last row or column is folded into its neighbour's texel (so
/// every texel of the level above counts, with weight 1/4, 1/6 or 1/9).
pub fn downsample(width: u32, height: u32, rgba8: &[u8]) -> (u32, u32, Vec<u8>) {
    let (nw, nh) = ((width / 2).max(1), (height / 2).max(1));
    let mut out = vec![0u8; nw as usize * nh as usize * 4];
    // Source rows/columns feeding destination index i: 2i, 2i+1, and 2i+2 for the last one of an odd side.
    let span = |i: u32, n: u32, src: u32| -> std::ops::Range<u32> {
        let lo = 2 * i;
        let hi = if i + 1 == n { src } else { (2 * i + 2).min(src) };
        lo.min(src - 1)..hi.max(lo.min(src - 1) + 1)
    };
    for y in 0..nh {
        for x in 0..nw {
            let mut acc = [0f64; 4];
            let mut n = 0.0;
            for sy in span(y, nh, height) {
                for sx in span(x, nw, width) {
                    let p = &rgba8[((sy * width + sx) * 4) as usize..][..4];
                    for c in 0..3 {
                        acc[c] += srgb8_to_linear(p[c]);
                    }
                    acc[3] += p[3] as f64 / 255.0;
                    n += 1.0;
                }
            }
            let o = &mut out[((y * nw + x) * 4) as usize..][..4];
            for c in 0..3 {
                o[c] = (linear_to_srgb(acc[c] / n) * 255.0).round() as u8;
            }
            o[3] = (acc[3] / n * 255.0).round() as u8;
        }
    }
    (nw, nh, out)
}

/// Every level of the chain, the full-size image first.
pub fn mip_chain(image: &Image) -> Vec<(u32, u32, Vec<u8>)> {
    let mut levels = vec![(image.width, image.height, image.rgba8.as_ref().clone())];
    while let Some((w, h, px)) = levels.last() {
        if *w == 1 && *h == 1 {
            break;
        }
        let next = downsample(*w, *h, px);
        levels.push(next);
    }
    levels
}

/// The scene's images on the GPU, and a white 1×1 texture for materials without one.
pub struct Textures {
    pub views: Vec<wgpu::TextureView>,
    /// (width, height) of each image, to tell whether a scene's images are what was loaded.
    pub sizes: Vec<(u32, u32)>,
    pub white: wgpu::TextureView,
    samplers: HashMap<Sampler, wgpu::Sampler>,
}

fn upload(device: &wgpu::Device, queue: &wgpu::Queue, label: &str, levels: &[(u32, u32, Vec<u8>)]) -> wgpu::Texture {
    let (w, h, _) = levels[0];
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: TEXTURE_FORMAT,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (level, (lw, lh, px)) in levels.iter().enumerate() {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            px,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(lw * 4), rows_per_image: Some(*lh) },
            wgpu::Extent3d { width: *lw, height: *lh, depth_or_array_layers: 1 },
        );
    }
    texture
}

impl Textures {
    /// Uploads every image (already validated as a whole scene). An image larger
    /// than the device's `max_texture_dimension_2d` is an error naming it.
    pub fn upload(device: &wgpu::Device, queue: &wgpu::Queue, images: &[Image]) -> Result<Self> {
        let max = device.limits().max_texture_dimension_2d;
        for (i, img) in images.iter().enumerate() {
            img.validate(i, Some(max)).map_err(|e| Error::Texture(e.to_string()))?;
        }
        let views = images
            .iter()
            .enumerate()
            .map(|(i, img)| {
                upload(device, queue, &format!("image {i} {:?}", img.name), &mip_chain(img))
                    .create_view(&Default::default())
            })
            .collect();
        let white =
            upload(device, queue, "white 1×1 texture", &[(1, 1, vec![255; 4])]).create_view(&Default::default());
        Ok(Textures {
            views,
            sizes: images.iter().map(|i| (i.width, i.height)).collect(),
            white,
            samplers: HashMap::new(),
        })
    }

    /// Whether `images` is what was uploaded (same count and sizes).
    pub fn matches(&self, images: &[Image]) -> bool {
        self.sizes.len() == images.len() && self.sizes.iter().zip(images).all(|(s, i)| *s == (i.width, i.height))
    }

    /// The wgpu sampler for `s`, made on first use.
    pub fn sampler(&mut self, device: &wgpu::Device, s: Sampler) -> &wgpu::Sampler {
        self.samplers.entry(s).or_insert_with(|| device.create_sampler(&sampler_descriptor(&s)))
    }
}

fn address(w: Wrap) -> wgpu::AddressMode {
    match w {
        Wrap::Repeat => wgpu::AddressMode::Repeat,
        Wrap::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        Wrap::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
    }
}

fn filter(f: Filter) -> wgpu::FilterMode {
    match f {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        Filter::Linear => wgpu::FilterMode::Linear,
    }
}

/// glTF's sampler as wgpu's; without mipmapping only level 0 is sampled.
pub fn sampler_descriptor(s: &Sampler) -> wgpu::SamplerDescriptor<'static> {
    wgpu::SamplerDescriptor {
        label: Some("material sampler"),
        address_mode_u: address(s.wrap_u),
        address_mode_v: address(s.wrap_v),
        address_mode_w: wgpu::AddressMode::ClampToEdge,
        mag_filter: filter(s.mag),
        min_filter: filter(s.min),
        mipmap_filter: match s.mipmap {
            Some(Filter::Linear) => wgpu::MipmapFilterMode::Linear,
            _ => wgpu::MipmapFilterMode::Nearest,
        },
        lod_min_clamp: 0.0,
        lod_max_clamp: if s.mipmap.is_some() { 32.0 } else { 0.0 },
        ..Default::default()
    }
}
