// Transparent layers' lighting (compute): one invocation per layer node adds a batch's point and spot lights, from the node's cluster list or every light.
//
// The node's cluster: its pixel's tile and the slice holding its depth (the frame
// runs clusters whenever it has layers: a cluster's list holds every light
// reaching its whole volume, where a tile's list built for the opaque depth
// misses lights in front of it). Lights in ascending index order, eight an
// iteration (llvmpipe's loop limit: see lighting.wgsl), added to the node's
// radiance, so a node of alpha 1 gets the opaque pixel's sum.
// A batch whose lists overflowed their buffer (uniform: the total past
// batch.fine_capacity) has cut lists: there every node walks all of the batch's
// lights instead (more exact, never less; at most MAX_LIGHTS_PER_PASS).
// Storage buffers: materials, local_lights, tile_lists, layers (the limit of 4).
// Defines: HAS_SPOT, PHONG, NO_SPECULAR, NO_LIGHT_AMBIENT, INFINITE_VIEWER, F16,
// TEXTURED (the node's colour scales its material) as lighting.wgsl; TILED — the
// cluster lists (else every light of the frame, brute force); SHORT_LISTS (as
// lighting.wgsl) — one list entry an iteration. The tile side is the pipeline constant TILE_SIZE.
#if F16
enable f16;
#endif

#include "shared/types.wgsl"
#include "shared/lighting.wgsl"
#if F16
#include "shared/lighting_f16.wgsl"
#endif
#include "shared/cull.wgsl"
#include "shared/layers.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> materials: array<Material>;
@group(0) @binding(3) var<storage, read> local_lights: array<Light>;
@group(0) @binding(7) var<storage, read> tile_lists: array<u32>;
@group(0) @binding(10) var<uniform> batch: BinParams;
#include "shared/batch_slice.wgsl"
@group(0) @binding(12) var<storage, read_write> layers: array<u32>;
// Declared for shared/light_loops.wgsl's all_directional, which this shader never calls.
@group(0) @binding(2) var<storage, read> dir_lights: array<Light>;
#if TEXTURED
@group(0) @binding(11) var<uniform> srgb_table: array<vec4<f32>, 64>;
#include "shared/colored.wgsl"
#endif

#include "shared/terms.wgsl"

#include "shared/light_loops.wgsl"
#include "shared/list_loop.wgsl"

#if TILED
override TILE_SIZE: u32 = 16u;
#endif

fn load_vec3(o: u32) -> vec3<f32> {
    return bitcast<vec3<f32>>(vec3<u32>(layers[o], layers[o + 1u], layers[o + 2u]));
}

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let k = (wid.y * nwg.x + wid.x) * 64u + lid;
    let count = min(layers[0], layer_capacity(arrayLength(&layers), frame.size));
    if (k >= count) {
        return;
    }
    let o = node_base(frame.size, k);
    let p = load_vec3(o + NODE_POSITION);
    let n = load_vec3(o + NODE_NORMAL);
#if TEXTURED
    let mat = colored(materials[layers[o + NODE_MATERIAL]], layers[o + NODE_COLOR]);
#else
    let mat = materials[layers[o + NODE_MATERIAL]];
#endif
#if INFINITE_VIEWER
    let v = vec3<f32>(0.0, 0.0, 1.0);
#else
    let v = view_vector(p, frame.ortho != 0u);
#endif
    var color = load_vec3(o + NODE_RADIANCE);
#if TILED
    let n_tiles = frame.tiles_x * frame.tiles_y;
    if (tile_lists[n_tiles * batch.slices] > batch.fine_capacity) {
        let first = batch.light_begin - batch.light_base;
        color = range_lights(color, first, first + batch.light_count, p, n, v, mat);
    } else {
        let pixel = layers[o + NODE_PIXEL];
        let tile = vec2<u32>(pixel % frame.size.x, pixel / frame.size.x) / TILE_SIZE;
        var t = tile.y * frame.tiles_x + tile.x;
        if (batch.slices > 1u) {
            t += batch_slice_of(-p.z) * n_tiles;
        }
        let header = n_tiles * batch.slices + 1u;
        let first = header + tile_lists[t];
        let end = min(header + tile_lists[t + 1u], arrayLength(&tile_lists));
        if (end - min(first, end) > SHORT_LIST_LIGHTS) {
            // Longer than the short loop walks: every light of the batch, eight an iteration.
            let window_first = batch.light_begin - batch.light_base;
            color = range_lights(color, window_first, window_first + batch.light_count, p, n, v, mat);
        } else {
            color = list_lights(color, first, end, batch.light_base, p, n, v, mat);
        }
    }
#else
    color = all_local(color, frame.n_local, p, n, v, mat);
#endif
    let b = bitcast<vec3<u32>>(color);
    layers[o + NODE_RADIANCE] = b.x;
    layers[o + NODE_RADIANCE + 1u] = b.y;
    layers[o + NODE_RADIANCE + 2u] = b.z;
}
