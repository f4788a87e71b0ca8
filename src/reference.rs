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

impl SurfaceMaterial {
    /// The material at a pixel of colour c (texture × vertex colour, linear):
    /// K_a·c, K_d·c, K_s + tint·(c − 1), as shaders/lighting.wgsl's `colored`.
    pub fn at_pixel(m: &crate::scene::Material, c: DVec3) -> Self {
        SurfaceMaterial {
            ka: m.ka() * c,
            kd: m.diffuse * c,
            ks: m.specular + m.specular_tint * (c - DVec3::ONE),
            shininess: m.shininess,
        }
    }
}

/// Adds a pixel's emission after its lights (as the lighting pass does): one
/// more f32 rounding of the sum, and the 2⁻¹⁶ relative allowance on the emission.
pub fn add_emission(shaded: &mut Shaded, emission: DVec3) {
    shaded.color += emission;
    shaded.bound += emission.max_element() * REL_TOL;
}

/// A shaded pixel: the colour and the error bound the GPU must meet there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shaded {
    pub color: DVec3,
    /// The largest |gpu − ref| per channel this project allows at this pixel
    /// (see [`light_bound`]).
    pub bound: f64,
}

/// Relative rounding allowance of the f32 chain per term.
pub const REL_TOL: f64 = 1.0 / 65536.0; // 2⁻¹⁶
/// Extra relative allowance per unit of shininess (pow's error grows with n).
pub const SHININESS_TOL: f64 = 1.0 / 1048576.0; // 2⁻²⁰
/// Below this, a quantity that decides a branch (N·L vs 0, cos θ vs cos φ_outer,
/// d vs 0, |L + V| vs 0) is within f32 rounding of the branch point.
pub const BRANCH_EPS: f64 = 1.0 / 1048576.0; // 2⁻²⁰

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
        // A zero-width cone (cos φ_outer = 1) has no inside.
        return if cos_theta >= cos_outer && cos_outer < 1.0 { 1.0 } else { 0.0 };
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

fn light_terms(
    light: &ViewLight,
    l: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    model: SpecularModel,
) -> LightTerms {
    let n_dot_l = n.dot(l);
    let spec = specular_factor(n, l, v, n_dot_l, m.shininess, model);
    LightTerms {
        ambient: light.ambient * m.ka,
        diffuse: light.diffuse * m.kd * n_dot_l.max(0.0),
        specular: light.specular * m.ks * spec,
    }
}

/// The error bound of one light's contribution, per channel:
///
/// f · (a + d + s) · (2⁻¹⁶ + n·2⁻²⁰ + [spot] 2⁻²²/(cos φ_inner − cos φ_outer)) + branch
///
/// with f the distance attenuation, a, d, s the largest channel of A⊙K_a,
/// D⊙K_d, S⊙K_s (before N·L, spec, cone and range factors, which all lie in
/// [0, 1] and are computed with small absolute error), n the shininess. The
/// first part covers rounding in the f32 chain (tens of operations at 2⁻²⁴,
/// with margin) and pow(x, n) = exp2(n·log2 x), whose error grows with n. The
/// cone term covers cos θ's rounding divided by the cone's soft width.
/// `branch` adds the whole term that a branch decides where the deciding
/// quantity is within 2⁻²⁰ of its branch point (f32 may take the other side):
/// the specular gate N·L ≤ 0, a hard cone edge, d = 0 and L + V = 0.
#[allow(clippy::too_many_arguments)]
pub fn light_bound(
    light: &ViewLight,
    p: DVec3,
    d: f64,
    l: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    fall: f64,
) -> f64 {
    let a = (light.ambient * m.ka).max_element();
    let dif = (light.diffuse * m.kd).max_element();
    let spec = (light.specular * m.ks).max_element();
    let mut rel = REL_TOL + m.shininess * SHININESS_TOL;
    let mut branch = 0.0;
    // How far the GPU's L can lie from this one: the light's position is rounded
    // to f32 (2⁻²⁴·|light|) and light − P is formed in f32, which turns L by up
    // to that over d. Near a light that is most of the uncertainty of N·L.
    let l_eps = if light.kind == ViewLightKind::Directional || d == 0.0 {
        BRANCH_EPS
    } else {
        BRANCH_EPS + (p.length() + light.position.length()) * 2f64.powi(-21) / d
    };
    if light.kind == ViewLightKind::Spot {
        let width = light.cos_inner - light.cos_outer;
        if width > 0.0 {
            rel += 2f64.powi(-22) / width;
        } else if (l.dot(light.to_light) - light.cos_outer).abs() < l_eps {
            branch += dif + spec;
        }
    }
    if n.dot(l).abs() < l_eps {
        branch += spec;
    }
    if (l + v).length_squared() < BRANCH_EPS {
        branch += spec;
    }
    if light.kind != ViewLightKind::Directional && d < (p.length() + light.position.length()) * BRANCH_EPS {
        branch += dif + spec;
    }
    fall * ((a + dif + spec) * rel + branch)
}

/// One light's contribution at view-space point p, and its error bound.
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
        let bound = light_bound(light, p, 0.0, light.to_light, n, v, m, 1.0);
        return (t.ambient + t.diffuse + t.specular, bound);
    }
    let to_light = light.position - p;
    let d = to_light.length();
    let mut l = n;
    if d > 0.0 {
        l = to_light / d;
    }
    let t = light_terms(light, l, n, v, m, model);
    let mut direct = t.diffuse + t.specular;
    if light.kind == ViewLightKind::Spot {
        direct *= spot_factor(l.dot(light.to_light), light.cos_inner, light.cos_outer);
    }
    let a = light.attenuation;
    let att = attenuation(a.c0, a.c1, a.c2, d);
    let fall = att * range_window(inv_range(light.range), d);
    ((t.ambient + direct) * fall, light_bound(light, p, d, l, n, v, m, att))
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
    let mut bound = (ambient * m.ka).max_element() * REL_TOL + 2f64.powi(-30);
    for light in lights.directional.iter().chain(lights.local.iter()) {
        let (c, b) = shade_light(light, p, n, v, m, model);
        color += c;
        bound += b;
    }
    Shaded { color, bound }
}

/// The reference image of a frame: the CPU shades the G-buffer the GPU wrote
/// (read back), so raster coverage is not part of the error.
pub struct ReferenceImage {
    pub width: u32,
    pub height: u32,
    /// `None` where no geometry covers the pixel.
    pub pixels: Vec<Option<Shaded>>,
}

/// What a cutoff ε may take from a pixel: ε · max(K_a + K_d + K_s) for each
/// point/spot light whose influence (DESIGN.md) does not reach p, so binning
/// may leave it out (the light's term there is at most that much).
pub fn cutoff_allowance(lights: &[crate::binning::ExactLight], p: DVec3, m: &SurfaceMaterial, cutoff: f64) -> f64 {
    if cutoff <= 0.0 {
        return 0.0;
    }
    let k = (m.ka + m.kd + m.ks).max_element();
    lights.iter().filter(|l| !l.reaches(p)).count() as f64 * cutoff * k
}

/// Shades every covered pixel of `gbuffer` in f64. With `cutoff` > 0 (a
/// tiled frame) each pixel's bound also allows what the cutoff may take
/// ([`cutoff_allowance`]); the reference colour is always the whole model.
pub fn shade_gbuffer(
    scene: &crate::scene::Scene,
    lights: &ViewLights,
    model: SpecularModel,
    gbuffer: &crate::renderer::GBufferImage,
    cutoff: f64,
) -> ReferenceImage {
    let exact: Vec<crate::binning::ExactLight> = if cutoff > 0.0 {
        lights.local.iter().map(|l| crate::binning::ExactLight::from_view(l, cutoff)).collect()
    } else {
        Vec::new()
    };
    let ortho = scene.camera.is_orthographic();
    let n = (gbuffer.width * gbuffer.height) as usize;
    let mut pixels = Vec::with_capacity(n);
    for i in 0..n {
        match gbuffer.material(i) {
            Some(mi) => {
                let mat = SurfaceMaterial::at_pixel(&scene.materials[mi], gbuffer.color(i));
                let p = glam::Vec3::from(gbuffer.position(i)).as_dvec3();
                let nn = glam::Vec3::from(gbuffer.normal(i)).as_dvec3();
                let mut shaded = shade(scene.ambient, lights, p, nn, ortho, &mat, model);
                shaded.bound += cutoff_allowance(&exact, p, &mat, cutoff);
                add_emission(&mut shaded, gbuffer.emission(i));
                pixels.push(Some(shaded));
            }
            None => pixels.push(None),
        }
    }
    ReferenceImage { width: gbuffer.width, height: gbuffer.height, pixels }
}

/// How far a GPU image is from the reference.
#[derive(Clone, Copy, Debug, Default)]
pub struct ErrorStats {
    /// Covered pixels compared.
    pub pixels: usize,
    /// Largest |gpu − ref| over every channel.
    pub max_abs: f64,
    /// Largest |gpu − ref| / bound(pixel): ≤ 1 means within the stated bound.
    pub max_bound_ratio: f64,
    /// Pixel index of `max_bound_ratio`.
    pub worst_pixel: usize,
    /// Non-finite GPU values (always an error).
    pub non_finite: usize,
    /// Background pixels whose value is not the scene background.
    pub background_mismatch: usize,
}

pub fn compare(reference: &ReferenceImage, hdr: &crate::renderer::HdrImage, background: DVec3) -> ErrorStats {
    let mut s = ErrorStats::default();
    for (i, (r, g)) in reference.pixels.iter().zip(&hdr.pixels).enumerate() {
        let gv = DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64);
        if !gv.is_finite() {
            s.non_finite += 1;
            continue;
        }
        match r {
            Some(r) => {
                s.pixels += 1;
                let err = (gv - r.color).abs().max_element();
                s.max_abs = s.max_abs.max(err);
                let ratio = err / r.bound;
                if ratio > s.max_bound_ratio {
                    s.max_bound_ratio = ratio;
                    s.worst_pixel = i;
                }
            }
            None => {
                if (gv - background.as_vec3().as_dvec3()).abs().max_element() > 0.0 {
                    s.background_mismatch += 1;
                }
            }
        }
    }
    s
}
