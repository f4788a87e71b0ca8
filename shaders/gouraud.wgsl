// Gouraud (raster): the lighting model per vertex — every light, brute force — interpolated per pixel into the G-buffer's targets.
//
// Replaces gbuffer.wgsl in a Gouraud frame (RenderSettings::shading); the
// lighting pass (GOURAUD) then copies the colour into the HDR image.
// Target 0 (rgba32uint): view-space position xyz as f32 bits (as gbuffer.wgsl),
//                        w = instance index (the f64 reference finds the triangle with it).
// Target 1 (rgba32uint): the interpolated colour as f32 bits, w = material index.
// Two-sided like the G-buffer: each vertex is lit with its normal and with the
// flipped normal, and a back face (front and back swapped for a mirrored
// instance) shows the flipped one. A vertex with a zero normal (only
// degenerate faces around it: nothing rasterizes) is lit with N = V.
// The colour is interpolated perspective-correctly, as the rasterizer does by
// default. Defines as lighting.wgsl: HAS_DIRECTIONAL, HAS_LOCAL, HAS_SPOT,
// PHONG, NO_SPECULAR, NO_LIGHT_AMBIENT, INFINITE_VIEWER.

#include "shared/types.wgsl"
#include "shared/lighting.wgsl"
#include "shared/light_loops.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;
@group(0) @binding(2) var<storage, read> materials: array<Material>;
@group(0) @binding(3) var<storage, read> dir_lights: array<Light>;
@group(0) @binding(4) var<storage, read> local_lights: array<Light>;

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) view_pos: vec3<f32>,
    @location(1) front: vec3<f32>,
    @location(2) back: vec3<f32>,
    @location(3) @interpolate(flat) material: u32,
    @location(4) @interpolate(flat) mirrored: u32,
    @location(5) @interpolate(flat) instance: u32,
}

#include "shared/terms.wgsl"

// Everything lighting.wgsl adds at a pixel, at a vertex (this runs twice per
// vertex, so the renderer refuses a Gouraud frame whose lights would pass
// llvmpipe's loop limit, see shared/light_loops.wgsl).
fn light_vertex(p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
    var color = frame.ambient * mat.ka;
#if HAS_DIRECTIONAL
    color = all_directional(color, frame.n_dir, n, v, mat);
#endif
#if HAS_LOCAL
    color = all_local(color, frame.n_local, p, n, v, mat);
#endif
    return color;
}

@vertex
fn vs_main(vin: VsIn, @builtin(instance_index) instance_index: u32) -> VsOut {
    let inst = instances[instance_index];
    let view_pos = inst.model_view * vec4<f32>(vin.position, 1.0);
    let p = view_pos.xyz;
#if INFINITE_VIEWER
    let v = vec3<f32>(0.0, 0.0, 1.0);
#else
    let v = view_vector(p, frame.ortho != 0u);
#endif
    let normal = inst.normal_matrix * vin.normal;
    let len2 = dot(normal, normal);
    var n = v;
    if (len2 > 1e-20) {
        n = normal * inverseSqrt(len2);
    }
    let mat = materials[inst.material];
    var out: VsOut;
    out.clip = frame.proj * view_pos;
    out.view_pos = p;
    out.front = light_vertex(p, n, v, mat);
    out.back = light_vertex(p, -n, v, mat);
    out.material = inst.material;
    out.mirrored = inst.mirrored;
    out.instance = instance_index;
    return out;
}

struct GBufferOut {
    @location(0) position: vec4<u32>,
    @location(1) color_material: vec4<u32>,
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front_facing: bool) -> GBufferOut {
    var c = in.front;
    if (front_facing == (in.mirrored != 0u)) {
        c = in.back;
    }
    var out: GBufferOut;
    out.position = vec4<u32>(bitcast<vec3<u32>>(in.view_pos), in.instance);
    out.color_material = vec4<u32>(bitcast<vec3<u32>>(c), in.material);
    return out;
}
