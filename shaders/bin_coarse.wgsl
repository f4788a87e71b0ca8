// Coarse binning (compute): every point/spot light into the coarse tiles it can reach, as ordered bit masks, then compact lists.
//
// 1. `mask`: one thread per light of the batch. The light's projected sphere
//    gives the coarse tiles to test (cost grows with lights plus overlaps);
//    each tile the light meets (shared/cull.wgsl) gets the light's bit in the
//    mask word of (tile, chunk of 32 lights): masks[tile · n_chunks + chunk].
// 2. An exclusive scan of the masks' popcounts (scan.wgsl, POPCOUNT) gives
//    each (tile, chunk) its offset; tiles come out in order, chunks in order
//    within a tile, bits in order within a chunk.
// 3. `fill`: one thread per mask word writes its lights at its offset. So each
//    coarse list is strictly ascending by light index whatever the thread
//    timing: the same frame twice is bit-identical.
// coarse_lists = [n_coarse + 1 offsets | entries]; nothing is written past
// coarse_capacity, and the CPU reads the total back to detect an overflow.

#include "shared/types.wgsl"
#include "shared/cull.wgsl"

@group(0) @binding(0) var<uniform> params: BinParams;
@group(0) @binding(1) var<storage, read> cull_lights: array<CullLight>;
@group(0) @binding(2) var<storage, read> coarse_bounds: array<TileBounds>;
@group(0) @binding(3) var<storage, read_write> masks: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read> mask_words: array<u32>;
@group(0) @binding(5) var<storage, read> mask_offsets: array<u32>;
@group(0) @binding(6) var<storage, read_write> coarse_lists: array<u32>;

@compute @workgroup_size(64, 1, 1)
fn mask(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = linear_workgroup(wid, nwg) * 64u + lid;
    if (i >= params.light_count) {
        return;
    }
    let light = cull_lights[params.light_begin - params.light_base + i];
    let rect = light_pixel_rect(light.center, light.radius, params);
    let tiles = rect_tiles(rect, params.coarse_size, params.coarse, params.size);
    let chunk = i / 32u;
    let bit = 1u << (i % 32u);
    for (var ty = tiles.y; ty <= tiles.w; ty++) {
        for (var tx = tiles.x; tx <= tiles.z; tx++) {
            let t = ty * params.coarse.x + tx;
            if (light_meets_tile(light, coarse_bounds[t])) {
                atomicOr(&masks[t * params.n_chunks + chunk], bit);
            }
        }
    }
}

@compute @workgroup_size(64, 1, 1)
fn fill(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let idx = linear_workgroup(wid, nwg) * 64u + lid;
    let n_coarse = params.coarse.x * params.coarse.y;
    let n_words = n_coarse * params.n_chunks;
    if (idx >= n_words) {
        return;
    }
    let chunk = idx % params.n_chunks;
    if (chunk == 0u) {
        coarse_lists[idx / params.n_chunks] = mask_offsets[idx];
    }
    if (idx == 0u) {
        coarse_lists[n_coarse] = mask_offsets[n_words];
    }
    var m = mask_words[idx];
    var pos = mask_offsets[idx];
    let header = n_coarse + 1u;
    while (m != 0u) {
        let b = firstTrailingBit(m);
        m = m & (m - 1u);
        if (pos < params.coarse_capacity) {
            coarse_lists[header + pos] = params.light_begin + chunk * 32u + b;
        }
        pos += 1u;
    }
}
