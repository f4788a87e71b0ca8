//! What the renderer's readbacks hand back: the linear HDR image and the
//! G-buffer as the lighting pass read it, with the exact (f64) decode of the
//! compact layout that the f64 reference, the binning mirror and the dump use.
//! It lives below the renderer so those modules need not import it.

use crate::gpu::types::BACKGROUND;

/// Linear HDR RGBA f32, row-major from the top-left.
#[derive(Clone, Debug)]
pub struct HdrImage {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// width × height pixels, alpha 1.
    pub pixels: Vec<[f32; 4]>,
}

/// The G-buffer as the lighting pass read it.
#[derive(Clone, Debug)]
pub struct GBufferImage {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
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

/// What rebuilds a compact pixel's position: the projection's x and y scales
/// and offsets as the GPU had them (NDC = scale·u + offset, u = x/−z or x).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompactDecode {
    /// `proj[0][0]` and `proj[1][1]` as f32.
    pub proj_scale: [f32; 2],
    /// −`proj[2][0..2]` (perspective) or `proj[3][0..2]` (orthographic) as f32.
    pub proj_offset: [f32; 2],
    /// An orthographic projection (x and y do not scale with depth).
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
    /// The material index at pixel `i`, or `None` where no geometry covers it.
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
        let u = |ndc: f64, k: usize| (ndc - c.proj_offset[k] as f64) / c.proj_scale[k] as f64;
        glam::DVec3::new(u(ndc_x, 0) * depth, u(ndc_y, 1) * depth, z)
    }

    /// How far the GPU's f32 decode of pixel i may be from [`Self::position_f64`]
    /// (absolute, view units) and [`Self::normal_f64`] (radians): 0 for the full layout.
    pub fn decode_error(&self, i: usize) -> (f64, f64) {
        let Some(c) = self.compact else { return (0.0, 0.0) };
        let u = f32::EPSILON as f64 / 2.0;
        let p = self.position_f64(i);
        let depth = if c.ortho { 1.0 } else { p.z.abs() };
        let inv_scale = (1.0 / c.proj_scale[0] as f64).max(1.0 / c.proj_scale[1] as f64);
        // |NDC − offset| ≤ 1 + |offset|: an off-centre projection's larger u.
        let reach = 1.0 + c.proj_offset.iter().fold(0.0f64, |a, o| a.max(o.abs() as f64));
        let p_err = COMPACT_POSITION_ROUNDINGS * u * (depth * reach * inv_scale + p.x.abs() + p.y.abs());
        (p_err, COMPACT_NORMAL_ROUNDINGS * u)
    }

    /// The pixel's colour c (linear RGB, its sRGB bytes decoded exactly in f64;
    /// the lighting pass's table holds the nearest f32; white in an untextured frame).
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
