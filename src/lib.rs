//! tilelight: a deferred renderer on wgpu with the seed lecture's lighting
//! model (ambient, diffuse and specular per RGB channel; Blinn-Phong;
//! attenuated point lights; soft-edged spot lights; directional lights),
//! built to light a scene with a million point and spot lights.
//!
//! # The frame
//!
//! [`Renderer::prepare`] validates the scene and writes the frame's uploads
//! (view-space lights, instances, materials) into staging memory;
//! [`Renderer::encode`] records the frame into the host's command encoder:
//!
//! 1. the **G-buffer** raster pass (view-space position, normal, material);
//! 2. **binning** (compute): each screen tile's depth bounds, then every point
//!    and spot light tested against coarse tiles and then the fine tiles
//!    inside them, and the per-tile light lists laid out by a prefix sum —
//!    exact: a light is in a tile's list if and only if it can reach a
//!    covered pixel of the tile above the cutoff;
//! 3. the **lighting** compute pass: every pixel sums the directional lights
//!    and its tile's list into a linear HDR image (in batches of at most
//!    448,000 lights);
//! 4. the **output** raster pass into the host's view (exposure, tonemap,
//!    sRGB).
//!
//! Nothing waits for the GPU: uploads go through staging rings mapped again
//! on submit, and the list totals come back a frame late. Each pass has a
//! slow twin that tests hold it to: brute-force lighting on the GPU, binning
//! on the CPU, and the model in f64 ([`low_level::reference`]).
//!
//! # Where to start
//!
//! A host with its own device uses [`Renderer`] (see `examples/host.rs` and
//! `docs/engine.md`); without a window, [`GpuContext`] and
//! [`headless::Offscreen`] give a device and a target. Scenes come from
//! [`builtin`] or from glTF 2.0 files ([`gltf::load`]); [`RenderSettings`]
//! holds every accuracy switch. What is not re-exported here lives in
//! [`low_level`], whose API may change between any two versions.
//!
//! ```no_run
//! # fn main() -> tilelight::Result<()> {
//! use tilelight::{builtin, headless::Offscreen, AdapterRequest, GpuContext, RenderSettings, Renderer};
//!
//! let gpu = GpuContext::new(&AdapterRequest::default())?;
//! let scene = builtin::lab();
//! let target = Offscreen::new(&gpu.device, 640, 360, wgpu::TextureFormat::Rgba8UnormSrgb);
//! let mut renderer = Renderer::new(&gpu.device, &gpu.queue, RenderSettings::default())?;
//! renderer.load_scene(&scene)?;
//! renderer.render(&scene, &target.target())?;
//! let image = target.read_rgba8(&gpu.device, &gpu.queue)?; // 640×360 sRGB pixels
//! # let _ = image;
//! # Ok(())
//! # }
//! ```
#![warn(missing_docs)]

pub mod builtin;
mod clock;
pub mod error;
pub mod export;
pub mod gltf;
#[cfg(feature = "golden")]
pub mod golden;
pub mod headless;
pub mod images;
pub mod light_set;
pub mod low_level;
pub mod renderer;
pub mod scene;
pub mod settings;
// The tile grid sits below both binning and the GPU buffers that hold its lists.
mod tile_grid;
pub mod tonemap;

// The low-level modules by their short paths, inside the crate only.
#[cfg(feature = "cli")]
use low_level::bench;
use low_level::{binning, frame, geometry, gpu, passes, reference, shader, texture, view_lights};

pub use binning::{Culling, LightingMode, SliceTable, TileGrid, TileLists};
pub use error::{Error, Result, SceneError};
pub use gpu::context::{
    open_device, optional_features, required_features, required_limits, AdapterRequest, GpuContext,
};
pub use gpu::target::check_target_size;
pub use gpu::types::GpuLightRecord;
pub use light_set::gpu::{GpuLightReport, SkipReason, GPU_LIGHT_HEADER_BYTES, GPU_LIGHT_RECORD_BYTES, GPU_LIGHT_WGSL};
pub use light_set::{LightHandle, LightSet};
pub use renderer::{
    light_lists_wgsl, FrameInfo, FrameTiming, GBufferImage, HdrImage, LayerTotals, ListTotals, PassTimes, RenderTarget,
    Renderer, RendererStats,
};
pub use scene::{Attenuation, Camera, DepthConvention, Instance, Light, LightKind, Material, Mesh, Projection, Scene};
pub use settings::RenderSettings;
pub use shader::{LightingKey, SpecularModel};
pub use tonemap::Tonemap;

/// The README's code blocks, compiled as doctests so the embedding example stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

/// docs/engine.md's host loop (jitter, two eyes, depth, a host pass), compiled likewise.
#[cfg(doctest)]
#[doc = include_str!("../docs/engine.md")]
struct EngineDocDoctests;

/// docs/ci.md's golden test, compiled likewise.
#[cfg(all(doctest, feature = "golden"))]
#[doc = include_str!("../docs/ci.md")]
struct CiDocDoctests;
