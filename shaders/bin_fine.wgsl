// Fine binning (compute): each fine cell (a tile, or a cluster: tile × depth slice) tests the lights of its coarse tile's list against its own bounds; count, then ordered fill.
//
// One invocation per fine tile walks its coarse tile's list in order (`count`
// and `fill`; for a batch of more than FLAT_WALK lights, `count_long` and `fill_long`).
// `count` writes how many pass; an exclusive scan (scan.wgsl) turns the
// counts into the header of fine_lists = [n_tiles + 1 offsets | entries];
// `fill` repeats the same tests and writes the passing lights in list order,
// so each fine list is strictly ascending like its parent.
// Entries past fine_capacity are not written; the CPU reads the total back
// (a frame or more late) and grows the buffer for later frames. A fine tile
// whose coarse list was cut short by coarse_capacity counts 0xffffffff: the
// saturating scan then puts its list's end (and every later tile's) past
// fine_capacity, which is how the lighting pass knows to walk the coarse mask
// instead (shaders/lighting.wgsl, overflow path); its own list would look whole.

#include "shared/types.wgsl"
#include "shared/cull.wgsl"

@group(0) @binding(0) var<uniform> params: BinParams;
@group(0) @binding(1) var<storage, read> cull_lights: array<CullLight>;
@group(0) @binding(2) var<storage, read> coarse_lists: array<u32>;
@group(0) @binding(3) var<storage, read> fine_bounds: array<TileBounds>;
@group(0) @binding(4) var<storage, read_write> fine_counts: array<u32>;
@group(0) @binding(5) var<storage, read_write> fine_lists: array<u32>;
// The lighting overflow fix-up's indirect dispatch size (see `overflow_args`).
@group(0) @binding(7) var<storage, read_write> overflow_args: array<u32>;

struct Parent {
    begin: u32,
    end: u32,
    // The coarse list was cut short by coarse_capacity.
    cut: bool,
}

// Fine cells: tiles, or (clusters) tiles × slices, cell c being slice c / tiles of tile c % tiles.
fn n_cells() -> u32 {
    return params.tiles.x * params.tiles.y * params.slices;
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
    p.cut = coarse_lists[ct + 1u] > params.coarse_capacity;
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

// What a fine cell's invocation works from.
struct Cell {
    tile: u32,
    bounds: TileBounds,
    parent: Parent,
}

fn cell(t: u32) -> Cell {
    var c: Cell;
    c.tile = t % (params.tiles.x * params.tiles.y);
    c.bounds = fine_bounds[t];
    c.parent = parent_list(c.tile);
    return c;
}

// The count `count` and `count_long` write, and the flag of a long fine list.
fn store_count(t: u32, n: u32) {
    fine_counts[t] = n;
    // A list longer than the short loops walk: the batch goes to the overflow fix-up. The
    // word past the counts (outside the scan) holds the flag: every invocation that finds
    // one stores the same 1, overflow_dispatch clears it.
    if (n > SHORT_LIST_LIGHTS && n != 0xffffffffu) {
        fine_counts[n_cells()] = 1u;
    }
}

// One invocation per fine cell (64 a workgroup): no shared memory and no barriers,
// which llvmpipe runs slowly. Two versions of the walk, the batch's light count choosing
// (src/passes/binning.rs): `count` and `fill` take one entry a loop iteration, for a batch
// of at most FLAT_WALK lights (a coarse list holds at most the batch's lights, and
// llvmpipe ends an invocation's loops after 65,535 iterations); `count_long` and
// `fill_long` eight an iteration, for a batch of up to MAX_LIGHTS_PER_PASS (448,000).
// Not one shader with both walks, nor the long walk kept for the long lists alone: the
// eight-fold body costs llvmpipe by its code alone, run or not (docs/bench/history.md).

// The count of a cell `fills` leaves out: 0 where no pixel is covered, 0xffffffff (the
// saturating scan's "too many") where the coarse list was cut.
fn unwalked_count(c: Cell) -> u32 {
    return select(0u, 0xffffffffu, c.bounds.covered != 0u);
}

fn walk_count(c: Cell) -> u32 {
    let rect = tile_rect(c.tile);
    var n = 0u;
    for (var k = c.parent.begin; k < c.parent.end; k++) {
        n += u32(passes(k, c.parent.end, c.bounds, rect));
    }
    return n;
}

fn walk_count_long(c: Cell) -> u32 {
    let b = c.bounds;
    let p = c.parent;
    let rect = tile_rect(c.tile);
    var n = 0u;
    var k = p.begin;
    for (; k + 8u <= p.end; k += 8u) {
        n += u32(passes(k, p.end, b, rect)) + u32(passes(k + 1u, p.end, b, rect))
            + u32(passes(k + 2u, p.end, b, rect)) + u32(passes(k + 3u, p.end, b, rect))
            + u32(passes(k + 4u, p.end, b, rect)) + u32(passes(k + 5u, p.end, b, rect))
            + u32(passes(k + 6u, p.end, b, rect)) + u32(passes(k + 7u, p.end, b, rect));
    }
    for (; k < p.end; k++) {
        n += u32(passes(k, p.end, b, rect));
    }
    return n;
}

@compute @workgroup_size(64, 1, 1)
fn count(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let t = linear_workgroup(wid, nwg) * 64u + lid;
    if (t >= n_cells()) {
        return;
    }
    let c = cell(t);
    var n = unwalked_count(c);
    if (fills(c)) {
        n = walk_count(c);
    }
    store_count(t, n);
}

@compute @workgroup_size(64, 1, 1)
fn count_long(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let t = linear_workgroup(wid, nwg) * 64u + lid;
    if (t >= n_cells()) {
        return;
    }
    let c = cell(t);
    var n = unwalked_count(c);
    if (fills(c)) {
        n = walk_count_long(c);
    }
    store_count(t, n);
}

// Writes coarse entry k to the tile's list at *pos if it passes; never past
// this tile's own range `end`: count and fill run the same tests, but were the
// two compiled differently, a borderline light could otherwise spill into the
// next tile's list.
fn emit(k: u32, p_end: u32, b: TileBounds, rect: vec4<f32>, header: u32, end: u32, pos: ptr<function, u32>) {
    if (passes(k, p_end, b, rect)) {
        let at = *pos;
        if (at < params.fine_capacity && at < end) {
            fine_lists[header + at] = coarse_lists[k];
        }
        *pos = at + 1u;
    }
}

// A cell whose list the walks count and write: some pixel covered, the coarse list whole.
fn fills(c: Cell) -> bool {
    return c.bounds.covered != 0u && !c.parent.cut;
}

@compute @workgroup_size(64, 1, 1)
fn fill(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let t = linear_workgroup(wid, nwg) * 64u + lid;
    let n = n_cells();
    if (t >= n) {
        return;
    }
    let c = cell(t);
    if (!fills(c)) {
        return;
    }
    let rect = tile_rect(c.tile);
    let header = n + 1u;
    var pos = fine_lists[t];
    let end = fine_lists[t + 1u];
    for (var k = c.parent.begin; k < c.parent.end; k++) {
        emit(k, c.parent.end, c.bounds, rect, header, end, &pos);
    }
}

@compute @workgroup_size(64, 1, 1)
fn fill_long(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let t = linear_workgroup(wid, nwg) * 64u + lid;
    let n = n_cells();
    if (t >= n) {
        return;
    }
    let c = cell(t);
    if (!fills(c)) {
        return;
    }
    let b = c.bounds;
    let p = c.parent;
    let rect = tile_rect(c.tile);
    let header = n + 1u;
    var pos = fine_lists[t];
    let end = fine_lists[t + 1u];
    var k = p.begin;
    for (; k + 8u <= p.end; k += 8u) {
        emit(k, p.end, b, rect, header, end, &pos);
        emit(k + 1u, p.end, b, rect, header, end, &pos);
        emit(k + 2u, p.end, b, rect, header, end, &pos);
        emit(k + 3u, p.end, b, rect, header, end, &pos);
        emit(k + 4u, p.end, b, rect, header, end, &pos);
        emit(k + 5u, p.end, b, rect, header, end, &pos);
        emit(k + 6u, p.end, b, rect, header, end, &pos);
        emit(k + 7u, p.end, b, rect, header, end, &pos);
    }
    for (; k < p.end; k++) {
        emit(k, p.end, b, rect, header, end, &pos);
    }
}

// One invocation after `fill`: the workgroups of the lighting pass's overflow
// fix-up (shaders/lighting.wgsl, OVERFLOW; 8×8 pixels a workgroup), or none
// when the batch's lists fit and none is longer than SHORT_LIST_LIGHTS (the flag
// `count` left past the counts), so frames whose lists fit do not launch it.
@compute @workgroup_size(1, 1, 1)
fn overflow_dispatch() {
    let over = fine_lists[n_cells()] > params.fine_capacity || fine_counts[n_cells()] != 0u;
    fine_counts[n_cells()] = 0u;
    let groups = (params.size + vec2<u32>(7u)) / 8u;
    overflow_args[0] = select(0u, groups.x, over);
    overflow_args[1] = select(0u, groups.y, over);
    overflow_args[2] = select(0u, 1u, over);
}
