//! Render settings: what a frame is computed with, apart from the scene.

use crate::shader::SpecularModel;
use crate::tonemap::Tonemap;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Exposure in stops: the HDR image is multiplied by 2^EV before tonemapping.
    pub exposure_ev: f64,
    pub tonemap: Tonemap,
    pub specular: SpecularModel,
    /// Compile the lighting pass with every light kind in, whatever the scene
    /// holds (the reference the specialized pipelines are checked against).
    pub general_pipeline: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            exposure_ev: 0.0,
            tonemap: Tonemap::Aces,
            specular: SpecularModel::BlinnPhong,
            general_pipeline: false,
        }
    }
}
