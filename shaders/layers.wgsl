// Transparent layers (raster): each BLEND fragment in front of the opaque surface, lit by the ambient and directional lights, appended to its pixel's list.
//
// The same vertex stage and surface attributes as the G-buffer (shared/surface.wgsl),
// so a layer of alpha 1 has the opaque surface's position, normal and colour bits.
// The fragment is kept where the G-buffer has no surface or the fragment is nearer
// than it (view-space z, from the G-buffer's position target): a test in the shader,
// since storage writes of a fragment the depth test later rejects still happen.
// Fragments of alpha 0 are not appended: they change nothing (0·L + 1·C = C).
// It lights I_a⊙K_a + Σ directional here, in that order, with the lighting pass's
// functions; layer_lighting.wgsl adds the point and spot lights and
// layer_composite.wgsl the emission, so with one batch of lights a layer's sum is the
// opaque pixel's sum (with several, the opaque path adds emission after the first
// batch's lights and the layers after the last: equal within rounding).
// Storage buffers in the fragment stage: materials, surfaces, dir_lights, layers
// (the downlevel limit of 4); the point and spot lights are left to a compute pass
// for that reason.
// Defines: HAS_DIRECTIONAL, PHONG, NO_SPECULAR, NO_LIGHT_AMBIENT, INFINITE_VIEWER,
// F16 (as lighting.wgsl); TEXTURED — base colour texture × vertex colour
// (colour and alpha), EMISSIVE — the emission (with TEXTURED); COMPACT — the
// G-buffer's compact layout (for the opaque depth).
#if F16
enable f16;
#endif

#include "shared/types.wgsl"
#include "shared/lighting.wgsl"
#if F16
#include "shared/lighting_f16.wgsl"
#endif
#include "shared/layers.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;
@group(0) @binding(3) var<storage, read> materials: array<Material>;
@group(0) @binding(4) var<storage, read> dir_lights: array<Light>;
@group(0) @binding(5) var<storage, read_write> layers: array<atomic<u32>>;
@group(0) @binding(6) var gb_position: texture_2d<u32>;
// Declared for shared/light_loops.wgsl's all_local, which this shader never calls: not part of its interface.
@group(0) @binding(8) var<storage, read> local_lights: array<Light>;
#if TEXTURED
@group(0) @binding(2) var<storage, read> surfaces: array<Surface>;
@group(0) @binding(7) var<uniform> srgb_table: array<vec4<f32>, 64>;
@group(1) @binding(0) var base_texture: texture_2d<f32>;
@group(1) @binding(1) var base_sampler: sampler;
@group(1) @binding(2) var emissive_texture: texture_2d<f32>;
@group(1) @binding(3) var emissive_sampler: sampler;
#include "shared/srgb.wgsl"
#include "shared/colored.wgsl"
#endif

#include "shared/surface.wgsl"

#include "shared/terms.wgsl"

#include "shared/light_loops.wgsl"

fn store_vec3(o: u32, x: vec3<f32>) {
    let b = bitcast<vec3<u32>>(x);
    atomicStore(&layers[o], b.x);
    atomicStore(&layers[o + 1u], b.y);
    atomicStore(&layers[o + 2u], b.z);
}

@fragment
fn fs_layer(in: VsOut, @builtin(front_facing) front_facing: bool) {
    // Derivatives and implicit-LOD samples first: they need uniform control flow.
    let face = cross(dpdx(in.view_pos), dpdy(in.view_pos));
#if TEXTURED
    let base = base_color(in);
#if EMISSIVE
    let e = textureSample(emissive_texture, emissive_sampler, in.emissive_uv);
#endif
#endif
    let px = vec2<u32>(in.clip.xy);
    let gb = textureLoad(gb_position, vec2<i32>(px), 0);
#if COMPACT
    let covered = gb.y != 0u;
    let opaque_z = bitcast<f32>(gb.x);
#else
    let covered = gb.w != 0u;
    let opaque_z = bitcast<f32>(gb.z);
#endif
    // View space looks down −Z: a nearer surface has the greater z.
    if (covered && in.view_pos.z <= opaque_z) {
        return;
    }
    let m = materials[in.material];
#if TEXTURED
    let alpha = m.alpha * base.a;
    let color = pack4x8unorm(vec4<f32>(linear_to_srgb(base.rgb), 1.0));
    let mat = colored(m, color);
#else
    let alpha = m.alpha;
    let color = 0xffffffffu;
    let mat = m;
#endif
    if (!(alpha > 0.0)) {
        return;
    }
    let n = surface_normal(in, front_facing, face);
    let p = in.view_pos;
#if INFINITE_VIEWER
    let v = vec3<f32>(0.0, 0.0, 1.0);
#else
    let v = view_vector(p, frame.ortho != 0u);
#endif
    var radiance = frame.ambient * mat.ka;
#if HAS_DIRECTIONAL
    radiance = all_directional(radiance, frame.n_dir, n, v, mat);
#endif
    var emission = vec3<f32>(0.0);
#if TEXTURED
#if EMISSIVE
    emission = surfaces[in.material].emissive * e.rgb;
#endif
#endif

    let k = atomicAdd(&layers[0], 1u);
    if (k >= layer_capacity(arrayLength(&layers), frame.size)) {
        return;
    }
    let pixel = px.y * frame.size.x + px.x;
    let o = node_base(frame.size, k);
    atomicStore(&layers[o + NODE_PIXEL], pixel);
    store_vec3(o + NODE_POSITION, p);
    atomicStore(&layers[o + NODE_ALPHA], bitcast<u32>(min(alpha, 1.0)));
    store_vec3(o + NODE_RADIANCE, radiance);
    store_vec3(o + NODE_EMISSION, emission);
    store_vec3(o + NODE_NORMAL, n);
    atomicStore(&layers[o + NODE_MATERIAL], in.material);
    atomicStore(&layers[o + NODE_COLOR], color);
    let next = atomicExchange(&layers[LAYER_HEADER + pixel], k + 1u);
    atomicStore(&layers[o + NODE_NEXT], next);
}
