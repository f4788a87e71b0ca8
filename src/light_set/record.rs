//! What the GPU keeps of one light between frames: the camera-independent
//! part of its shading and culling records ([`GpuWorldLight`]) and its
//! precise part (position, direction, radii), which the light transform
//! (shaders/light_transform.wgsl) turns into view space every frame.
//!
//! Why the GPU's records never drop a light of the f64 exact set:
//! - **F64** (adapters with SHADER_F64): the shader repeats the f64 CPU
//!   arithmetic in its order (`ViewLight::from_light`, `binning::radius::
//!   gpu_radius`), so the radius is the CPU's r(1 + ε) + (|c| + r)ε rounded
//!   up — the argument of binning/radius.rs holds as it is. Where a device
//!   fuses a multiply and an add, a position moves by an f64 ulp (2⁻⁵³ of
//!   |c|), far inside the 2⁻²⁰·|c| the radius already carries for the f32
//!   rounding of the centre.
//! - **f32 pairs**: the centre is (hi − eye_hi) + (lo − eye_lo) rotated in
//!   f32: a few ulp of |c| (each subtraction of close pairs is exact, the
//!   rotation three roundings, 2⁻²⁴ each, and the rotation's own rounding),
//!   against the 2⁻²⁰·|c| the f64 path has for one rounding; the shader
//!   doubles the distance term (2⁻¹⁹·|c|) and rounds the sum up, so the
//!   inflation still exceeds every rounding with room. The cone axis is the
//!   f32 rotation of an f32 unit vector, within 1e-6 rad of the f64 axis,
//!   and the cone is widened by at least 1e-5 rad (`cull_cone`).

use glam::{DMat3, DMat4, DVec3};

use crate::binning::radius::{cull_cone, gpu_radius_part, influence_radius};
use crate::gpu::types::{GpuWorldLight, LIGHT_NONE, LIGHT_POINT, LIGHT_SPOT};
use crate::scene::{Light, LightKind};
use crate::view_lights::ViewLight;

/// Bytes of a light's precise part, in either form.
pub const PRECISE_BYTES: usize = 64;
/// The f64 form keeps the view matrix's 16 values ahead of the lights.
pub const CAMERA_BYTES: usize = 128;

/// How the light transform computes view space (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TransformPrecision {
    /// f64 on the GPU (needs `wgpu::Features::SHADER_F64`).
    F64,
    /// Positions as f32 pairs, the camera subtracted in that form.
    F32Pairs,
}

/// A light's two GPU parts.
#[derive(Clone, Copy, Debug)]
pub struct Record {
    pub world: GpuWorldLight,
    pub precise: [u8; PRECISE_BYTES],
}

/// The record of an empty slot: the transform makes it a light that adds +0
/// to every pixel and that binning never lists.
pub fn empty(slot: u32) -> Record {
    Record { world: GpuWorldLight { kind: LIGHT_NONE, slot, ..Default::default() }, precise: [0; PRECISE_BYTES] }
}

/// The high and low f32 parts of an f64: hi + lo is within 2⁻⁴⁸ of x relative.
fn split(x: f64) -> (f32, f32) {
    let hi = x as f32;
    (hi, (x - hi as f64) as f32)
}

/// Light `source` (switched on, point or spot) as the GPU keeps it at `slot`.
pub fn record(l: &Light, source: u32, slot: u32, cutoff: f64, precision: TransformPrecision) -> Record {
    // The view-space model at the identity camera: what of it the camera does not move.
    let v = ViewLight::from_light(source as usize, l, &DMat4::IDENTITY, &DMat3::IDENTITY);
    let g = v.to_gpu();
    let (position, direction, spot) = match &l.kind {
        LightKind::Point { position, .. } => (*position, DVec3::ZERO, false),
        LightKind::Spot { position, direction, .. } => (*position, -*direction, true),
        LightKind::Directional { .. } => return empty(slot),
    };
    let r = influence_radius(&v, cutoff);
    let ambient = if spot { r.ambient } else { 0.0 };
    let (cull_cos_outer, cull_sin_outer) = cull_cone(spot, v.cos_outer);
    let world = GpuWorldLight {
        ambient: g.ambient,
        c0: g.c0,
        diffuse: g.diffuse,
        c1: g.c1,
        specular: g.specular,
        c2: g.c2,
        cos_inner: g.cos_inner,
        cos_outer: g.cos_outer,
        inv_range: g.inv_range,
        kind: if spot { LIGHT_SPOT } else { LIGHT_POINT },
        cull_cos_outer,
        cull_sin_outer,
        source,
        slot,
    };
    let mut precise = [0u8; PRECISE_BYTES];
    match precision {
        TransformPrecision::F64 => {
            let words = [position.x, position.y, position.z, direction.x, direction.y, direction.z, r.radius, ambient];
            precise.copy_from_slice(bytemuck::cast_slice(&words));
        }
        TransformPrecision::F32Pairs => {
            let (x, y, z) = (split(position.x), split(position.y), split(position.z));
            let d = if spot { direction.normalize().as_vec3() } else { glam::Vec3::ZERO };
            let words: [f32; 16] = [
                x.0,
                y.0,
                z.0,
                gpu_radius_part(r.radius),
                x.1,
                y.1,
                z.1,
                if spot { gpu_radius_part(ambient) } else { 0.0 },
                d.x,
                d.y,
                d.z,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ];
            precise.copy_from_slice(bytemuck::cast_slice(&words));
        }
    }
    Record { world, precise }
}

/// Patches `r` (a point or spot light's record) with the light's new
/// position: the rest of a record does not depend on where the light is.
pub fn move_to(r: &mut Record, position: DVec3, precision: TransformPrecision) {
    match precision {
        TransformPrecision::F64 => {
            r.precise[..24].copy_from_slice(bytemuck::cast_slice(&position.to_array()));
        }
        TransformPrecision::F32Pairs => {
            let (x, y, z) = (split(position.x), split(position.y), split(position.z));
            r.precise[..12].copy_from_slice(bytemuck::cast_slice(&[x.0, y.0, z.0]));
            r.precise[16..28].copy_from_slice(bytemuck::cast_slice(&[x.1, y.1, z.1]));
        }
    }
}

/// The camera as the f64 form's first 128 bytes: the view matrix, column by column.
pub fn camera_f64(view: &DMat4) -> [u8; CAMERA_BYTES] {
    let mut out = [0u8; CAMERA_BYTES];
    out.copy_from_slice(bytemuck::cast_slice(&view.to_cols_array()));
    out
}

/// The camera in the f32 form: the rotation's rows rounded, the eye as f32 pairs.
pub fn camera_f32(view: &DMat4) -> ([[f32; 4]; 3], [f32; 3], [f32; 3]) {
    let rot = DMat3::from_mat4(*view);
    let row = |r: usize| [rot.x_axis[r] as f32, rot.y_axis[r] as f32, rot.z_axis[r] as f32, 0.0];
    // The eye: view⁻¹ applied to the origin (exact enough: the view matrix is orthonormal to 1e-5).
    let eye = view.inverse().w_axis.truncate();
    let (x, y, z) = (split(eye.x), split(eye.y), split(eye.z));
    ([row(0), row(1), row(2)], [x.0, y.0, z.0], [x.1, y.1, z.1])
}

/// The culling record the transform writes for an empty place (binning never lists it).
pub fn empty_cull() -> crate::gpu::types::GpuCullLight {
    crate::gpu::types::GpuCullLight {
        center: [0.0; 3],
        radius: -1.0,
        axis: [0.0; 3],
        ambient_radius: -1.0,
        cos_outer: 0.0,
        sin_outer: 0.0,
        kind: LIGHT_POINT,
        _pad0: 0,
    }
}
