// One light's term in the precision the variant asks for: the f16 path (F16, shared/lighting_f16.wgsl) or the f32 one.
//
// Shared by every pass that shades with the light loops (the lighting pass, the
// layers' raster and lighting passes, the host's module), so the same light gives
// the same bits in each.

fn directional_term(light: Light, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
#if F16
    return shade_directional_h(light, n, v, mat);
#else
    return shade_directional(light, n, v, mat);
#endif
}

fn local_term(light: Light, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
#if F16
    return shade_local_h(light, p, n, v, mat);
#else
    return shade_local(light, p, n, v, mat);
#endif
}
