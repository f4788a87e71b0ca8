// Fine binning (compute): each fine tile tests the lights of its coarse tile's list against its own bounds; count, then ordered fill.
//
// One 64-thread workgroup per fine tile walks its coarse tile's list 64
// entries at a time, one entry per thread. `count` writes how many pass;
// an exclusive scan (scan.wgsl) turns the counts into the header of
// fine_lists = [n_tiles + 1 offsets | entries]; `fill` repeats the same tests
// and writes the passing lights in list order through a workgroup prefix sum
// of the pass flags, so each fine list is strictly ascending like its parent.
// Entries past fine_capacity are not written; the CPU reads the total back.

#include "shared/types.wgsl"
#include "shared/cull.wgsl"

@group(0) @binding(0) var<uniform> params: BinParams;
@group(0) @binding(1) var<storage, read> cull_lights: array<CullLight>;
@group(0) @binding(2) var<storage, read> coarse_lists: array<u32>;
@group(0) @binding(3) var<storage, read> fine_bounds: array<TileBounds>;
@group(0) @binding(4) var<storage, read_write> fine_counts: array<u32>;
@group(0) @binding(5) var<storage, read_write> fine_lists: array<u32>;

var<workgroup> wg_flags: array<u32, 64>;

struct Parent {
    begin: u32,
    end: u32,
}

// The coarse list of the coarse tile holding fine tile t (clamped to what was written).
fn parent_list(t: u32) -> Parent {
    let ratio = params.coarse_size / params.tile_size;
    let c = vec2<u32>(t % params.tiles.x, t / params.tiles.x) / ratio;
    let ct = c.y * params.coarse.x + c.x;
    let header = params.coarse.x * params.coarse.y + 1u;
    var p: Parent;
    p.begin = header + coarse_lists[ct];
    p.end = header + min(coarse_lists[ct + 1u], params.coarse_capacity);
    p.begin = min(p.begin, p.end);
    return p;
}

// The pixel rectangle of fine tile t: (x0, y0, x1, y1), last pixel inclusive.
fn tile_rect(t: u32) -> vec4<f32> {
    let o = vec2<u32>(t % params.tiles.x, t / params.tiles.x) * params.tile_size;
    let e = min(o + vec2<u32>(params.tile_size), params.size) - 1u;
    return vec4<f32>(vec2<f32>(o), vec2<f32>(e) + 1.0);
}

fn passes(k: u32, end: u32, b: TileBounds, rect: vec4<f32>) -> bool {
    if (k >= end) {
        return false;
    }
    let light = cull_lights[coarse_lists[k] - params.light_base];
    return light_meets_tile(light, b) && sphere_meets_frustum(light.center, light.radius, rect, params);
}

@compute @workgroup_size(64, 1, 1)
fn count(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let t = linear_workgroup(wid, nwg);
    if (t >= params.tiles.x * params.tiles.y) {
        return;
    }
    let b = fine_bounds[t];
    var n = 0u;
    if (b.covered != 0u) {
        let p = parent_list(t);
        for (var k = p.begin + lid; k < p.end; k += 64u) {
            n += u32(passes(k, p.end, b, tile_rect(t)));
        }
    }
    wg_flags[lid] = n;
    for (var stride = 32u; stride > 0u; stride = stride >> 1u) {
        workgroupBarrier();
        if (lid < stride) {
            wg_flags[lid] += wg_flags[lid + stride];
        }
    }
    if (lid == 0u) {
        fine_counts[t] = wg_flags[0];
    }
}

@compute @workgroup_size(64, 1, 1)
fn fill(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let t = linear_workgroup(wid, nwg);
    let n_tiles = params.tiles.x * params.tiles.y;
    if (t >= n_tiles) {
        return;
    }
    let b = fine_bounds[t];
    if (b.covered == 0u) {
        return;
    }
    let p = parent_list(t);
    let rect = tile_rect(t);
    let header = n_tiles + 1u;
    var pos = fine_lists[t];
    let end = fine_lists[t + 1u];
    for (var base = p.begin; base < p.end; base += 64u) {
        let k = base + lid;
        let hit = passes(k, p.end, b, rect);
        // Inclusive prefix sum of the 64 pass flags (Hillis-Steele).
        wg_flags[lid] = u32(hit);
        for (var stride = 1u; stride < 64u; stride = stride << 1u) {
            workgroupBarrier();
            var v = wg_flags[lid];
            if (lid >= stride) {
                v += wg_flags[lid - stride];
            }
            workgroupBarrier();
            wg_flags[lid] = v;
        }
        workgroupBarrier();
        if (hit) {
            let at = pos + wg_flags[lid] - 1u;
            // Never past this tile's own range: count and fill run the same tests, but
            // were the two compiled differently, a borderline light could otherwise
            // spill into the next tile's list.
            if (at < params.fine_capacity && at < end) {
                fine_lists[header + at] = coarse_lists[k];
            }
        }
        pos += wg_flags[63];
        workgroupBarrier();
    }
}
