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
// params.culling (src/binning/mod.rs `Culling`): CULLING_DEPTH_MASK as above;
// CULLING_TILES bounds a tile by the box of its frustum between its covered
// pixels' depths (no slab, no mask); CULLING_CLUSTERS gives every cell (tile ×
// depth slice) the box of its frustum slab from the slice table, covered or not,
// without reading a pixel.
// params.auto_slices ≠ 0 (Culling::Auto): each tile also adds its depth spread to
// auto_stats (add_auto_statistic), whichever strategy the frame runs.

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
// Culling::Auto's statistic (src/binning/auto.rs): Σ covered pixels × occupied slices as a
// 64-bit sum (low, high), then Σ covered pixels. Integer sums: the same in any order.
@group(0) @binding(5) var<storage, read_write> auto_stats: array<atomic<u32>, 3>;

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

// The pixel rectangle of tile t: (x0, y0, x1, y1), last pixel inclusive (bin_fine.wgsl's tile_rect).
fn bounds_rect(t: u32) -> vec4<f32> {
    let o = vec2<u32>(t % params.tiles.x, t / params.tiles.x) * params.tile_size;
    let e = min(o + vec2<u32>(params.tile_size), params.size) - 1u;
    return vec4<f32>(vec2<f32>(o), vec2<f32>(e) + 1.0);
}

// v moved away from zero by 2⁻²⁰ of itself, towards −∞ (lo) or +∞ (hi): products only,
// so that no compiler fuses them differently from the CPU mirror.
fn grow_lo(v: f32) -> f32 {
    return v * select(0x1.00001p+0, 0x1.ffffep-1, v > 0.0);
}

fn grow_hi(v: f32) -> f32 {
    return v * select(0x1.ffffep-1, 0x1.00001p+0, v > 0.0);
}

// Frustum boxes are clamped to ±BOX_LIMIT: the last slice to infinity (3e38) would give
// ±inf, and the spot test's lengths and squares overflow f32 past some 1e19. Lights lie
// within 1e18 of the camera (MAX_LIGHT_DISTANCE), so clamping moves every bound towards
// the light: a light reaches the clamped box wherever it reaches the whole one.
const BOX_LIMIT: f32 = 4.0e18;

// The box of tile t's frustum (its side planes widened by half a pixel) between depths
// w0 ≤ w1 along −Z, grown by 2⁻²⁰ and clamped: it holds every point of that frustum slab
// a light can reach.
fn frustum_box(t: u32, w0: f32, w1: f32) -> TileBounds {
    let s = frustum_slopes(bounds_rect(t), params);
    var lo: vec3<f32>;
    var hi: vec3<f32>;
    if (params.ortho != 0u) {
        lo = vec3<f32>(s.x, s.z, -w1);
        hi = vec3<f32>(s.y, s.w, -w0);
    } else {
        lo = vec3<f32>(min(s.x * w0, s.x * w1), min(s.z * w0, s.z * w1), -w1);
        hi = vec3<f32>(max(s.y * w0, s.y * w1), max(s.w * w0, s.w * w1), -w0);
    }
    var b: TileBounds;
    let limit = vec3<f32>(BOX_LIMIT);
    b.lo = clamp(vec3<f32>(grow_lo(lo.x), grow_lo(lo.y), grow_lo(lo.z)), -limit, limit);
    b.hi = clamp(vec3<f32>(grow_hi(hi.x), grow_hi(hi.y), grow_hi(hi.z)), -limit, limit);
    b.covered = 1u;
    b.axis = vec3<f32>(0.0);
    b.slab_lo = 0.0;
    b.slab_hi = 0.0;
    b.depth_mask = 0xffffffffu;
    return b;
}

// Boundary k of the slice table, read in place (slice_bound takes the params by value,
// which llvmpipe copies at every call: per pixel, that made this pass 7× slower).
fn table_bound(k: u32) -> f32 {
    return params.slice_table[k >> 2u][k & 3u];
}

// shared/cull.wgsl's slice_of over params.auto_slices slices, reading the table in place.
fn auto_slice_of(w: f32) -> u32 {
    var lo = 0u;
    var hi = params.auto_slices;
    for (var i = 0u; i < 6u; i++) {
        if (hi - lo > 1u) {
            let mid = (lo + hi) / 2u;
            if (w >= table_bound(mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    return lo;
}

// Adds tile t's covered pixels times the slices of the cluster grid (params.auto_slices of
// the slice table) they occupy, and its covered pixels, to auto_stats; z_lo ≤ z_hi are the
// tile's covered pixels' view-space z bounds. Made only when Culling::Auto asks
// (src/binning/auto.rs has the CPU twin). A pixel's slice lies between those of the tile's
// depth bounds (slice_of is monotonic), so it is found by stepping up from the nearest
// one: the comparisons slice_of makes, one or two a pixel instead of six.
fn add_auto_statistic(t: u32, z_lo: f32, z_hi: f32) {
    let first = auto_slice_of(-z_hi);
    let last = auto_slice_of(-z_lo);
    let origin = vec2<u32>(t % params.tiles.x, t / params.tiles.x) * params.tile_size;
    let end = min(origin + vec2<u32>(params.tile_size), params.size);
    var mask = 0u;
    var covered = 0u;
    for (var y = origin.y; y < end.y; y++) {
        for (var x = origin.x; x < end.x; x++) {
            let p = surface_point(vec2<u32>(x, y));
            if (p.w != 0.0) {
                var k = first;
                while (k < last && -p.z >= table_bound(k + 1u)) {
                    k++;
                }
                mask |= 1u << k;
                covered += 1u;
            }
        }
    }
    if (covered != 0u) {
        let add = covered * countOneBits(mask);
        let before = atomicAdd(&auto_stats[0], add);
        // The low word wrapped: carry (each wrap is seen by the one add that made it).
        if (before + add < before) {
            atomicAdd(&auto_stats[1], 1u);
        }
        atomicAdd(&auto_stats[2], covered);
    }
}

@compute @workgroup_size(64, 1, 1)
fn from_pixels(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let t = linear_workgroup(wid, nwg) * 64u + lid;
    let n_tiles = params.tiles.x * params.tiles.y;
    if (t >= n_tiles * params.slices) {
        return;
    }
    if (params.culling == CULLING_CLUSTERS) {
        // Cell t: slice t / n_tiles of tile t % n_tiles.
        let k = t / n_tiles;
        fine_bounds[t] = frustum_box(t % n_tiles, slice_bound(params, k), slice_bound(params, k + 1u));
        if (params.auto_slices != 0u && k == 0u) {
            // The tile's depth bounds, which a cluster frame does not otherwise read.
            let origin = vec2<u32>(t % params.tiles.x, t / params.tiles.x) * params.tile_size;
            let end = min(origin + vec2<u32>(params.tile_size), params.size);
            var z = vec2<f32>(BIG, -BIG);
            for (var y = origin.y; y < end.y; y++) {
                for (var x = origin.x; x < end.x; x++) {
                    let p = surface_point(vec2<u32>(x, y));
                    if (p.w != 0.0) {
                        z = vec2<f32>(min(z.x, p.z), max(z.y, p.z));
                    }
                }
            }
            if (z.x <= z.y) {
                add_auto_statistic(t, z.x, z.y);
            }
        }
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
    if (params.culling == CULLING_TILES) {
        var b = write_bounds(covered, lo, hi, vec3<f32>(0.0), slab);
        if (covered != 0u) {
            // The frustum between the pixels' depths; z as the pixels give it (min and max are exact).
            b = frustum_box(t, -hi.z, -lo.z);
            b.lo.z = lo.z;
            b.hi.z = hi.z;
            b.covered = covered;
        }
        fine_bounds[t] = b;
        return;
    }
    if (params.auto_slices != 0u && covered != 0u) {
        add_auto_statistic(t, lo.z, hi.z);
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
    // Every cell of the fine tiles: slice by slice for clusters.
    let cells = span.x * span.y;
    let n_tiles = params.tiles.x * params.tiles.y;
    for (var i = lid; i < cells * params.slices; i += 64u) {
        let j = i % cells;
        let ft = first + vec2<u32>(j % span.x, j / span.x);
        let b = fine_bounds[(i / cells) * n_tiles + ft.y * params.tiles.x + ft.x];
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
