// G-buffer (raster): view-space position, unit normal, material index and per-pixel colour of the nearest surface.
//
// Target 0 (rgba32uint):  view-space position xyz as f32 bits; w ≠ 0 exactly where
//                         covered: the pixel's colour c as pack4x8unorm of its
//                         sRGB-encoded RGB with the alpha byte 0xFF (so w =
//                         0xFFFFFFFF, white, without TEXTURED). Integer targets
//                         are renderable on every backend.
// Target 1 (rgba32uint):  normal xyz as f32 bits, w = material index
//                         (BACKGROUND where nothing was drawn).
// Normals are two-sided (shared/surface.wgsl, which the transparent layers' pass shares).
//
// Defines: TEXTURED — c = base colour texture × vertex colour (linear, from a
// second vertex stream and the material's bind group 1), and alphaMode MASK
// discards where base alpha × texture alpha × vertex alpha < cutoff;
// EMISSIVE (with TEXTURED) — fs_emissive, the second raster pass: the same
// vertex shader (clip position @invariant) and depth test EQUAL against this
// pass's depth write the emitted radiance of the visible surface into its own
// rgba32uint target as f32 bits (the 32 bytes per sample of targets 0 and 1 are full);
// COMPACT — targets 0 and 1 are rg32uint and hold view-space depth, colour,
// an octahedral normal and the material (shared/gbuffer_compact.wgsl).

#include "shared/types.wgsl"
#if COMPACT
#include "shared/gbuffer_compact.wgsl"
#endif
#if TEXTURED
#include "shared/srgb.wgsl"
#endif

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;
#if TEXTURED
@group(0) @binding(2) var<storage, read> surfaces: array<Surface>;
@group(1) @binding(0) var base_texture: texture_2d<f32>;
@group(1) @binding(1) var base_sampler: sampler;
@group(1) @binding(2) var emissive_texture: texture_2d<f32>;
@group(1) @binding(3) var emissive_sampler: sampler;
#endif

#include "shared/surface.wgsl"

struct GBufferOut {
    @location(0) position: vec4<u32>,
    @location(1) normal_material: vec4<u32>,
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front_facing: bool) -> GBufferOut {
    // Derivatives and implicit-LOD samples first: they need uniform control flow.
    let face = cross(dpdx(in.view_pos), dpdy(in.view_pos));
#if TEXTURED
    let base = base_color(in);
    if (masked(in, base)) {
        discard;
    }
#endif
    let n = surface_normal(in, front_facing, face);
    var out: GBufferOut;
#if TEXTURED
    let color = pack4x8unorm(vec4<f32>(linear_to_srgb(base.rgb), 1.0));
#else
    let color = 0xffffffffu;
#endif
#if COMPACT
    // rg32uint targets keep x and y.
    out.position = vec4<u32>(bitcast<u32>(in.view_pos.z), color, 0u, 0u);
    out.normal_material = vec4<u32>(oct_encode(n), in.material, 0u, 0u);
#else
    out.position = vec4<u32>(bitcast<vec3<u32>>(in.view_pos), color);
    out.normal_material = vec4<u32>(bitcast<vec3<u32>>(n), in.material);
#endif
    return out;
}

#if TEXTURED
#if EMISSIVE
// The emission of the surface fs_main kept at this pixel: emissive factor × emissive texture.
@fragment
fn fs_emissive(in: VsOut) -> @location(0) vec4<u32> {
    let base = base_color(in);
    let s = surfaces[in.material];
    let e = textureSample(emissive_texture, emissive_sampler, in.emissive_uv);
    if (masked(in, base)) {
        discard;
    }
    return vec4<u32>(bitcast<vec3<u32>>(s.emissive * e.rgb), 1u);
}
#endif
#endif
