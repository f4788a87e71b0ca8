// tilelight's lights for a host's own shaders: the frame's cluster lists, the lights and the lighting model, for a forward pass (glass, particles, decals).
//
// `tilelight::light_lists_wgsl(group, model)` gives this text with every
// binding at the host's bind group `group`; `Renderer::light_lists_bind_group`
// binds it to the last frame's buffers (`Renderer::light_lists_layout` is its
// layout, fragment and compute stages). It declares the globals `frame`,
// `dir_lights`, `local_lights`, `tile_lists` and `batch`, the structs of
// shared/types.wgsl (Light, Material, Frame) and shared/cull.wgsl (BinParams), and
// the lighting model's functions; the host's own names must not clash with them.
//
// Positions and normals are in tilelight's view space (the camera's: x right,
// y up, looking down −z), pixels in the frame's own coordinates (the host's
// @builtin(position).xy less the frame's origin). A list belongs to a cluster
// (a tile × depth slice, valid at every depth) when the frame ran
// `Culling::Clusters` — which frames with transparent layers always do.
// A frame whose lists overflowed their buffer has cut lists: there
// tl_shade walks every light (the same sum within rounding).
// Three storage buffers of the stage's four: a fragment shader may bind one of its own.

#include "shared/types.wgsl"
#include "shared/lighting.wgsl"
#include "shared/cull.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> dir_lights: array<Light>;
@group(0) @binding(2) var<storage, read> local_lights: array<Light>;
@group(0) @binding(3) var<storage, read> tile_lists: array<u32>;
@group(0) @binding(4) var<uniform> batch: BinParams;
#include "shared/batch_slice.wgsl"

#include "shared/terms.wgsl"

#include "shared/light_loops.wgsl"

// The list cell of a fragment at `pixel` with view-space depth `z` (negative ahead).
fn tl_cell(pixel: vec2<u32>, z: f32) -> u32 {
    let tile = min(pixel / frame.tile_size, vec2<u32>(frame.tiles_x, frame.tiles_y) - 1u);
    var t = tile.y * frame.tiles_x + tile.x;
    if (batch.slices > 1u) {
        t += batch_slice_of(-z) * frame.tiles_x * frame.tiles_y;
    }
    return t;
}

// Whether the frame's lists are whole (else tl_shade walks every light).
fn tl_lists_whole() -> bool {
    return tile_lists[frame.tiles_x * frame.tiles_y * batch.slices] <= batch.fine_capacity;
}

// The cell's list: entries [x, y) of tile_lists, each a light's index (ascending; tl_light reads it).
fn tl_list(cell: u32) -> vec2<u32> {
    let header = frame.tiles_x * frame.tiles_y * batch.slices + 1u;
    return vec2<u32>(header + tile_lists[cell], min(header + tile_lists[cell + 1u], arrayLength(&tile_lists)));
}

// The light of list entry `entry`.
fn tl_light(entry: u32) -> Light {
    return local_lights[tile_lists[entry] - batch.light_base];
}

// The unit vector to the eye (+Z for an orthographic camera).
fn tl_view(p: vec3<f32>) -> vec3<f32> {
    return view_vector(p, frame.ortho != 0u);
}

// What tilelight's lighting pass adds at a surface, in its order: I_a⊙K_a, every
// directional light, then each point and spot light of the fragment's cluster; the exact
// model's (the local viewer, f32 terms), whatever the frame's accuracy switches.
fn tl_shade(pixel: vec2<u32>, p: vec3<f32>, n: vec3<f32>, mat: Material) -> vec3<f32> {
    let v = tl_view(p);
    var color = all_directional(frame.ambient * mat.ka, frame.n_dir, n, v, mat);
    if (frame.n_local == 0u) {
        return color;
    }
    let r = tl_list(tl_cell(pixel, p.z));
    // Cut lists, or one longer than a loop of one entry an iteration may walk on llvmpipe.
    if (!tl_lists_whole() || r.y - min(r.x, r.y) > SHORT_LIST_LIGHTS) {
        return all_local(color, frame.n_local, p, n, v, mat);
    }
    for (var k = r.x; k < r.y; k++) {
        color += local_term(tl_light(k), p, n, v, mat);
    }
    return color;
}
