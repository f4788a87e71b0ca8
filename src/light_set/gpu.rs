//! Lights written on the GPU by a host's own compute shader (particles, a
//! simulation): the record layout, the rules the GPU validates them by, and
//! the report of what it skipped, which comes back without a wait.
//!
//! The renderer owns one buffer ([`Renderer::enable_gpu_lights`](crate::Renderer::enable_gpu_lights)):
//! a 16-byte header whose first word is the count N, then `capacity` records
//! of [`GpuLightRecord`] (96 bytes; WGSL in [`GPU_LIGHT_WGSL`]). Each frame a
//! compute pass (shaders/gpu_lights.wgsl) reads N on the GPU and turns record
//! i into the world-space record of place `cpu_places + i`, after the CPU
//! light set's places: the lights are shaded and listed in that order, the
//! CPU's first. Everything sized by the light count (the tile grid, the coarse
//! masks, batches, the lighting's loops, the keys) is planned for the
//! capacity, so N is never read on the CPU; the places past N are empty
//! (they add +0 and are never binned).
//!
//! A record breaking a rule is skipped (an empty place) and counted under the
//! first rule it breaks, in [`SkipReason`]'s order; intensities above the cap
//! (see [`intensity_cap`]) are lowered to it and counted. [`classify`] is the
//! rules' CPU twin.

use glam::{DVec3, Vec3};

use crate::gpu::types::{GpuLightRecord, LIGHT_POINT, LIGHT_SPOT};
use crate::scene::{Attenuation, Light, LightKind, MAX_LIGHT_DISTANCE, MAX_PIXEL_SUM};

/// The WGSL declarations of the record and the buffer, for a host's shader.
pub const GPU_LIGHT_WGSL: &str = include_str!("../../shaders/shared/gpu_light_record.wgsl");
/// Bytes before the first record: the count and three unused words.
pub const GPU_LIGHT_HEADER_BYTES: u64 = 16;
/// Bytes of one record.
pub const GPU_LIGHT_RECORD_BYTES: u64 = std::mem::size_of::<GpuLightRecord>() as u64;
/// Words of the report the validation pass counts into.
pub(crate) const REPORT_WORDS: usize = 16;

/// Why a GPU-written record was skipped: the rules, in the order they are checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SkipReason {
    /// NaN or ±Inf in any float field.
    NonFinite,
    /// `kind` is not 0 (off), 1 (point) or 2 (spot).
    Kind,
    /// An intensity channel or an attenuation coefficient below 0 (by the sign bit: −0 is 0).
    Negative,
    /// `range` below 0, or above 0 and below f32's smallest normal (1/R would be infinite).
    Range,
    /// A spot's direction has its largest component outside [2⁻⁶⁰, 2⁶⁰] (so |d|² is a normal f32).
    Direction,
    /// A spot's cone is not 0 ≤ cos_outer ≤ cos_inner ≤ 1.
    Cone,
    /// More than [`MAX_LIGHT_DISTANCE`] from the camera (in f32): the shaders square view-space
    /// distances. Within a few ulp of the limit devices may disagree (their square roots differ).
    Far,
}

impl SkipReason {
    /// Every rule, in the order they are checked (and counted in [`GpuLightReport::skipped`]).
    pub const ALL: [SkipReason; 7] = [
        SkipReason::NonFinite,
        SkipReason::Kind,
        SkipReason::Negative,
        SkipReason::Range,
        SkipReason::Direction,
        SkipReason::Cone,
        SkipReason::Far,
    ];

    /// The report word counting it (shaders/gpu_lights.wgsl's R_*).
    fn word(self) -> usize {
        3 + self as usize
    }
}

/// What the validation pass made of one frame's GPU-written records.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpuLightReport {
    /// The frame ([`FrameInfo::frame`](crate::FrameInfo::frame)) it belongs to.
    pub frame: u64,
    /// The count N the host wrote (may exceed the capacity: the rest are ignored).
    pub count: u32,
    /// The buffer's capacity that frame.
    pub capacity: u32,
    /// Records shaded.
    pub lit: u32,
    /// Records of kind 0.
    pub off: u32,
    /// Records skipped, per rule in [`SkipReason::ALL`]'s order.
    pub skipped: [u32; 7],
    /// Records shaded with an intensity lowered to the cap.
    pub capped: u32,
    /// The cap that frame: the largest intensity channel a record kept ([`intensity_cap`]).
    pub cap: f32,
}

impl GpuLightReport {
    pub(crate) fn from_words(frame: u64, capacity: u32, w: &[u32]) -> Self {
        let mut skipped = [0; 7];
        for (k, r) in SkipReason::ALL.iter().enumerate() {
            skipped[k] = w[r.word()];
        }
        GpuLightReport {
            frame,
            count: w[0],
            capacity,
            lit: w[1],
            off: w[2],
            skipped,
            capped: w[10],
            cap: f32::from_bits(w[11]),
        }
    }

    /// Records skipped for `reason`.
    pub fn skipped_for(&self, reason: SkipReason) -> u32 {
        self.skipped[reason as usize]
    }

    /// Records skipped in all.
    pub fn skipped_total(&self) -> u32 {
        self.skipped.iter().sum()
    }
}

fn finite3(v: [f32; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Below 0 by the sign bit (−0 is 0), as the GPU decides it.
fn negative(x: f32) -> bool {
    x.is_sign_negative() && x.to_bits() & 0x7fff_ffff != 0
}

fn negative3(v: [f32; 3]) -> bool {
    v.iter().any(|&x| negative(x))
}

fn magnitude(x: f32) -> u32 {
    x.to_bits() & 0x7fff_ffff
}

/// The CPU twin of the GPU's rules (shaders/gpu_lights.wgsl's `classify`):
/// the first rule `r` breaks, for a camera at `eye`. A record of kind 0 is
/// off and not checked (Ok). Every rule but [`SkipReason::Far`] is decided
/// on the bits, so every device agrees with it.
pub fn classify(r: &GpuLightRecord, eye: DVec3) -> Result<(), SkipReason> {
    if r.kind == 0 {
        return Ok(());
    }
    let floats = [r.range, r.c0, r.c1, r.c2, r.cos_inner, r.cos_outer];
    if ![r.position, r.direction, r.ambient, r.diffuse, r.specular].iter().all(|v| finite3(*v))
        || !floats.iter().all(|x| x.is_finite())
    {
        return Err(SkipReason::NonFinite);
    }
    if r.kind != LIGHT_POINT && r.kind != LIGHT_SPOT {
        return Err(SkipReason::Kind);
    }
    if negative3(r.ambient)
        || negative3(r.diffuse)
        || negative3(r.specular)
        || negative(r.c0)
        || negative(r.c1)
        || negative(r.c2)
    {
        return Err(SkipReason::Negative);
    }
    let range = magnitude(r.range);
    if negative(r.range) || (range != 0 && range < 0x0080_0000) {
        return Err(SkipReason::Range);
    }
    if r.kind == LIGHT_SPOT {
        // The largest component within [2⁻⁶⁰, 2⁶⁰]: |d|² is then a normal f32.
        let m = r.direction.iter().map(|&x| magnitude(x)).max().unwrap_or(0);
        if !(2f32.powi(-60).to_bits()..=2f32.powi(60).to_bits()).contains(&m) {
            return Err(SkipReason::Direction);
        }
        let (inner, outer) = (magnitude(r.cos_inner), magnitude(r.cos_outer));
        if negative(r.cos_outer) || negative(r.cos_inner) || inner < outer || inner > 1f32.to_bits() {
            return Err(SkipReason::Cone);
        }
    }
    let (hi, lo) = (eye.as_vec3(), (eye - eye.as_vec3().as_dvec3()).as_vec3());
    let rel = (Vec3::from(r.position) - hi) - lo;
    let far = MAX_LIGHT_DISTANCE as f32;
    if rel.abs().max_element() > far || rel.length() > far {
        return Err(SkipReason::Far);
    }
    Ok(())
}

/// The largest intensity channel a GPU-written light keeps: what the CPU's
/// lights leave of the pixel-sum budget ([`MAX_PIXEL_SUM`]), shared by the
/// capacity, over the largest material coefficients K_a + K_d + K_s, rounded
/// down. So even `capacity` lights at the cap, with the CPU's, sum to at most
/// the budget at any pixel.
pub fn intensity_cap(cpu_bound: f64, capacity: u32, k: [f64; 3]) -> f32 {
    let ksum = k[0] + k[1] + k[2];
    let budget = (MAX_PIXEL_SUM - cpu_bound).max(0.0);
    if ksum <= 0.0 || capacity == 0 {
        return f32::MAX;
    }
    let cap = budget / capacity as f64 / ksum;
    if cap >= f32::MAX as f64 {
        return f32::MAX;
    }
    let f = cap as f32;
    if f as f64 > cap {
        f.next_down()
    } else {
        f
    }
}

/// The cutoff as the f32 validation rounds it: down, so a light it calls below the cutoff is.
pub(crate) fn cutoff_down(cutoff: f64) -> f32 {
    let f = cutoff as f32;
    if f as f64 > cutoff {
        f.next_down()
    } else {
        f
    }
}

/// The scene light that record `r` stands for (None: off or skipped by
/// [`classify`] at `eye`), the cap applied: what the CPU path gives the same
/// frame with. A cone's angles are the cosines' arccosines (their cosines
/// round back to the record's f32 cosines).
pub fn record_light(r: &GpuLightRecord, name: &str, eye: DVec3, cap: f32) -> Option<Light> {
    if r.kind == 0 || classify(r, eye).is_err() {
        return None;
    }
    let rgb = |v: [f32; 3]| Vec3::from(v).min(Vec3::splat(cap)).as_dvec3();
    let position = Vec3::from(r.position).as_dvec3();
    let attenuation = Attenuation { c0: r.c0 as f64, c1: r.c1 as f64, c2: r.c2 as f64 };
    let range = (r.range != 0.0).then_some(r.range as f64);
    let kind = if r.kind == LIGHT_SPOT {
        LightKind::Spot {
            position,
            direction: Vec3::from(r.direction).as_dvec3(),
            attenuation,
            range,
            inner: (r.cos_inner as f64).acos(),
            outer: (r.cos_outer as f64).acos(),
        }
    } else {
        LightKind::Point { position, attenuation, range }
    };
    Some(Light {
        name: name.into(),
        kind,
        ambient: rgb(r.ambient),
        diffuse: rgb(r.diffuse),
        specular: rgb(r.specular),
        on: true,
    })
}

/// The record of a scene point or spot light (None for a directional light):
/// the host's side of [`record_light`].
pub fn light_record(l: &Light) -> Option<GpuLightRecord> {
    let f3 = |v: DVec3| v.as_vec3().to_array();
    let mut r = GpuLightRecord {
        kind: if l.on { LIGHT_POINT } else { 0 },
        ambient: f3(l.ambient),
        diffuse: f3(l.diffuse),
        specular: f3(l.specular),
        ..Default::default()
    };
    let (position, attenuation, range) = match &l.kind {
        LightKind::Directional { .. } => return None,
        LightKind::Point { position, attenuation, range } => (position, attenuation, range),
        LightKind::Spot { position, direction, attenuation, range, inner, outer } => {
            if l.on {
                r.kind = LIGHT_SPOT;
            }
            r.direction = f3(*direction);
            r.cos_inner = inner.cos() as f32;
            r.cos_outer = outer.cos() as f32;
            (position, attenuation, range)
        }
    };
    r.position = f3(*position);
    r.c0 = attenuation.c0 as f32;
    r.c1 = attenuation.c1 as f32;
    r.c2 = attenuation.c2 as f32;
    r.range = range.map_or(0.0, |v| v as f32);
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn good() -> GpuLightRecord {
        light_record(&Light::spot(
            "s",
            DVec3::new(1.0, 2.0, 3.0),
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::ONE,
            Attenuation { c0: 1.0, c1: 0.1, c2: 0.01 },
            0.2,
            0.4,
        ))
        .unwrap()
    }

    #[test]
    fn each_rule_in_its_order() {
        let eye = DVec3::ZERO;
        assert_eq!(classify(&good(), eye), Ok(()));
        let bad = |f: fn(&mut GpuLightRecord)| {
            let mut r = good();
            f(&mut r);
            classify(&r, eye)
        };
        assert_eq!(bad(|r| r.position[1] = f32::NAN), Err(SkipReason::NonFinite));
        assert_eq!(bad(|r| r.c2 = f32::INFINITY), Err(SkipReason::NonFinite));
        assert_eq!(bad(|r| r.kind = 7), Err(SkipReason::Kind));
        assert_eq!(bad(|r| r.diffuse[2] = -1.0), Err(SkipReason::Negative));
        assert_eq!(bad(|r| r.range = -1.0), Err(SkipReason::Range));
        assert_eq!(bad(|r| r.range = 1e-40), Err(SkipReason::Range));
        assert_eq!(bad(|r| r.range = -0.0), Ok(()));
        assert_eq!(bad(|r| r.direction = [0.0; 3]), Err(SkipReason::Direction));
        assert_eq!(bad(|r| r.direction = [1e20, 0.0, 0.0]), Err(SkipReason::Direction));
        assert_eq!(bad(|r| r.direction = [1e-19, 0.0, 1e-30]), Err(SkipReason::Direction));
        assert_eq!(bad(|r| r.direction = [7e-18, 7e-18, 0.0]), Ok(()));
        assert_eq!(bad(|r| r.diffuse[0] = -1e-40), Err(SkipReason::Negative));
        assert_eq!(bad(|r| r.diffuse[0] = -0.0), Ok(()));
        assert_eq!(bad(|r| r.cos_inner = 1.0000001), Err(SkipReason::Cone));
        assert_eq!(
            bad(|r| {
                r.cos_inner = 1e-40;
                r.cos_outer = 2e-40
            }),
            Err(SkipReason::Cone)
        );
        assert_eq!(bad(|r| r.cos_outer = r.cos_inner + 0.01), Err(SkipReason::Cone));
        assert_eq!(bad(|r| r.position = [2e18, 0.0, 0.0]), Err(SkipReason::Far));
        // A NaN and a bad kind: the first rule names it.
        assert_eq!(
            bad(|r| {
                r.kind = 9;
                r.c0 = f32::NAN
            }),
            Err(SkipReason::NonFinite)
        );
        // An off record is not checked; a point light's cone and direction are not read.
        assert_eq!(
            bad(|r| {
                r.kind = 0;
                r.c0 = f32::NAN
            }),
            Ok(())
        );
        assert_eq!(
            bad(|r| {
                r.kind = LIGHT_POINT;
                r.direction = [0.0; 3];
                r.cos_inner = 5.0
            }),
            Ok(())
        );
    }

    #[test]
    fn records_and_lights_round_trip() {
        let r = good();
        let l = record_light(&r, "s", DVec3::ZERO, f32::MAX).unwrap();
        assert_eq!(light_record(&l).unwrap(), r);
    }

    #[test]
    fn the_cap_keeps_the_sum_in_budget() {
        let cap = intensity_cap(1e30, 1000, [0.1, 1.0, 0.5]);
        let sum = 1e30 + 1000.0 * cap as f64 * 1.6;
        assert!(sum <= MAX_PIXEL_SUM, "{sum:e}");
        assert_eq!(intensity_cap(0.0, 10, [0.0; 3]), f32::MAX);
        assert_eq!(intensity_cap(MAX_PIXEL_SUM * 2.0, 10, [1.0; 3]), 0.0);
    }
}
