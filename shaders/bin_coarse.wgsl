// Coarse binning (compute): every point/spot light into the coarse tiles it can reach, as ordered bit masks, then compact lists.
//
// 1. `mask`: one thread per light of the batch. The light's projected sphere
//    gives the coarse tiles to test (cost grows with lights plus overlaps);
//    each tile the light meets (shared/cull.wgsl) gets the light's bit in the
//    mask word of (tile, chunk of 32 lights): masks[tile · n_chunks + chunk].
// 2. `block_sums`: one thread per block of COARSE_BLOCK mask words (in tile
//    order, then chunk order) counts the block's bits; an exclusive scan of
//    those counts (scan.wgsl) gives each block its first list position.
// 3. `fill`: one thread per block walks its words in order from there and
//    writes each word's lights, and each tile's list offset where the tile's
//    first word falls in the block. So each coarse list is strictly ascending
//    by light index whatever the thread timing: the same frame twice is
//    bit-identical.
// Steps 2 and 3 work per block, not per mask word: the words are tiles × chunks
// (2.9 M at 100,000 lights, 1280×720), nearly all zero, and a thread each for the
// scan and the fill cost 35 ms of the binning pass's 44–49 (sphere, 2026-12-18).
// A thread's walk is at most COARSE_BLOCK words and their 32 · COARSE_BLOCK bits,
// inside llvmpipe's 65,535 loop iterations an invocation.
// coarse_lists = [n_coarse + 1 offsets | entries]; nothing is written past
// coarse_capacity, and the CPU reads the total (block_offsets[n_blocks]) back to
// detect an overflow.

#include "shared/types.wgsl"
#include "shared/cull.wgsl"

@group(0) @binding(0) var<uniform> params: BinParams;
@group(0) @binding(1) var<storage, read> cull_lights: array<CullLight>;
@group(0) @binding(2) var<storage, read> coarse_bounds: array<TileBounds>;
@group(0) @binding(3) var<storage, read_write> masks: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read> mask_words: array<u32>;
@group(0) @binding(5) var<storage, read> block_offsets: array<u32>;
@group(0) @binding(6) var<storage, read_write> coarse_lists: array<u32>;
@group(0) @binding(7) var<storage, read_write> block_counts: array<u32>;

fn n_words() -> u32 {
    return params.coarse.x * params.coarse.y * params.n_chunks;
}

fn n_blocks() -> u32 {
    return (n_words() + COARSE_BLOCK - 1u) / COARSE_BLOCK;
}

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
fn block_sums(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let block = linear_workgroup(wid, nwg) * 64u + lid;
    if (block >= n_blocks()) {
        return;
    }
    let begin = block * COARSE_BLOCK;
    let end = min(begin + COARSE_BLOCK, n_words());
    var sum = 0u;
    for (var i = begin; i < end; i++) {
        sum += countOneBits(mask_words[i]);
    }
    block_counts[block] = sum;
}

@compute @workgroup_size(64, 1, 1)
fn fill(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let block = linear_workgroup(wid, nwg) * 64u + lid;
    let nb = n_blocks();
    if (block >= nb) {
        return;
    }
    let n_coarse = params.coarse.x * params.coarse.y;
    let header = n_coarse + 1u;
    let begin = block * COARSE_BLOCK;
    let end = min(begin + COARSE_BLOCK, n_words());
    var pos = block_offsets[block];
    var chunk = begin % params.n_chunks;
    var tile = begin / params.n_chunks;
    for (var i = begin; i < end; i++) {
        if (chunk == 0u) {
            coarse_lists[tile] = pos;
        }
        var m = mask_words[i];
        while (m != 0u) {
            let b = firstTrailingBit(m);
            m = m & (m - 1u);
            if (pos < params.coarse_capacity) {
                coarse_lists[header + pos] = params.light_begin + chunk * 32u + b;
            }
            pos += u32(pos != 0xffffffffu); // a saturated offset stays "too many"
        }
        chunk += 1u;
        if (chunk == params.n_chunks) {
            chunk = 0u;
            tile += 1u;
        }
    }
    if (block + 1u == nb) {
        coarse_lists[n_coarse] = block_offsets[nb];
    }
}
