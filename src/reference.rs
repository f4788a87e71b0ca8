//! The lighting model in f64 on the CPU: the accuracy reference every GPU
//! path is compared with. Written to read line by line like
//! shaders/shared/lighting.wgsl and shaders/lighting.wgsl.

use glam::DVec3;

use crate::frame::{ViewLight, ViewLightKind, ViewLights};
use crate::shader::SpecularModel;

/// The material terms a pixel is shaded with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceMaterial {
    pub ka: DVec3,
    pub kd: DVec3,
    pub ks: DVec3,
    pub shininess: f64,
}

/// A shaded pixel: the colour and a scale for error bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shaded {
    pub color: DVec3,
    /// Σ over every term added (ambient, diffuse, specular of every light) of
    /// its largest channel: the size of the numbers that were summed.
    pub magnitude: f64,
}

pub fn view_vector(p: DVec3, ortho: bool) -> DVec3 {
    let len2 = p.dot(p);
    if ortho || len2 == 0.0 {
        return DVec3::Z;
    }
    -p / len2.sqrt()
}

pub fn attenuation(c0: f64, c1: f64, c2: f64, d: f64) -> f64 {
    let denom = c0 + d * (c1 + d * c2);
    if denom > 1.0 {
        1.0 / denom
    } else {
        1.0
    }
}

/// 1/R for a range R, 0 for none (as uploaded).
pub fn inv_range(range: Option<f64>) -> f64 {
    range.map_or(0.0, |r| 1.0 / r)
}

pub fn range_window(inv_range: f64, d: f64) -> f64 {
    let t = (d * inv_range).min(2.0);
    let t2 = t * t;
    let w = (1.0 - t2 * t2).clamp(0.0, 1.0);
    w * w
}

pub fn spot_factor(cos_theta: f64, cos_inner: f64, cos_outer: f64) -> f64 {
    let width = cos_inner - cos_outer;
    if width <= 0.0 {
        return if cos_theta >= cos_outer { 1.0 } else { 0.0 };
    }
    ((cos_theta - cos_outer) / width).clamp(0.0, 1.0)
}

pub fn spec_power(x: f64, n: f64) -> f64 {
    if n == 0.0 {
        return 1.0;
    }
    if x <= 0.0 {
        return 0.0;
    }
    x.powf(n)
}

pub fn specular_factor(n: DVec3, l: DVec3, v: DVec3, n_dot_l: f64, shininess: f64, model: SpecularModel) -> f64 {
    if n_dot_l <= 0.0 {
        return 0.0;
    }
    match model {
        SpecularModel::Phong => {
            let r = 2.0 * n_dot_l * n - l;
            spec_power(r.dot(v).max(0.0), shininess)
        }
        SpecularModel::BlinnPhong => {
            let lv = l + v;
            let len2 = lv.dot(lv);
            let mut h = n;
            if len2 > 1e-12 {
                h = lv / len2.sqrt();
            }
            spec_power(n.dot(h).max(0.0), shininess)
        }
    }
}

struct LightTerms {
    ambient: DVec3,
    diffuse: DVec3,
    specular: DVec3,
}

fn light_terms(light: &ViewLight, l: DVec3, n: DVec3, v: DVec3, m: &SurfaceMaterial, model: SpecularModel) -> LightTerms {
    let n_dot_l = n.dot(l);
    let spec = specular_factor(n, l, v, n_dot_l, m.shininess, model);
    LightTerms {
        ambient: light.ambient * m.ka,
        diffuse: light.diffuse * m.kd * n_dot_l.max(0.0),
        specular: light.specular * m.ks * spec,
    }
}

fn sum_terms(t: &LightTerms, direct_scale: f64, fall: f64) -> (DVec3, f64) {
    let color = (t.ambient + (t.diffuse + t.specular) * direct_scale) * fall;
    let mag = (t.ambient.max_element() + (t.diffuse.max_element() + t.specular.max_element()) * direct_scale) * fall;
    (color, mag)
}

/// One light's contribution at view-space point p (and its magnitude).
pub fn shade_light(
    light: &ViewLight,
    p: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    model: SpecularModel,
) -> (DVec3, f64) {
    if light.kind == ViewLightKind::Directional {
        let t = light_terms(light, light.to_light, n, v, m, model);
        return sum_terms(&t, 1.0, 1.0);
    }
    let to_light = light.position - p;
    let d = to_light.length();
    let mut l = n;
    if d > 0.0 {
        l = to_light / d;
    }
    let t = light_terms(light, l, n, v, m, model);
    let mut s = 1.0;
    if light.kind == ViewLightKind::Spot {
        s = spot_factor(l.dot(light.to_light), light.cos_inner, light.cos_outer);
    }
    let a = light.attenuation;
    let fall = attenuation(a.c0, a.c1, a.c2, d) * range_window(inv_range(light.range), d);
    sum_terms(&t, s, fall)
}

/// The whole pixel: I_a⊙K_a, then every directional light, then every point
/// and spot light, in the GPU's order.
pub fn shade(
    ambient: DVec3,
    lights: &ViewLights,
    p: DVec3,
    n: DVec3,
    ortho: bool,
    m: &SurfaceMaterial,
    model: SpecularModel,
) -> Shaded {
    let v = view_vector(p, ortho);
    let mut color = ambient * m.ka;
    let mut magnitude = (ambient * m.ka).max_element();
    for light in lights.directional.iter().chain(lights.local.iter()) {
        let (c, mag) = shade_light(light, p, n, v, m, model);
        color += c;
        magnitude += mag;
    }
    Shaded { color, magnitude }
}
