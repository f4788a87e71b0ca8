// The lighting model of DESIGN.md, in f32. Mirror: src/reference.rs (f64) reads line by line like this.
//
// I = I_a⊙K_a + Σ_dir C_l + Σ_point f(d)·w(d)·C_l + Σ_spot f(d)·w(d)·C_l^spot
// Degenerate values are defined so nothing divides by zero: d = 0 → L = N;
// L + V = 0 → H = N; 0⁰ = 1; inner = outer → step; c0 = c1 = c2 = 0 → f = 1.

// V for a view-space point: towards the eye at the origin, or +Z for an orthographic camera.
fn view_vector(p: vec3<f32>, ortho: bool) -> vec3<f32> {
    let len2 = dot(p, p);
    if (ortho || len2 == 0.0) {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    return -p * inverseSqrt(len2);
}

// f(d) = min(1, 1/(c0 + c1·d + c2·d²)); never divides by a denominator ≤ 1.
fn attenuation(c0: f32, c1: f32, c2: f32, d: f32) -> f32 {
    let denom = c0 + d * (c1 + d * c2);
    if (denom > 1.0) {
        return 1.0 / denom;
    }
    return 1.0;
}

// w(d) = clamp(1 − (d/R)⁴, 0, 1)², 1 for infinite range (inv_range = 0).
fn range_window(inv_range: f32, d: f32) -> f32 {
    let t = min(d * inv_range, 2.0);
    let t2 = t * t;
    let w = clamp(1.0 - t2 * t2, 0.0, 1.0);
    return w * w;
}

// s = clamp((cos θ − cos φ_outer)/(cos φ_inner − cos φ_outer), 0, 1); a step when inner = outer.
// A cone of zero width (cos φ_outer = 1) has no inside: s = 0 (else cos θ rounding to 1 lights a dot).
fn spot_factor(cos_theta: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    let width = cos_inner - cos_outer;
    if (width <= 0.0) {
        return select(0.0, 1.0, cos_theta >= cos_outer && cos_outer < 1.0);
    }
    return clamp((cos_theta - cos_outer) / width, 0.0, 1.0);
}

// x^n with 0⁰ = 1 and 0^n = 0.
fn spec_power(x: f32, n: f32) -> f32 {
    if (n == 0.0) {
        return 1.0;
    }
    if (x <= 0.0) {
        return 0.0;
    }
    return pow(x, n);
}

// The specular factor; 0 where N·L ≤ 0 (a back-lit surface gets no highlight).
fn specular_factor(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, n_dot_l: f32, shininess: f32) -> f32 {
    if (n_dot_l <= 0.0) {
        return 0.0;
    }
#if PHONG
    // Phong: R = reflect(−L, N).
    let r = 2.0 * n_dot_l * n - l;
    return spec_power(max(dot(r, v), 0.0), shininess);
#else
    // Blinn-Phong: H = normalize(L + V), H = N where L + V = 0.
    let lv = l + v;
    let len2 = dot(lv, lv);
    var h = n;
    if (len2 > 1e-12) {
        h = lv * inverseSqrt(len2);
    }
    return spec_power(max(dot(n, h), 0.0), shininess);
#endif
}

// A_l⊙K_a, D_l⊙K_d·max(N·L,0) + S_l⊙K_s·spec: the ambient and the direct part, apart.
struct LightTerms {
    ambient: vec3<f32>,
    direct: vec3<f32>,
}

// NO_SPECULAR / NO_LIGHT_AMBIENT (src/shader.rs): a scene with no specular, or no light
// ambient, compiles the term out; the general variant adds an exact zero there instead.
fn light_terms(light: Light, l: vec3<f32>, n: vec3<f32>, v: vec3<f32>, mat: Material) -> LightTerms {
    let n_dot_l = dot(n, l);
    var t: LightTerms;
#if NO_LIGHT_AMBIENT
    t.ambient = vec3<f32>(0.0);
#else
    t.ambient = light.ambient * mat.ka;
#endif
#if NO_SPECULAR
    t.direct = light.diffuse * mat.kd * max(n_dot_l, 0.0);
#else
    let spec = specular_factor(n, l, v, n_dot_l, mat.shininess);
    t.direct = light.diffuse * mat.kd * max(n_dot_l, 0.0) + light.specular * mat.ks * spec;
#endif
    return t;
}

fn shade_directional(light: Light, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
    let t = light_terms(light, light.to_light, n, v, mat);
    return t.ambient + t.direct;
}

// A point or spot light at view-space surface point p.
fn shade_local(light: Light, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
    let to_light = light.position - p;
    let d = length(to_light);
    var l = n;
    if (d > 0.0) {
        l = to_light / d;
    }
    let t = light_terms(light, l, n, v, mat);
    var direct = t.direct;
#if HAS_SPOT
    if (light.kind == LIGHT_SPOT) {
        direct = direct * spot_factor(dot(l, light.to_light), light.cos_inner, light.cos_outer);
    }
#endif
    let fall = attenuation(light.c0, light.c1, light.c2, d) * range_window(light.inv_range, d);
    return (t.ambient + direct) * fall;
}
