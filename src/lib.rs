//! tilelight: a deferred renderer on wgpu with the seed lecture's lighting model
//! (ambient, diffuse and specular per RGB channel; Blinn-Phong; attenuated
//! point lights; soft-edged spot lights; directional lights).
//!
//! A frame is a G-buffer raster pass, a lighting compute pass and an output
//! raster pass into the host's view (see [`passes`]). The brute-force lighting
//! pass (every light at every pixel) is the ground truth on the GPU; the
//! f64 CPU model in [`reference`] is the reference for accuracy.
//!
//! Use it as an engine module with your own device ([`Renderer`]), or
//! headless through [`gpu::context::GpuContext`] and [`headless::Offscreen`].
//! Scenes come from [`builtin`] or from glTF 2.0 files ([`gltf::load`]).

pub mod accuracy;
#[cfg(feature = "cli")]
pub mod bench;
pub mod binning;
pub mod builtin;
mod clock;
pub mod error;
pub mod export;
pub mod frame;
pub mod geometry;
pub mod gltf;
pub mod gpu;
pub mod headless;
pub mod heatmap;
pub mod images;
pub mod passes;
pub mod probe;
pub mod raytrace;
pub mod reference;
pub mod renderer;
pub mod scene;
pub mod settings;
pub mod shader;
pub mod texture;
pub mod tonemap;
pub mod view_lights;

pub use binning::{LightingMode, TileGrid, TileLists};
pub use error::{Error, Result, SceneError};
pub use gpu::context::{optional_features, required_features, required_limits, AdapterRequest, GpuContext};
pub use gpu::target::check_target_size;
pub use renderer::{
    FrameInfo, FrameTiming, GBufferImage, HdrImage, ListTotals, PassTimes, RenderTarget, Renderer, RendererStats,
};
pub use scene::{Attenuation, Camera, Instance, Light, LightKind, Material, Mesh, Projection, Scene};
pub use settings::RenderSettings;
pub use shader::{LightingKey, SpecularModel};
pub use tonemap::Tonemap;
