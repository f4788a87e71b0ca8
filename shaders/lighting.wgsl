// Lighting (compute): every light at every pixel (brute force), attenuated Blinn-Phong accumulated in f32 into the HDR target.
//
// Reads the G-buffer (view-space position bits; normal bits + material index),
// adds I_a⊙K_a, then each directional light, then each point/spot light in
// ascending index order, so the same frame is bit-identical every time.
// Defines: HAS_DIRECTIONAL, HAS_LOCAL, HAS_SPOT, PHONG (see src/shader.rs).

#include "shared/types.wgsl"
#include "shared/lighting.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> materials: array<Material>;
@group(0) @binding(2) var<storage, read> dir_lights: array<Light>;
@group(0) @binding(3) var<storage, read> local_lights: array<Light>;
@group(0) @binding(4) var gb_position: texture_2d<u32>;
@group(0) @binding(5) var gb_normal: texture_2d<u32>;
@group(0) @binding(6) var hdr_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= frame.size.x || gid.y >= frame.size.y) {
        return;
    }
    let px = vec2<i32>(gid.xy);
    let nm = textureLoad(gb_normal, px, 0);
    if (nm.w == BACKGROUND) {
        textureStore(hdr_out, px, vec4<f32>(frame.background, 1.0));
        return;
    }
    let p = bitcast<vec3<f32>>(textureLoad(gb_position, px, 0).xyz);
    let n = bitcast<vec3<f32>>(nm.xyz);
    let mat = materials[nm.w];
    let v = view_vector(p, frame.ortho != 0u);

    var color = frame.ambient * mat.ka;
#if HAS_DIRECTIONAL
    for (var i = 0u; i < frame.n_dir; i++) {
        color += shade_directional(dir_lights[i], n, v, mat);
    }
#endif
#if HAS_LOCAL
    for (var i = 0u; i < frame.n_local; i++) {
        color += shade_local(local_lights[i], p, n, v, mat);
    }
#endif
    textureStore(hdr_out, px, vec4<f32>(color, 1.0));
}
