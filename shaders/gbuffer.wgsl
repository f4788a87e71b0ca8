// G-buffer (raster): view-space position, unit normal and material index of the nearest surface per pixel.
//
// Target 0 (rgba32uint):  view-space position xyz as f32 bits, w = 1
//                         (integer targets are renderable on every backend).
// Target 1 (rgba32uint):  normal xyz as f32 bits, w = material index
//                         (BACKGROUND where nothing was drawn).
// Normals are two-sided: a back face gets its normal flipped towards the
// viewer. A mirrored instance (negative determinant) reverses its triangles'
// winding on screen, so there the rasterizer's front_facing is inverted. A zero-length interpolated normal falls back to the face normal
// from screen-space derivatives.

#include "shared/types.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) view_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material: u32,
    @location(3) @interpolate(flat) mirrored: u32,
}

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
    return out;
}

struct GBufferOut {
    @location(0) position: vec4<u32>,
    @location(1) normal_material: vec4<u32>,
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front_facing: bool) -> GBufferOut {
    // Derivatives first: they need uniform control flow.
    let face = cross(dpdx(in.view_pos), dpdy(in.view_pos));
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
    out.position = vec4<u32>(bitcast<vec3<u32>>(in.view_pos), 1u);
    out.normal_material = vec4<u32>(bitcast<vec3<u32>>(n), in.material);
    return out;
}
