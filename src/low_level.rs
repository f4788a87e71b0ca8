//! Everything below the public API: the passes, the GPU plumbing, the CPU
//! mirrors and references the tests hold the passes to, the accuracy and
//! benchmark machinery of the command line.
//!
//! **Unstable.** These modules are public so that the command line, the
//! tests and the benches (which see the crate from outside) can reach them,
//! and so that a curious host can; their API changes whenever the engine
//! needs it to, without notice. Hosts use what the crate root re-exports.
//!
//! Each module opens with what it is for, and its items say why where it is
//! not plain; unlike the public API, not every field carries a doc comment
//! (`missing_docs` is allowed here).

#![allow(missing_docs)]

#[path = "accuracy/mod.rs"]
pub mod accuracy;
#[cfg(feature = "cli")]
#[path = "bench/mod.rs"]
pub mod bench;
#[path = "binning/mod.rs"]
pub mod binning;
#[path = "frame/mod.rs"]
pub mod frame;
#[path = "geometry.rs"]
pub mod geometry;
#[path = "gpu/mod.rs"]
pub mod gpu;
#[path = "heatmap.rs"]
pub mod heatmap;
#[path = "passes/mod.rs"]
pub mod passes;
#[path = "probe.rs"]
pub mod probe;
#[path = "raytrace.rs"]
pub mod raytrace;
#[path = "reference.rs"]
pub mod reference;
#[path = "shader.rs"]
pub mod shader;
#[path = "soak/mod.rs"]
pub mod soak;
#[path = "texture.rs"]
pub mod texture;
#[path = "view_lights.rs"]
pub mod view_lights;
