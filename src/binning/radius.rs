//! Influence radii (DESIGN.md, "Influence radius") and the culling record.
//!
//! f(d) never reaches zero, so a light is binned only within the radius r
//! where its largest channel, attenuated, falls to the cutoff ε:
//! max(A, D, S) · f(r) = ε, i.e. c0 + c1·r + c2·r² = max/ε, capped by the
//! light's range R. Beyond r every channel of the light's term is at most
//! ε · (K_a + K_d + K_s), which is the error bound the cutoff states.

use glam::DVec3;

use crate::gpu::types::{GpuCullLight, LIGHT_POINT, LIGHT_SPOT};
use crate::view_lights::{ViewLight, ViewLightKind};

/// The radii binning uses for one light, in f64. `f64::INFINITY`: reaches
/// everywhere; negative: reaches nowhere above ε (the light is never listed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightRadii {
    /// Where the light's largest channel exceeds ε.
    pub radius: f64,
    /// Where its ambient alone exceeds ε (a spot is culled by its cone only beyond this).
    pub ambient: f64,
}

/// The distance at which intensity × f(d) falls to `cutoff`, or −1 if it never exceeds it.
#[inline]
pub(crate) fn reach(intensity: f64, c0: f64, c1: f64, c2: f64, cutoff: f64) -> f64 {
    if cutoff <= 0.0 {
        return if intensity > 0.0 { f64::INFINITY } else { -1.0 };
    }
    if intensity <= cutoff {
        return -1.0;
    }
    let k = intensity / cutoff;
    if c0 >= k {
        return -1.0;
    }
    let q = k - c0;
    if q == f64::INFINITY {
        // I/ε overflowed (a tiny cutoff): the light reaches everywhere (not ∞/∞ = NaN below).
        return f64::INFINITY;
    }
    if c2 > 0.0 {
        // The root of c2·r² + c1·r − q = 0 written without cancellation.
        2.0 * q / (c1 + (c1 * c1 + 4.0 * c2 * q).sqrt())
    } else if c1 > 0.0 {
        q / c1
    } else {
        f64::INFINITY
    }
}

#[inline]
fn max3(v: DVec3) -> f64 {
    v.x.max(v.y).max(v.z)
}

/// The influence radii of a point or spot light at cutoff ε (0 = no cutoff).
#[inline]
pub fn influence_radius(light: &ViewLight, cutoff: f64) -> LightRadii {
    LightRadii { radius: largest_reach(light, cutoff), ambient: ambient_reach(light, cutoff) }
}

/// [`LightRadii::radius`] alone (a point light's culling record needs no more).
#[inline]
pub(crate) fn largest_reach(light: &ViewLight, cutoff: f64) -> f64 {
    let a = &light.attenuation;
    let peak = max3(light.ambient).max(max3(light.diffuse)).max(max3(light.specular));
    let radius = reach(peak, a.c0, a.c1, a.c2, cutoff);
    light.range.map_or(radius, |r| radius.min(r))
}

#[inline]
fn ambient_reach(light: &ViewLight, cutoff: f64) -> f64 {
    let a = &light.attenuation;
    let ambient = reach(max3(light.ambient), a.c0, a.c1, a.c2, cutoff);
    light.range.map_or(ambient, |r| ambient.min(r))
}

/// The GPU radius for an f64 radius around centre `c`: inflated so that the
/// f32 distance tests never drop a pixel the f64 test keeps (the centre is
/// rounded to f32, and the box test rounds a few times more).
#[inline]
fn gpu_radius(r: f64, c: DVec3) -> f32 {
    if r < 0.0 {
        return -1.0;
    }
    let eps = 2f64.powi(-20);
    round_up(r * (1.0 + eps) + (c.length() + r) * eps + f64::MIN_POSITIVE)
}

/// An inflated radius as f32, rounded up (not to nearest); 3e38 from 1e30 on.
#[inline]
fn round_up(inflated: f64) -> f32 {
    if inflated >= 1e30 {
        return 3.0e38;
    }
    let f = inflated as f32;
    if (f as f64) < inflated {
        f.next_up()
    } else {
        f
    }
}

/// The part of the GPU radius that the camera does not change, for the light
/// transform's f32 path: r(1 + 2ε) + 2⁻¹⁰²², rounded up to f32 (−1: reaches
/// nothing). The shader adds the distance term (see shaders/light_transform.wgsl).
#[inline]
pub(crate) fn gpu_radius_part(r: f64) -> f32 {
    if r < 0.0 {
        return -1.0;
    }
    round_up(r * (1.0 + 2.0 * 2f64.powi(-20)) + f64::MIN_POSITIVE)
}

/// The culling cone of a spot light with outer cosine `cos_outer`, as the
/// record holds it: (cos, sin) of the widened angle, rounded outwards; (0, 0)
/// rounded outwards for a point light. The camera does not change it.
#[inline]
pub(crate) fn cull_cone(spot: bool, cos_outer: f64) -> (f32, f32) {
    if !spot {
        return (0f32.next_down(), 0f32.next_up());
    }
    // The cone is widened before rounding by more than the shading's f32 error in
    // cos θ (a few ulp: 8·2⁻²⁴ in cos, so 8·2⁻²⁴/sin φ in angle, and about
    // √(16·2⁻²⁴) ≈ 1e-3 near φ = 0), so binning never cuts a pixel the shader lights.
    // Written with + − × / √ only (cos(φ + m) from cos φ, sin φ and the series of
    // the small m), so that the GPU-written lights' validation repeats it bit for bit in f64
    // (shaders/gpu_lights.wgsl): WGSL has no f64 trigonometry.
    let c = cos_outer.clamp(-1.0, 1.0);
    let s = ((1.0 - c) * (1.0 + c)).sqrt();
    let m = (8.0 * 2f64.powi(-24) / s.max(1e-12)).clamp(1e-5, 1e-3);
    let m2 = m * m;
    let cos_m = 1.0 - m2 * (0.5 - m2 / 24.0);
    let sin_m = m * (1.0 - m2 * (1.0 / 6.0 - m2 / 120.0));
    let wc = c * cos_m - s * sin_m;
    if wc <= 0.0 {
        // Widened to a half-space (or past it: capped there, as the shading's cone ends at π/2).
        return (0.0, 1.0);
    }
    let ws = s * cos_m + c * sin_m;
    // Rounded outwards so the f32 cone is never narrower than the f64 one.
    ((wc as f32).next_down().max(-1.0), (ws as f32).next_up().min(1.0))
}

/// The culling record the binning passes read (of a point light, `radii.ambient` is not read).
#[inline]
pub fn cull_light(light: &ViewLight, radii: LightRadii) -> GpuCullLight {
    let spot = light.kind == ViewLightKind::Spot;
    let axis = -light.to_light;
    let (cos_outer, sin_outer) = cull_cone(spot, light.cos_outer);
    GpuCullLight {
        center: light.position.as_vec3().to_array(),
        radius: gpu_radius(radii.radius, light.position),
        axis: axis.as_vec3().to_array(),
        ambient_radius: if spot { gpu_radius(radii.ambient, light.position) } else { 0.0 },
        cos_outer,
        sin_outer,
        kind: if spot { LIGHT_SPOT } else { LIGHT_POINT },
        _pad0: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiny_cutoff_reaches_everywhere_not_nan() {
        // I/ε overflows f64: ∞, where the root's formula would give ∞/∞.
        assert_eq!(reach(1e9, 1.0, 0.5, 2.0, 1e-300), f64::INFINITY);
        assert_eq!(reach(1.0, 1.0, 0.0, 4.0, 0.01), 2.0 * 99.0 / (0.0 + (16.0f64 * 99.0).sqrt()));
        assert_eq!(reach(0.5, 1.0, 0.0, 1.0, 0.5), -1.0);
    }

    #[test]
    fn the_cull_cone_is_wider_and_caps_at_a_half_space() {
        for outer in [0.01f64, 0.3, 0.7, 1.2, 1.5, 1.5706] {
            // At least 1e-5 rad wider, in both its cosine and its sine.
            let (c, s) = cull_cone(true, outer.cos());
            let wider = (outer + 1e-5).min(std::f64::consts::FRAC_PI_2);
            assert!((c as f64) <= wider.cos(), "{outer}: cos {c}");
            assert!((s as f64) >= wider.sin(), "{outer}: sin {s}");
        }
        assert_eq!(cull_cone(true, 0.0), (0.0, 1.0));
        assert_eq!(cull_cone(false, 0.5), (0f32.next_down(), 0f32.next_up()));
    }
}
