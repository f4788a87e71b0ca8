//! Render settings: what a frame is computed with, apart from the scene.

use crate::binning::{Culling, LightingMode, DEFAULT_CUTOFF, TILE_SIZES};
use crate::error::{Error, Result};
use crate::shader::SpecularModel;
use crate::tonemap::Tonemap;

/// The exposure range, in stops: 2^100 ≈ 1.3e30 keeps 2^EV finite in f32.
pub const MAX_EXPOSURE_EV: f64 = 100.0;

/// What a frame is computed with, apart from the scene: the output, the
/// accuracy switches (each priced in ACCURACY.md) and the binning's knobs.
/// The default is the exact model, tiled, 16-pixel tiles, ACES at 0 EV.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Exposure in stops: the HDR image is multiplied by 2^EV before tonemapping.
    pub exposure_ev: f64,
    /// The curve from exposed HDR to the target's [0, 1].
    pub tonemap: Tonemap,
    /// Blinn-Phong (the seed's) or Phong, and their approximations.
    pub specular: SpecularModel,
    /// Compile the lighting pass with every light kind in, whatever the scene
    /// holds (the reference the specialized pipelines are checked against).
    pub general_pipeline: bool,
    /// Tiled (binned lists) or brute-force lighting.
    pub lighting: LightingMode,
    /// Fine tile side in pixels: 8, 16 or 32.
    pub tile_size: u32,
    /// What a tiled frame's lists are built for: tiles bounded by depth, by their
    /// covered pixels (the default), clusters over the whole view volume, or `Auto`
    /// (the depth mask or clusters, chosen each frame from earlier frames' depth spread).
    pub culling: Culling,
    /// The cutoff ε of the influence radius (DESIGN.md): a light is binned
    /// only where its largest channel, attenuated, exceeds ε. 0 = no cutoff
    /// (the tiled image then equals brute force). Each light cut at a pixel
    /// adds at most ε · max(K_a + K_d + K_s) to that pixel's error.
    pub cutoff: f64,
    /// Lower the largest list buffer below the device's storage-binding limit
    /// (bytes), e.g. to make a test split the lights into batches.
    pub max_list_bytes: Option<u64>,
    /// Where V points from: the eye (exact) or infinitely far along the view.
    pub viewer: Viewer,
    /// Per-pixel (deferred) or per-vertex (Gouraud, forward) lighting.
    pub shading: Shading,
    /// The arithmetic of each light's term in the lighting loop.
    pub arithmetic: Arithmetic,
    /// Lower the storage-binding limit the light buffers are bound within
    /// (bytes), e.g. to make a test bind the lights a window at a time.
    pub max_light_bytes: Option<u64>,
    /// The most GPU memory (bytes) a renderer's frames may hold: its light, tile and list
    /// buffers, G-buffer and HDR targets and staging rings (not the scene's meshes and
    /// images). A frame that would grow past it fails with `Error::OutOfMemory`, naming
    /// what would have grown, which is not made; None: no limit (0 is refused).
    pub memory_budget: Option<u64>,
    /// What the G-buffer stores per pixel: f32 position and normal, or depth and an octahedral normal.
    pub gbuffer: GBufferPrecision,
    /// How the GPU turns the lights into view space (see [`LightTransform`]).
    pub light_transform: LightTransform,
}

/// The light transform's arithmetic (shaders/light_transform.wgsl). f64 on
/// the GPU gives the records the f64 CPU path gives, bit for bit where the
/// device does not fuse multiply-adds; f32 pairs ("relative to eye") keep a
/// light far from the origin but near the camera within a few f32 ulps of
/// its view-space position, on every device.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum LightTransform {
    /// f64 where the device has `SHADER_F64`, else f32 pairs.
    #[default]
    Auto,
    /// f32 pairs everywhere (how a device without f64 runs it).
    F32Pairs,
}

/// The view vector V. The seed lists the viewer at infinity among the
/// approximations made "to reduce computation": V is then one constant
/// instead of a normalize per pixel, and highlights on flat surfaces no longer
/// move with the eye (they stretch and shift towards the image's edges).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Viewer {
    /// V = normalize(eye − P) (exact; an orthographic camera always has V = +Z).
    #[default]
    Local,
    /// V = the camera's −forward (+Z in view space) at every point.
    Infinite,
}

/// Where the model is evaluated. Gouraud lights each vertex (every light,
/// brute force, in a forward raster pass) and interpolates the colour: its
/// cost scales with vertices × lights instead of pixels × listed lights, and
/// it loses highlights that fall between vertices and shows Mach bands along
/// the triangle edges (the seed's discussion), so its error depends on the
/// mesh's subdivision.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Shading {
    /// The deferred path: G-buffer, binning, lighting per pixel (exact model).
    #[default]
    PerPixel,
    /// Lighting per vertex, colour interpolated (perspective-correct) by the rasterizer.
    Gouraud,
}

/// The arithmetic of the lighting loop.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Arithmetic {
    /// f32 throughout.
    #[default]
    F32,
    /// f16 for each light's geometry and factors (L, d, N·L, H or R, the
    /// specular base, attenuation, range window, cone), where the adapter has
    /// `SHADER_F16`; the light vector's subtraction, the colours, pow's
    /// exponent (f16 stops at 65504) and the accumulation stay f32, so no
    /// sum and no intensity can overflow f16. A device without SHADER_F16
    /// refuses it with [`Error::Unsupported`].
    #[cfg_attr(
        feature = "cli",
        value(help = "f16 for each light's geometry and factors (needs SHADER_F16); colours and sums stay f32")
    )]
    F16,
}

/// The G-buffer's layout. Compact halves the bytes each pixel writes and the
/// lighting and tile-bounds passes read (16 instead of 32), at the price of a
/// position rebuilt from view-space depth through the pixel's centre (f32
/// rounding of the inverse projection, a few ulps of |P|) and a normal
/// quantized to 16 + 16 bits octahedral (at worst about 6.5·10⁻⁵ rad: half a
/// step of 1/32767 per axis, turned √18 times at the octahedron's face centre). Gouraud shading writes colours, not
/// geometry, into the G-buffer, so it only runs with the full layout.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum GBufferPrecision {
    /// View-space position and normal as f32 xyz (32 bytes a pixel).
    #[default]
    Full,
    /// View-space z (f32) and an octahedral normal (2 × 16-bit snorm), 16 bytes a pixel.
    Compact,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            exposure_ev: 0.0,
            tonemap: Tonemap::Aces,
            specular: SpecularModel::BlinnPhong,
            general_pipeline: false,
            lighting: LightingMode::Tiled,
            tile_size: 16,
            culling: Culling::DepthMask,
            cutoff: DEFAULT_CUTOFF,
            max_list_bytes: None,
            viewer: Viewer::Local,
            shading: Shading::PerPixel,
            arithmetic: Arithmetic::F32,
            max_light_bytes: None,
            memory_budget: None,
            gbuffer: GBufferPrecision::Full,
            light_transform: LightTransform::Auto,
        }
    }
}

impl RenderSettings {
    /// Checks the values a frame cannot be computed with.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, why: String| Err(Error::Settings(format!("`{field}`: {why}")));
        // 2^EV is uploaded as f32; past ±100 stops it would be Inf (and 0 × Inf = NaN) or 0.
        if self.exposure_ev.is_nan() || self.exposure_ev.abs() > MAX_EXPOSURE_EV {
            return bad("exposure_ev", format!("must be within ±{MAX_EXPOSURE_EV} stops, got {}", self.exposure_ev));
        }
        if !TILE_SIZES.contains(&self.tile_size) {
            return bad("tile_size", format!("must be one of {TILE_SIZES:?}, got {}", self.tile_size));
        }
        if !(self.cutoff.is_finite() && self.cutoff >= 0.0) {
            return bad("cutoff", format!("must be finite and ≥ 0, got {}", self.cutoff));
        }
        if self.memory_budget == Some(0) {
            return bad("memory_budget", "0 bytes holds no frame (None is no limit)".into());
        }
        if self.max_list_bytes.is_some_and(|b| b < 4096) {
            return bad("max_list_bytes", "must be at least 4096".into());
        }
        if self.max_light_bytes.is_some_and(|b| b < 4096) {
            return bad("max_light_bytes", "must be at least 4096".into());
        }
        if self.gbuffer == GBufferPrecision::Compact && self.shading == Shading::Gouraud {
            return bad(
                "gbuffer",
                "the compact G-buffer holds geometry for per-pixel lighting; Gouraud shading needs `Full`".into(),
            );
        }
        Ok(())
    }
}
