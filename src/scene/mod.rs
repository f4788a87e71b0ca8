//! Scene model: meshes, Blinn-Phong materials, lights and camera, all in f64 on
//! the CPU (`types`), plus the validation that runs before anything reaches the
//! GPU (`validate`).
//!
//! Units are the scene's own (the built-in scenes use metres). World space is
//! right-handed with +Y up; the camera looks down its own −Z.

// `!(x > 0.0)` is deliberate throughout: it is true for NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod types;
mod validate;

pub use types::*;
pub(crate) use validate::{light_distance_ok, light_too_far};
pub use validate::{MAX_LIGHT_DISTANCE, MAX_PIXEL_SUM};
