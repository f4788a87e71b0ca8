//! The lighting model in f64 on the CPU: the accuracy reference every GPU
//! path is compared with. Written to read line by line like
//! shaders/shared/lighting.wgsl and shaders/lighting.wgsl.

use glam::DVec3;

use crate::settings::{Arithmetic, Viewer};
use crate::shader::SpecularModel;
use crate::view_lights::{ViewLight, ViewLightKind, ViewLights};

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
/// more f32 rounding of the sum (and of the emission's own upload).
pub fn add_emission(shaded: &mut Shaded, emission: DVec3) {
    shaded.color += emission;
    shaded.bound += (shaded.color.abs().max_element() + emission.max_element()) * U32;
}

/// A shaded pixel: the colour and the error bound the GPU must meet there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shaded {
    pub color: DVec3,
    /// The largest |gpu − ref| per channel this project allows at this pixel
    /// (see [`light_bound`]).
    pub bound: f64,
}

/// The model a reference shades with: the approximation switches that change
/// the formulas (specular term, viewer) and the arithmetic whose rounding the
/// bound allows for. Gouraud shading and the cutoff are applied around it
/// ([`crate::low_level::accuracy::gouraud`], [`cutoff_allowance`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    pub specular: SpecularModel,
    pub viewer: Viewer,
    pub arithmetic: Arithmetic,
    /// How far the GPU's decode of the pixel's P and N may be from the values
    /// shaded here (the compact G-buffer's; zero for the full one, whose f32
    /// values the GPU reads as they are). Set per pixel by [`shade_gbuffer_with`].
    pub decode: DecodeError,
}

/// Error of the G-buffer values the lighting pass decodes, against the stored ones decoded exactly.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DecodeError {
    /// |P_gpu − P| in view units.
    pub position: f64,
    /// Angle between N_gpu and N, radians.
    pub normal: f64,
    /// |K_s,gpu − K_s| beyond K_s's own rounding, largest channel: the tinted
    /// K_s + tint·(c − 1) of a coloured pixel is formed in f32 from the f32
    /// nearest c, and cancels where the tint is most of K_s ([`DecodeError::of_color`]).
    pub specular: f64,
}

impl DecodeError {
    pub const NONE: DecodeError = DecodeError { position: 0.0, normal: 0.0, specular: 0.0 };

    /// The specular part for colour `c`, `ks` and `tint`: c is rounded to f32
    /// (u·c), c − 1 rounds (u·|c − 1|), the tint's upload and tint·(c − 1) round
    /// (u·tint each), and K_s's upload and the sum round (u·K_s each), none of it
    /// proportional to the tinted K_s where tint·(1 − c) cancels K_s: u·(2K_s +
    /// 4·tint), the u² terms inside. Zero where every channel of c is 1 (code 255,
    /// exactly 1 in the table, and what an untextured frame reads).
    pub fn of_color(c: DVec3, ks: DVec3, tint: DVec3) -> f64 {
        if c == DVec3::ONE {
            return 0.0;
        }
        U32 * (2.0 * ks.abs().max_element() + 4.0 * tint.abs().max_element())
    }
}

impl Model {
    /// The exact model every switch is measured against: Phong reflection,
    /// local viewer, f32 arithmetic (per pixel, full precision, no cutoff are the
    /// frame's business).
    pub const EXACT: Model = Model {
        specular: SpecularModel::Phong,
        viewer: Viewer::Local,
        arithmetic: Arithmetic::F32,
        decode: DecodeError::NONE,
    };

    /// The model of `specular` with a local viewer in f32 (what the engine computed before the switches).
    pub fn of(specular: SpecularModel) -> Model {
        Model { specular, ..Model::EXACT }
    }

    pub fn from_settings(s: &crate::settings::RenderSettings) -> Model {
        Model { specular: s.specular, viewer: s.viewer, arithmetic: s.arithmetic, decode: DecodeError::NONE }
    }
}

/// The smallest window around a branch point (N·L = 0, a hard cone's edge)
/// inside which f32 may take the other side.
pub const BRANCH_EPS: f64 = 1.0 / 1048576.0; // 2⁻²⁰
/// f32's unit roundoff.
pub const U32: f64 = 1.0 / 16777216.0; // 2⁻²⁴
/// f16's unit roundoff.
pub const U16: f64 = 1.0 / 2048.0; // 2⁻¹¹
/// Roundings allowed on the product chain of one term (colour × factors, about
/// six roundings deep), in units of the roundoff of the arithmetic that computes it.
pub const CHAIN_ROUNDINGS: f64 = 8.0;
/// Roundings allowed on a unit direction or a dot product of two (normalize,
/// subtraction, dot): the absolute error of N·L, cos θ and the specular base is
/// this many roundoffs, plus what the light's distance adds (see [`light_bound`]).
pub const DIRECTION_ROUNDINGS: f64 = 4.0;

pub fn view_vector(p: DVec3, ortho: bool) -> DVec3 {
    let len2 = p.dot(p);
    if ortho || len2 == 0.0 {
        return DVec3::Z;
    }
    -p / len2.sqrt()
}

pub use crate::view_lights::attenuation;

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

/// The specular base: R·V (Phong) or N·H (Blinn-Phong), clamped at 0, and
/// |L + V| (1 for Phong), which scales H's rounding error.
fn specular_base(n: DVec3, l: DVec3, v: DVec3, n_dot_l: f64, model: SpecularModel) -> (f64, f64) {
    match model.shader_model() {
        SpecularModel::Phong => {
            let r = 2.0 * n_dot_l * n - l;
            (r.dot(v).max(0.0), 1.0)
        }
        _ => {
            let lv = l + v;
            let len2 = lv.dot(lv);
            let mut h = n;
            if len2 > 1e-12 {
                h = lv / len2.sqrt();
            }
            (n.dot(h).max(0.0), len2.sqrt())
        }
    }
}

pub fn specular_factor(n: DVec3, l: DVec3, v: DVec3, n_dot_l: f64, shininess: f64, model: SpecularModel) -> f64 {
    if n_dot_l <= 0.0 {
        return 0.0;
    }
    let (x, _) = specular_base(n, l, v, n_dot_l, model);
    spec_power(x, shininess * model.exponent_scale())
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

/// The error bound of one light's contribution, per channel, after every
/// factor (N·L, the specular power, the cone, the range window) rather than
/// before them: each factor's nominal value in f64 and the absolute error its
/// inputs' rounding can give it.
///
/// - u: the roundoff of the arithmetic the factors are computed in (2⁻²⁴, or
///   2⁻¹¹ for f16); u₃₂ = 2⁻²⁴ for what always stays f32.
/// - δ: the absolute error of a unit direction or a dot of two,
///   4u + 2u₃₂·|light|/d for a point or spot light (the light position was
///   rounded to f32, which moves L by up to u₃₂·|light|/d; P is the GPU's own),
///   4u for a directional light; a compact G-buffer's decode adds
///   e_N + e_P/|P| + e_P/d ([`DecodeError`]: its P and N are rebuilt in f32
///   from depth and 32 octahedral bits, the reference decodes the same bits in f64).
/// - A coloured pixel's K_a·c and K_d·c round twice more (c to f32, the product),
///   inside the chain's 8; its tinted K_s adds [`DecodeError::specular`] × I_s × the power.
/// - N·L is off by at most δ, the specular base x by δ_x = 3δ (Phong) or
///   2δ/|L + V| + δ (Blinn-Phong; H's error grows as L + V shrinks), so pow
///   is off by at most (x + δ_x)ⁿ − (x − δ_x)ⁿ, which is tight both at
///   shininess 0 (no error) and at 10⁶ (only where x is within δ_x·ln 2/n of
///   1, i.e. on the highlight's peak); the cone factor by (δ + 2u)/(cos φ_inner −
///   cos φ_outer); the range window by 8t⁴√w·(δ + 2u) + 4u·w; the attenuation
///   by 2δ + 4u₃₂ relative.
/// - Every product chain rounds 8 times at its arithmetic's roundoff.
///
/// Measured on llvmpipe (Vulkan), 2026-12-14: the largest GPU error is 0.28 of
/// this bound on the lab at 320×180 (the bound before it, which scaled the
/// colours before their factors, was 15× the error there).
///
/// `branch` adds the whole term that a branch decides where the deciding
/// quantity is within its error of the branch point (the rounded value may
/// take the other side): the specular gate N·L ≤ 0, a hard cone edge, d ≈ 0.
#[allow(clippy::too_many_arguments)]
pub fn light_bound(
    light: &ViewLight,
    p: DVec3,
    d: f64,
    l: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    model: &Model,
) -> f64 {
    let u = match model.arithmetic {
        Arithmetic::F32 => U32,
        Arithmetic::F16 => U16,
    };
    let a = (light.ambient * m.ka).max_element();
    let dif = (light.diffuse * m.kd).max_element();
    let spec = (light.specular * m.ks).max_element();
    let local = light.kind != ViewLightKind::Directional;
    let reach = p.length() + light.position.length();
    let chain = CHAIN_ROUNDINGS;
    // A decoded P turns V by up to e_P/|P| (and L by e_P/d, below); a decoded N turns by e_N.
    let e_p = model.decode.position;
    let mut delta = DIRECTION_ROUNDINGS * u + model.decode.normal + e_p / p.length().max(1e-300);
    if local {
        if d <= reach * 64.0 * U32 + 4.0 * e_p {
            // d ≈ 0: L may be N or anything; the whole direct part.
            let fall = attenuation(light.attenuation.c0, light.attenuation.c1, light.attenuation.c2, d);
            return fall * ((a + dif + spec) * chain * u + dif + spec);
        }
        delta += (2.0 * U32 * light.position.length() + e_p) / d;
    }
    // Where a branch decides (the specular gate, a hard cone edge), the window
    // is wider near a light: light − P formed in f32 turns L by up to
    // 2⁻²¹·(|P| + |light|)/d (the property tests' light in the floor plane needs it).
    let window = if local { delta.max(BRANCH_EPS + reach * 2f64.powi(-21) / d) } else { delta.max(BRANCH_EPS) };
    let n_dot_l = n.dot(l);
    let ndl = n_dot_l.max(0.0);
    let shininess = m.shininess * model.specular.exponent_scale();
    let mut spec_val = 0.0;
    let mut spec_err = 0.0;
    if n_dot_l > -window {
        let (x, lv) = specular_base(n, l, v, n_dot_l.max(0.0), model.specular);
        let dx = match model.specular.shader_model() {
            SpecularModel::Phong => 3.0 * delta,
            _ => 2.0 * delta / lv.max(1e-300) + delta,
        };
        let hi = spec_power((x + dx).min(1.0), shininess);
        let lo = spec_power((x - dx).max(0.0), shininess);
        if n_dot_l > 0.0 {
            spec_val = spec_power(x, shininess);
        }
        spec_err = spec * (hi - lo + hi * chain * u) + light.specular.max_element() * model.decode.specular * hi;
        if n_dot_l.abs() <= window {
            // The gate may go either way.
            spec_err += spec * hi;
        }
    }
    let direct = dif * ndl + spec * spec_val;
    let mut direct_err = dif * (delta + ndl * chain * u) + spec_err;
    let mut s = 1.0;
    if light.kind == ViewLightKind::Spot {
        let cos_theta = l.dot(light.to_light);
        s = spot_factor(cos_theta, light.cos_inner, light.cos_outer);
        let width = light.cos_inner - light.cos_outer;
        let ds = delta + 2.0 * u;
        let s_err = if width > 0.0 {
            (ds / width).min(1.0)
        } else if (cos_theta - light.cos_outer).abs() <= ds.max(window) {
            1.0
        } else {
            0.0
        };
        direct_err = s * direct_err + (direct + direct_err) * s_err;
    }
    if !local {
        return a * chain * u + direct_err + (a + direct) * chain * U32;
    }
    let c = light.attenuation;
    let f = attenuation(c.c0, c.c1, c.c2, d);
    let ir = inv_range(light.range);
    let w = range_window(ir, d);
    let t = (d * ir).min(2.0);
    let t4 = t.powi(4);
    let w_err = if t < 1.0 { 8.0 * t4 * w.sqrt() * (delta + 2.0 * u) + 4.0 * u * w } else { 0.0 };
    let f_err = f * (2.0 * delta + 4.0 * U32);
    let nominal = a + s * direct;
    f * w * (a * chain * u + direct_err) + nominal * (f * w_err + f_err * w) + f * w * nominal * chain * U32
}

/// One light's contribution at view-space point p, and its error bound
/// ([`light_bound`]), for the model of `model` (V given).
pub fn shade_light_with(
    light: &ViewLight,
    p: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    model: &Model,
) -> (DVec3, f64) {
    let sm = model.specular;
    if light.kind == ViewLightKind::Directional {
        let t = light_terms(light, light.to_light, n, v, m, sm);
        let bound = light_bound(light, p, 0.0, light.to_light, n, v, m, model);
        return (t.ambient + t.diffuse + t.specular, bound);
    }
    let to_light = light.position - p;
    let d = to_light.length();
    let mut l = n;
    if d > 0.0 {
        l = to_light / d;
    }
    let t = light_terms(light, l, n, v, m, sm);
    let mut direct = t.diffuse + t.specular;
    if light.kind == ViewLightKind::Spot {
        direct *= spot_factor(l.dot(light.to_light), light.cos_inner, light.cos_outer);
    }
    let a = light.attenuation;
    let att = attenuation(a.c0, a.c1, a.c2, d);
    let fall = att * range_window(inv_range(light.range), d);
    ((t.ambient + direct) * fall, light_bound(light, p, d, l, n, v, m, model))
}

/// [`shade_light_with`] for `model` with a local viewer in f32.
pub fn shade_light(
    light: &ViewLight,
    p: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    model: SpecularModel,
) -> (DVec3, f64) {
    shade_light_with(light, p, n, v, m, &Model::of(model))
}

/// The whole pixel: I_a⊙K_a, then every directional light, then every point
/// and spot light, in the GPU's order. The bound adds each light's
/// [`light_bound`] and the rounding of each f32 addition (u₃₂ times the sum so far).
pub fn shade_with(
    ambient: DVec3,
    lights: &ViewLights,
    p: DVec3,
    n: DVec3,
    ortho: bool,
    m: &SurfaceMaterial,
    model: &Model,
) -> Shaded {
    let v = view_vector(p, ortho || model.viewer == Viewer::Infinite);
    let mut color = ambient * m.ka;
    // Five roundings: I_a's and K_a's uploads, c to f32 (the table), K_a·c, I_a·(K_a·c).
    let mut bound = (ambient * m.ka).max_element() * 5.0 * U32 + 2f64.powi(-40);
    for light in lights.directional.iter().chain(lights.local.iter()) {
        let (c, b) = shade_light_with(light, p, n, v, m, model);
        color += c;
        bound += b + (color.abs().max_element() + bound) * U32;
    }
    Shaded { color, bound }
}

/// [`shade_with`] for `model` with a local viewer in f32.
pub fn shade(
    ambient: DVec3,
    lights: &ViewLights,
    p: DVec3,
    n: DVec3,
    ortho: bool,
    m: &SurfaceMaterial,
    model: SpecularModel,
) -> Shaded {
    shade_with(ambient, lights, p, n, ortho, m, &Model::of(model))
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
    gbuffer: &crate::images::GBufferImage,
    cutoff: f64,
) -> ReferenceImage {
    shade_gbuffer_with(scene, lights, &Model::of(model), gbuffer, cutoff)
}

/// [`shade_gbuffer`] for any [`Model`].
pub fn shade_gbuffer_with(
    scene: &crate::scene::Scene,
    lights: &ViewLights,
    model: &Model,
    gbuffer: &crate::images::GBufferImage,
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
                let c = gbuffer.color(i);
                let mat = SurfaceMaterial::at_pixel(&scene.materials[mi], c);
                let p = gbuffer.position_f64(i);
                let nn = gbuffer.normal_f64(i);
                let (position, normal) = gbuffer.decode_error(i);
                let sm = &scene.materials[mi];
                let specular = DecodeError::of_color(c, sm.specular, sm.specular_tint);
                let model = Model { decode: DecodeError { position, normal, specular }, ..*model };
                let mut shaded = shade_with(scene.ambient, lights, p, nn, ortho, &mat, &model);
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

pub fn compare(reference: &ReferenceImage, hdr: &crate::images::HdrImage, background: DVec3) -> ErrorStats {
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
