// The sRGB transfer functions (IEC 61966-2-1) of the G-buffer's packed per-pixel colour. Mirror: src/texture.rs.

// Linear → sRGB-encoded, clamped to [0, 1].
fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    return select(1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055, x * 12.92, x <= vec3<f32>(0.0031308));
}

// sRGB-encoded in [0, 1] → linear.
fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}
