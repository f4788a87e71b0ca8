// The sRGB encode (IEC 61966-2-1) of the G-buffer's packed per-pixel colour. Mirror: src/texture.rs;
// the lighting pass decodes by a table (shaders/lighting.wgsl).

// Linear → sRGB-encoded, clamped to [0, 1].
fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    return select(1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055, x * 12.92, x <= vec3<f32>(0.0031308));
}
