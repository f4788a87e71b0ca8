// G-buffer (raster): view-space position, unit normal, material index and per-pixel colour of the nearest surface.
//
// Target 0 (rgba32uint):  view-space position xyz as f32 bits; w ≠ 0 exactly where
//                         covered: the pixel's colour c as pack4x8unorm of its
//                         sRGB-encoded RGB with the alpha byte 0xFF (so w =
//                         0xFFFFFFFF, white, without TEXTURED). Integer targets
//                         are renderable on every backend.
// Target 1 (rgba32uint):  normal xyz as f32 bits, w = material index
//                         (BACKGROUND where nothing was drawn).
// Normals are two-sided: a back face gets its normal flipped towards the
// viewer. A mirrored instance (negative determinant) reverses its triangles'
// winding on screen, so there the rasterizer's front_facing is inverted. A zero-length interpolated normal falls back to the face normal
// from screen-space derivatives.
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

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
#if TEXTURED
    @location(2) uv0: vec2<f32>,
    @location(3) uv1: vec2<f32>,
    @location(4) color: vec4<f32>,
#endif
}

struct VsOut {
#if EMISSIVE
    @builtin(position) @invariant clip: vec4<f32>,
#else
    @builtin(position) clip: vec4<f32>,
#endif
    @location(0) view_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material: u32,
    @location(3) @interpolate(flat) mirrored: u32,
#if TEXTURED
    // Each texture's coordinates, its set through its transform: an affine map
    // of an interpolated attribute is the interpolation of the mapped one.
    @location(4) base_uv: vec2<f32>,
    @location(5) emissive_uv: vec2<f32>,
    @location(6) color: vec4<f32>,
#endif
}

#if TEXTURED
// A texture's coordinates: the chosen set through its KHR_texture_transform rows.
fn texture_uv(v: VsIn, uv_set: u32, row0: vec4<f32>, row1: vec4<f32>) -> vec2<f32> {
    let uv = vec3<f32>(select(v.uv0, v.uv1, uv_set == 1u), 1.0);
    return vec2<f32>(dot(row0.xyz, uv), dot(row1.xyz, uv));
}
#endif

@vertex
fn vs_main(v: VsIn, @builtin(instance_index) instance_index: u32) -> VsOut {
    let inst = instances[instance_index];
    let view_pos = inst.model_view * vec4<f32>(v.position, 1.0);
    var out: VsOut;
    out.clip = frame.proj * view_pos;
    out.view_pos = view_pos.xyz;
    out.normal = inst.normal_matrix * v.normal;
    out.material = inst.material;
    out.mirrored = inst.mirrored;
#if TEXTURED
    // Read here, not in the fragment shader: helper invocations (the pixels
    // beside a triangle's edge that derivatives need) may not load from
    // storage buffers — llvmpipe returns zeros there, which made every edge
    // sample a coarse mip level.
    let s = surfaces[inst.material];
    out.base_uv = texture_uv(v, s.base_set, s.base_uv0, s.base_uv1);
    out.emissive_uv = texture_uv(v, s.emissive_set, s.emissive_uv0, s.emissive_uv1);
    out.color = v.color;
#endif
    return out;
}

#if TEXTURED
// Base colour texture × vertex colour, linear RGBA (the factor is in the material's K's).
fn base_color(in: VsOut) -> vec4<f32> {
    return textureSample(base_texture, base_sampler, in.base_uv) * in.color;
}

// alphaMode MASK: whether the pixel is cut (never for OPAQUE and BLEND: their cutoff is −1).
fn masked(in: VsOut, base: vec4<f32>) -> bool {
    let s = surfaces[in.material];
    return base.a * s.alpha < s.alpha_cutoff;
}
#endif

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
    var v = vec3<f32>(0.0, 0.0, 1.0);
    if (frame.ortho == 0u && dot(in.view_pos, in.view_pos) > 0.0) {
        v = normalize(-in.view_pos);
    }
    var n: vec3<f32>;
    let len2 = dot(in.normal, in.normal);
    if (len2 > 1e-20) {
        n = in.normal * inverseSqrt(len2);
        if (front_facing == (in.mirrored != 0u)) {
            n = -n;
        }
    } else if (dot(face, face) > 0.0) {
        n = normalize(face);
        if (dot(n, v) < 0.0) {
            n = -n;
        }
    } else {
        n = v;
    }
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
