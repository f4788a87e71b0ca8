// Output (raster): exposure and tonemap of the HDR image into the host's target; a full-screen triangle.
//
// Defines: ENCODE_SRGB — the target is a linear unorm format, so the shader
// applies the sRGB transfer function itself (an *Srgb target does it in
// hardware; a float target gets linear values). KEEP_BACKGROUND — pixels no
// geometry covers (HDR alpha 0) are left as the host drew them. The viewport
// is the frame's rectangle of the target (its top-left at frame.origin).
// Mirror: src/tonemap.rs.

#include "shared/types.wgsl"
#include "shared/fullscreen.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
// The HDR image as f32 bits (rgba32uint: see src/passes/lighting.rs).
@group(0) @binding(1) var hdr: texture_2d<u32>;

fn tonemap(c: vec3<f32>) -> vec3<f32> {
    switch frame.tonemap {
        case 1u: {
            return c / (1.0 + c);
        }
        case 2u: {
            // Narkowicz's fit of the ACES filmic curve.
            return clamp((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), vec3<f32>(0.0), vec3<f32>(1.0));
        }
        default: {
            return clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
        }
    }
}

fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let px = vec2<i32>(pos.xy) - vec2<i32>(frame.origin);
    let texel = textureLoad(hdr, px, 0);
#if KEEP_BACKGROUND
    if (texel.a == 0u) {
        discard;
    }
#endif
    // Capped at 1e18 (display white under every tonemap): the curves square c, which overflows f32 past 1.8e19.
    let c = clamp(bitcast<vec3<f32>>(texel.rgb) * frame.exposure, vec3<f32>(0.0), vec3<f32>(1e18));
    var out = tonemap(c);
#if ENCODE_SRGB
    out = srgb_encode(out);
#endif
    return vec4<f32>(out, 1.0);
}
