// Tile bounds (compute): the view-space box and covered-pixel count of every fine tile, then of every coarse tile.
//
// `from_pixels`: one thread per fine tile (64 tiles a workgroup) folds the
// G-buffer positions of its pixels into a box: no shared memory and no
// barriers, which llvmpipe runs slowly (an 8×8 workgroup per tile reducing in
// shared memory took 71–95 ms at 1280×720, tile 16). Uncovered pixels (position
// w = 0) are skipped, so a tile that spans foreground and sky is bounded by
// its geometry alone.
// `merge`: one 64-thread workgroup per coarse tile folds its fine tiles' boxes.
// Min and max are exact in f32, so the boxes hold every covered position.
// A fine tile also gets a slab along the normal of its centre pixel (the
// coarse tiles get none: their axis is zero).
// COMPACT: the G-buffer is depth + octahedral normal; positions are decoded
// exactly as the lighting pass decodes them (shared/gbuffer_compact.wgsl).

#include "shared/types.wgsl"
#include "shared/cull.wgsl"
#if COMPACT
#include "shared/gbuffer_compact.wgsl"
#endif

@group(0) @binding(0) var<uniform> params: BinParams;
@group(0) @binding(1) var gb_position: texture_2d<u32>;
@group(0) @binding(2) var<storage, read_write> fine_bounds: array<TileBounds>;
@group(0) @binding(3) var<storage, read_write> coarse_bounds: array<TileBounds>;
@group(0) @binding(4) var gb_normal: texture_2d<u32>;

const BIG: f32 = 3.0e38;

// The view-space position at px with w = 1, or w = 0 where nothing was drawn.
fn surface_point(px: vec2<u32>) -> vec4<f32> {
    let g = textureLoad(gb_position, vec2<i32>(px), 0);
#if COMPACT
    let p = compact_position(px, params.size, params.proj_scale, params.proj_offset, params.ortho != 0u, bitcast<f32>(g.x));
    return vec4<f32>(p, select(0.0, 1.0, g.y != 0u));
#else
    return vec4<f32>(bitcast<vec3<f32>>(g.xyz), select(0.0, 1.0, g.w != 0u));
#endif
}

var<workgroup> wg_lo: array<vec3<f32>, 64>;
var<workgroup> wg_hi: array<vec3<f32>, 64>;
var<workgroup> wg_covered: array<u32, 64>;
var<workgroup> wg_slab: array<vec2<f32>, 64>;

// Folds the 64 per-thread boxes into slot 0.
fn reduce(lid: u32) {
    for (var stride = 32u; stride > 0u; stride = stride >> 1u) {
        workgroupBarrier();
        if (lid < stride) {
            wg_lo[lid] = min(wg_lo[lid], wg_lo[lid + stride]);
            wg_hi[lid] = max(wg_hi[lid], wg_hi[lid + stride]);
            wg_covered[lid] = wg_covered[lid] + wg_covered[lid + stride];
            wg_slab[lid] = vec2<f32>(min(wg_slab[lid].x, wg_slab[lid + stride].x), max(wg_slab[lid].y, wg_slab[lid + stride].y));
        }
    }
    workgroupBarrier();
}

fn write_bounds(covered: u32, lo: vec3<f32>, hi: vec3<f32>, axis: vec3<f32>, slab: vec2<f32>) -> TileBounds {
    var b: TileBounds;
    b.covered = covered;
    b.axis = vec3<f32>(0.0);
    b.slab_lo = 0.0;
    b.slab_hi = 0.0;
    b.depth_mask = 0xffffffffu;
    if (covered == 0u) {
        b.lo = vec3<f32>(BIG);
        b.hi = vec3<f32>(-BIG);
    } else {
        b.lo = lo;
        b.hi = hi;
        if (any(axis != vec3<f32>(0.0))) {
            b.axis = axis;
            b.slab_lo = slab.x;
            b.slab_hi = slab.y;
        }
    }
    return b;
}

@compute @workgroup_size(64, 1, 1)
fn from_pixels(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let t = linear_workgroup(wid, nwg) * 64u + lid;
    if (t >= params.tiles.x * params.tiles.y) {
        return;
    }
    let origin = vec2<u32>(t % params.tiles.x, t / params.tiles.x) * params.tile_size;
    let end = min(origin + vec2<u32>(params.tile_size), params.size);
    let centre = vec2<i32>(min(origin + vec2<u32>(params.tile_size / 2u), params.size - 1u));
    let nm = textureLoad(gb_normal, centre, 0);
    var axis = vec3<f32>(0.0);
#if COMPACT
    if (nm.y != BACKGROUND) {
        axis = oct_decode(nm.x);
    }
#else
    if (nm.w != BACKGROUND) {
        axis = bitcast<vec3<f32>>(nm.xyz);
    }
#endif
    var lo = vec3<f32>(BIG);
    var hi = vec3<f32>(-BIG);
    var slab = vec2<f32>(BIG, -BIG);
    var covered = 0u;
    for (var y = origin.y; y < end.y; y++) {
        for (var x = origin.x; x < end.x; x++) {
            let p = surface_point(vec2<u32>(x, y));
            if (p.w != 0.0) {
                lo = min(lo, p.xyz);
                hi = max(hi, p.xyz);
                let d = dot(p.xyz, axis);
                slab = vec2<f32>(min(slab.x, d), max(slab.y, d));
                covered += 1u;
            }
        }
    }
    var b = write_bounds(covered, lo, hi, axis, slab);
    if (covered != 0u) {
        // Second look at the pixels: which depth slices between the box's z bounds they occupy.
        var mask = 0u;
        for (var y = origin.y; y < end.y; y++) {
            for (var x = origin.x; x < end.x; x++) {
                let p = surface_point(vec2<u32>(x, y));
                if (p.w != 0.0) {
                    mask |= 1u << u32(depth_slice(p.z, lo.z, hi.z));
                }
            }
        }
        b.depth_mask = mask;
    }
    fine_bounds[t] = b;
}

@compute @workgroup_size(64, 1, 1)
fn merge(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let t = linear_workgroup(wid, nwg);
    if (t >= params.coarse.x * params.coarse.y) {
        return;
    }
    let ratio = params.coarse_size / params.tile_size;
    let first = vec2<u32>(t % params.coarse.x, t / params.coarse.x) * ratio;
    let last = min(first + vec2<u32>(ratio), params.tiles);
    let span = last - first;
    var lo = vec3<f32>(BIG);
    var hi = vec3<f32>(-BIG);
    var covered = 0u;
    for (var i = lid; i < span.x * span.y; i += 64u) {
        let ft = first + vec2<u32>(i % span.x, i / span.x);
        let b = fine_bounds[ft.y * params.tiles.x + ft.x];
        if (b.covered != 0u) {
            lo = min(lo, b.lo);
            hi = max(hi, b.hi);
            covered += b.covered;
        }
    }
    wg_lo[lid] = lo;
    wg_hi[lid] = hi;
    wg_covered[lid] = covered;
    wg_slab[lid] = vec2<f32>(0.0);
    reduce(lid);
    if (lid == 0u) {
        coarse_bounds[t] = write_bounds(wg_covered[0], wg_lo[0], wg_hi[0], vec3<f32>(0.0), vec2<f32>(0.0));
    }
}
