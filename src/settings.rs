//! Render settings: what a frame is computed with, apart from the scene.

use crate::binning::{LightingMode, DEFAULT_CUTOFF, TILE_SIZES};
use crate::error::{Error, Result};
use crate::shader::SpecularModel;
use crate::tonemap::Tonemap;

/// The exposure range, in stops: 2^100 ≈ 1.3e30 keeps 2^EV finite in f32.
pub const MAX_EXPOSURE_EV: f64 = 100.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Exposure in stops: the HDR image is multiplied by 2^EV before tonemapping.
    pub exposure_ev: f64,
    pub tonemap: Tonemap,
    pub specular: SpecularModel,
    /// Compile the lighting pass with every light kind in, whatever the scene
    /// holds (the reference the specialized pipelines are checked against).
    pub general_pipeline: bool,
    /// Tiled (binned lists) or brute-force lighting.
    pub lighting: LightingMode,
    /// Fine tile side in pixels: 8, 16 or 32.
    pub tile_size: u32,
    /// The cutoff ε of the influence radius (DESIGN.md): a light is binned
    /// only where its largest channel, attenuated, exceeds ε. 0 = no cutoff
    /// (the tiled image then equals brute force). Each light cut at a pixel
    /// adds at most ε · max(K_a + K_d + K_s) to that pixel's error.
    pub cutoff: f64,
    /// Lower the largest list buffer below the device's storage-binding limit
    /// (bytes), e.g. to make a test split the lights into batches.
    pub max_list_bytes: Option<u64>,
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
            cutoff: DEFAULT_CUTOFF,
            max_list_bytes: None,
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
        if self.max_list_bytes.is_some_and(|b| b < 4096) {
            return bad("max_list_bytes", "must be at least 4096".into());
        }
        Ok(())
    }
}
