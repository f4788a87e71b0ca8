// The lighting model of shared/lighting.wgsl with each light's directions and factors in f16 (F16); colours and sums stay f32.
//
// f16: L, N, V, N·L, H or R, the specular base, the range window and the cone
// factor. f32: positions and the subtraction light − P (f16 cannot hold a
// scene's coordinates), d and the attenuation polynomial (c2·d² passes 65504
// for ordinary lights at d ≈ 100, and f16 flushes small attenuations), the
// colours A⊙K_a, D⊙K_d, S⊙K_s (intensities may pass 65504), pow's exponent
// (shininess may pass 65504) and the per-pixel sum, so nothing can overflow
// f16. The same degenerate rules as in f32. Mirror: src/reference.rs
// (Precision::F16: the same model, a wider bound). Needs `enable f16;`.

fn range_window_h(inv_range: f32, d: f32) -> f16 {
    let t = f16(min(d * inv_range, 2.0));
    let t2 = t * t;
    let w = clamp(1.0h - t2 * t2, 0.0h, 1.0h);
    return w * w;
}

fn spot_factor_h(cos_theta: f16, cos_inner: f32, cos_outer: f32) -> f16 {
    let co = f16(cos_outer);
    let width = f16(cos_inner) - co;
    if (width <= 0.0h) {
        return select(0.0h, 1.0h, cos_theta >= co);
    }
    return clamp((cos_theta - co) / width, 0.0h, 1.0h);
}

fn spec_power_h(x: f16, n: f32) -> f16 {
    if (n == 0.0) {
        return 1.0h;
    }
    if (x <= 0.0h) {
        return 0.0h;
    }
    return f16(pow(f32(x), n));
}

fn specular_factor_h(n: vec3<f16>, l: vec3<f16>, v: vec3<f16>, n_dot_l: f16, shininess: f32) -> f16 {
    if (n_dot_l <= 0.0h) {
        return 0.0h;
    }
#if PHONG
    let r = 2.0h * n_dot_l * n - l;
    return spec_power_h(max(dot(r, v), 0.0h), shininess);
#else
    // H = N where |L + V|² ≤ 2⁻¹⁰ (f16's 1e-12 would be 0).
    let lv = l + v;
    let len2 = dot(lv, lv);
    var h = n;
    if (len2 > 0.0009765625h) {
        h = lv * inverseSqrt(len2);
    }
    return spec_power_h(max(dot(n, h), 0.0h), shininess);
#endif
}

fn light_terms_h(light: Light, l: vec3<f16>, n: vec3<f16>, v: vec3<f16>, mat: Material) -> LightTerms {
    let n_dot_l = dot(n, l);
    var t: LightTerms;
#if NO_LIGHT_AMBIENT
    t.ambient = vec3<f32>(0.0);
#else
    t.ambient = light.ambient * mat.ka;
#endif
#if NO_SPECULAR
    t.direct = light.diffuse * mat.kd * f32(max(n_dot_l, 0.0h));
#else
    let spec = specular_factor_h(n, l, v, n_dot_l, mat.shininess);
    t.direct = light.diffuse * mat.kd * f32(max(n_dot_l, 0.0h)) + light.specular * mat.ks * f32(spec);
#endif
    return t;
}

fn shade_directional_h(light: Light, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
    let t = light_terms_h(light, vec3<f16>(light.to_light), vec3<f16>(n), vec3<f16>(v), mat);
    return t.ambient + t.direct;
}

fn shade_local_h(light: Light, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
    let to_light = light.position - p;
    let d = length(to_light);
    var l = vec3<f16>(n);
    if (d > 0.0) {
        l = vec3<f16>(to_light / d);
    }
    let t = light_terms_h(light, l, vec3<f16>(n), vec3<f16>(v), mat);
    var direct = t.direct;
#if HAS_SPOT
    if (light.kind == LIGHT_SPOT) {
        direct = direct * f32(spot_factor_h(dot(l, vec3<f16>(light.to_light)), light.cos_inner, light.cos_outer));
    }
#endif
    let fall = attenuation(light.c0, light.c1, light.c2, d) * f32(range_window_h(light.inv_range, d));
    return (t.ambient + direct) * fall;
}
