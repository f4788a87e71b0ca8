// Light culling shared by the tile-bounds and binning passes: structs and the tests that decide whether a light can reach a tile.
//
// Mirror: src/binning/mirror.rs runs these tests in f32 on the CPU, line by line.
// A light is listed for a tile when its influence sphere reaches the tile's
// view-space box; a spot light whose ambient cannot reach ε there is further
// tested by its outer cone against the box (Wronski's "Cull that cone!", 2016,
// with the box's support in place of its bounding sphere). Both tests are conservative: the CPU inflates every
// radius so that f32 rounding never drops a light the f64 exact set holds.

// A radius at least this large reaches everywhere (the CPU writes 3e38 for "infinite").
const BIG_RADIUS: f32 = 1.0e30;

// Per-batch constants of the tile bounds and binning passes.
struct BinParams {
    // proj[0][0] and proj[1][1]: NDC per view-space unit (orthographic) or per unit of x/−z (perspective).
    proj_scale: vec2<f32>,
    // NDC where u = 0 (an off-centre projection: TAA jitter, a VR eye): NDC = proj_scale·u + proj_offset.
    proj_offset: vec2<f32>,
    // Distance of the near plane along −Z.
    near: f32,
    ortho: u32,
    // Render size in pixels.
    size: vec2<u32>,
    // Fine tile side in pixels (8, 16 or 32) and coarse tile side (a power-of-two multiple of it).
    tile_size: u32,
    coarse_size: u32,
    // Fine and coarse tile grids.
    tiles: vec2<u32>,
    coarse: vec2<u32>,
    // This batch's lights: indices light_begin .. light_begin + light_count of the local-light arrays.
    light_begin: u32,
    light_count: u32,
    // ceil(light_count / 32): one mask word per (coarse tile, chunk of 32 lights).
    n_chunks: u32,
    // Entries the coarse and fine list buffers hold after their headers.
    coarse_capacity: u32,
    fine_capacity: u32,
    // First light of the window of the light arrays bound for this batch (0 unless the lights
    // pass the storage-binding limit): light i is at index i − light_base of cull_lights and local_lights.
    light_base: u32,
    // Where the lighting pass's overflow path finds this batch's data in the fine list buffer
    // (u32 indices past the fine lists; src/gpu/tiles.rs ListLayout): each fine tile's bounds
    // (16 words a tile), the coarse masks (n_chunks words per coarse tile), the batch's culling
    // records (12 words a light, from light_begin).
    bounds_base: u32,
    mask_base: u32,
    cull_base: u32,
    // What the tile-bounds pass bounds: CULLING_DEPTH_MASK, CULLING_TILES or CULLING_CLUSTERS.
    culling: u32,
    // Depth slices per tile: 1, or the clusters' count; fine cell c = slice · tiles.x·tiles.y + tile.
    slices: u32,
    // Culling::Auto: the slices of slice_table its statistic counts (tile_bounds.wgsl); 0: none.
    auto_slices: u32,
    _pad3: u32,
    _pad4: u32,
    // The clusters' slice boundaries (depths along −Z, ascending, slices + 1 of them; src/binning/slices.rs).
    slice_table: array<vec4<f32>, 9>,
}

const CULLING_DEPTH_MASK: u32 = 0u;
const CULLING_TILES: u32 = 1u;
const CULLING_CLUSTERS: u32 = 2u;

// Boundary k of the slice table.
fn slice_bound(params: BinParams, k: u32) -> f32 {
    return params.slice_table[k >> 2u][k & 3u];
}

// The slice holding depth w (= −z): the k with bound k ≤ w < bound k + 1, clamped to the
// first and last slice. Comparisons only, as src/binning/slices.rs, so both agree at every edge.
fn slice_of(params: BinParams, w: f32) -> u32 {
    var lo = 0u;
    var hi = params.slices;
    // Six halvings cover the 32 slices a table holds at most.
    for (var i = 0u; i < 6u; i++) {
        if (hi - lo > 1u) {
            let mid = (lo + hi) / 2u;
            if (w >= slice_bound(params, mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    return lo;
}

// View-space box of the covered pixels of one tile, and a slab along one normal that holds them too:
// a tile of a tilted floor has a deep box but a thin slab, so a light above the floor that
// reaches the box's empty corner is still culled.
struct TileBounds {
    lo: vec3<f32>,
    // Pixels of the tile that geometry covers; 0 = an empty tile (no lights, no lighting work).
    covered: u32,
    hi: vec3<f32>,
    // min over the covered pixels of dot(p, axis)
    slab_lo: f32,
    // The G-buffer normal at the tile's centre pixel; zero (no slab test) when that pixel is uncovered.
    axis: vec3<f32>,
    slab_hi: f32,
    // "2.5D culling": bit k set when a covered pixel's depth lies in slice k of 32 between
    // lo.z and hi.z, so a tile that spans a foreground object and the floor behind it does
    // not take the lights of the empty depths between them. All ones for coarse tiles.
    depth_mask: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// The depth slice of z in a tile spanning [z0, z1] (32 slices).
fn depth_slice(z: f32, z0: f32, z1: f32) -> i32 {
    let scale = 32.0 / max(z1 - z0, 1e-30);
    return clamp(i32(floor((z - z0) * scale)), 0, 31);
}

// Does the sphere's depth range [cz − r, cz + r] meet a slice the tile's pixels occupy?
// One slice of margin on each side covers the rounding of the slice arithmetic.
fn depth_mask_meets(cz: f32, r: f32, b: TileBounds) -> bool {
    if (b.depth_mask == 0xffffffffu || r >= BIG_RADIUS) {
        return true;
    }
    let s0 = max(depth_slice(cz - r, b.lo.z, b.hi.z) - 1, 0);
    let s1 = min(depth_slice(cz + r, b.lo.z, b.hi.z) + 1, 31);
    let width = u32(s1 - s0 + 1);
    var range = 0xffffffffu;
    if (width < 32u) {
        range = ((1u << width) - 1u) << u32(s0);
    }
    return (b.depth_mask & range) != 0u;
}

// Does the sphere (c, r) reach the box [lo, hi]?
fn sphere_meets_box(c: vec3<f32>, r: f32, lo: vec3<f32>, hi: vec3<f32>) -> bool {
    if (r < 0.0) {
        return false;
    }
    let d = max(max(lo - c, c - hi), vec3<f32>(0.0));
    return dot(d, d) <= r * r;
}

// Can the spot's cone (apex, unit axis, half-angle via cos/sin, length) reach the box [lo, hi]?
// Each test is a plane the cone lies behind, with the box's support in that plane's normal
// (the box's half-extents e against |n|): the tangent plane of the cone nearest the box's
// centre, the apex's plane, the plane at the cone's length. Against the box's bounding sphere
// (Wronski's test, where the support is |e| in every direction) this drops the spots whose cone
// passes a long, thin box's corner (docs/binning.md, "Spot lights": 2.8 to 5.3 % fewer entries on
// the stress scene when its spots have no ambient, which the cone does not cut).
fn cone_meets_box(apex: vec3<f32>, axis: vec3<f32>, cos_a: f32, sin_a: f32, len: f32, lo: vec3<f32>, hi: vec3<f32>) -> bool {
    let e = 0.5 * (hi - lo);
    let c = 0.5 * (lo + hi);
    let v = c - apex;
    let v1 = dot(v, axis);
    // The margin covers the rounding of the lines below, and of c and v where the box and the
    // apex are far from the eye.
    let margin = 1e-5 * (length(v) + length(e)) + 4e-6 * (length(apex) + length(c));
    let along = dot(abs(axis), e);
    if (v1 + along < -margin || v1 - along > len + margin) {
        return false;
    }
    // Orthogonalised twice: once leaves an along-axis part of a few ulps of |v|, which tilts
    // the plane past the margin for a narrow cone.
    let p1 = v - v1 * axis;
    let perp = p1 - dot(p1, axis) * axis;
    let pl = length(perp);
    if (pl <= margin) {
        // The centre is on the axis: no tangent plane separates it.
        return true;
    }
    // The outward normal of the tangent plane through the apex nearest the centre (unit); the cone lies where dot(p − apex, n) ≤ 0.
    let n = (cos_a / pl) * perp - sin_a * axis;
    return dot(v, n) - dot(abs(n), e) <= margin;
}

// The binning test: can `light` contribute more than ε to a covered pixel of the tile?
fn light_meets_tile(light: CullLight, b: TileBounds) -> bool {
    if (b.covered == 0u) {
        return false;
    }
    if (!sphere_meets_box(light.center, light.radius, b.lo, b.hi)) {
        return false;
    }
    // The slab: the sphere's extent along the axis must overlap the pixels'. The margin covers
    // the f32 rounding of both dot products.
    let dc = dot(light.center, b.axis);
    let tol = 4e-6 * (length(light.center) + light.radius + length(max(abs(b.lo), abs(b.hi))));
    if (dc - light.radius > b.slab_hi + tol || dc + light.radius < b.slab_lo - tol) {
        return false;
    }
    if (!depth_mask_meets(light.center.z, light.radius, b)) {
        return false;
    }
#if HAS_SPOT
    if (light.kind == LIGHT_SPOT && !sphere_meets_box(light.center, light.ambient_radius, b.lo, b.hi)) {
        return cone_meets_box(light.center, light.axis, light.cos_outer, light.sin_outer, light.radius, b.lo, b.hi);
    }
#endif
    return true;
}

// The side planes of the pixel rectangle [x0, x1] × [y0, y1] (pixels, y down), widened by half a
// pixel: (sx0, sx1, sy0, sy1) in u = x/−z (perspective) or x (orthographic), and the same for y.
fn frustum_slopes(rect: vec4<f32>, params: BinParams) -> vec4<f32> {
    let size = vec2<f32>(params.size);
    // NDC of the edges; x to the right, y up.
    let nx0 = (rect.x - 0.5) / size.x * 2.0 - 1.0;
    let nx1 = (rect.z + 0.5) / size.x * 2.0 - 1.0;
    let ny0 = 1.0 - (rect.w + 0.5) / size.y * 2.0;
    let ny1 = 1.0 - (rect.y - 0.5) / size.y * 2.0;
    let sx0 = (nx0 - params.proj_offset.x) / params.proj_scale.x;
    let sx1 = (nx1 - params.proj_offset.x) / params.proj_scale.x;
    let sy0 = (ny0 - params.proj_offset.y) / params.proj_scale.y;
    let sy1 = (ny1 - params.proj_offset.y) / params.proj_scale.y;
    return vec4<f32>(sx0, sx1, sy0, sy1);
}

// Does the sphere (c, r) meet the frustum of the pixel rectangle [x0, x1] × [y0, y1] (pixels, y down)?
// Its four side planes, widened by half a pixel, through the eye (perspective) or parallel to −Z (orthographic).
fn sphere_meets_frustum(c: vec3<f32>, r: f32, rect: vec4<f32>, params: BinParams) -> bool {
    if (r >= BIG_RADIUS) {
        return true;
    }
    let s = frustum_slopes(rect, params);
    let sx0 = s.x;
    let sx1 = s.y;
    let sy0 = s.z;
    let sy1 = s.w;
    let rm = r * 1.00001 + 1e-6 * length(c);
    if (params.ortho != 0u) {
        return c.x + rm >= sx0 && c.x - rm <= sx1 && c.y + rm >= sy0 && c.y - rm <= sy1;
    }
    // Inside where x/(−z) ≥ sx0: x + sx0·z ≥ 0, and so on; n is not unit, so r scales by |n|.
    let left = c.x + sx0 * c.z + rm * sqrt(1.0 + sx0 * sx0);
    let right = -c.x - sx1 * c.z + rm * sqrt(1.0 + sx1 * sx1);
    let bottom = c.y + sy0 * c.z + rm * sqrt(1.0 + sy0 * sy0);
    let top = -c.y - sy1 * c.z + rm * sqrt(1.0 + sy1 * sy1);
    return left >= 0.0 && right >= 0.0 && bottom >= 0.0 && top >= 0.0;
}

// A linear workgroup index from a 2D dispatch (one dimension holds at most 65535 workgroups).
fn linear_workgroup(wid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return wid.x + wid.y * nwg.x;
}

// Range of a/w over the disc (ca, cw, r) cut by w ≥ near (w = −z, the depth in front of the eye): the
// projected extent of a sphere along one screen axis (Mara & McGuire, JCGT 2013, per axis). Empty: x > y.
fn perspective_extent(ca: f32, cw: f32, r: f32, near: f32) -> vec2<f32> {
    if (cw + r < near) {
        return vec2<f32>(1.0, -1.0);
    }
    let d2 = ca * ca + cw * cw;
    if (r >= BIG_RADIUS || d2 <= r * r) {
        return vec2<f32>(-BIG_RADIUS, BIG_RADIUS);
    }
    var lo = BIG_RADIUS;
    var hi = -BIG_RADIUS;
    let t = sqrt(d2 - r * r);
    let dn = near - cw;
    // Without a chord the whole disc is in front: both tangent points count even where
    // rounding (pw cancels when |ca| ≫ near) puts one just behind the near plane.
    let no_chord = dn * dn >= r * r;
    for (var s = -1.0; s <= 1.0; s += 2.0) {
        // Tangent point of the line from the eye: (t/d²)·(t·ca − s·r·cw, t·cw + s·r·ca).
        let pa = t * (t * ca - s * r * cw) / d2;
        let pw = t * (t * cw + s * r * ca) / d2;
        if (pw > 0.0 && (pw >= near || no_chord)) {
            lo = min(lo, pa / pw);
            hi = max(hi, pa / pw);
        }
    }
    if (!no_chord) {
        // Where the circle crosses the near plane.
        let h = sqrt(r * r - dn * dn);
        lo = min(lo, (ca - h) / near);
        hi = max(hi, (ca + h) / near);
    }
    return vec2<f32>(lo, hi);
}

// Conservative pixel rectangle (x0, y0, x1, y1) the sphere can cover; empty when x0 > x1.
fn light_pixel_rect(c: vec3<f32>, r: f32, params: BinParams) -> vec4<f32> {
    if (r < 0.0) {
        return vec4<f32>(1.0, 1.0, -1.0, -1.0);
    }
    var ex: vec2<f32>;
    var ey: vec2<f32>;
    if (params.ortho != 0u) {
        if (-c.z + r < params.near) {
            return vec4<f32>(1.0, 1.0, -1.0, -1.0);
        }
        ex = vec2<f32>(c.x - r, c.x + r);
        ey = vec2<f32>(c.y - r, c.y + r);
    } else {
        ex = perspective_extent(c.x, -c.z, r, params.near);
        ey = perspective_extent(c.y, -c.z, r, params.near);
        if (ex.x > ex.y || ey.x > ey.y) {
            return vec4<f32>(1.0, 1.0, -1.0, -1.0);
        }
    }
    let size = vec2<f32>(params.size);
    let sx = clamp(ex * params.proj_scale.x + params.proj_offset.x, vec2<f32>(-4.0), vec2<f32>(4.0));
    let sy = clamp(ey * params.proj_scale.y + params.proj_offset.y, vec2<f32>(-4.0), vec2<f32>(4.0));
    // NDC → pixels (y down), one pixel of margin for the rounding of the lines above.
    let x0 = (sx.x + 1.0) * 0.5 * size.x - 1.0;
    let x1 = (sx.y + 1.0) * 0.5 * size.x + 1.0;
    let y0 = (1.0 - sy.y) * 0.5 * size.y - 1.0;
    let y1 = (1.0 - sy.x) * 0.5 * size.y + 1.0;
    return vec4<f32>(x0, y0, x1, y1);
}

// The tiles (of `tile` pixels, `grid` of them) the pixel rectangle touches: (tx0, ty0, tx1, ty1) inclusive; empty when tx0 > tx1.
fn rect_tiles(rect: vec4<f32>, tile: u32, grid: vec2<u32>, size: vec2<u32>) -> vec4<u32> {
    let s = vec2<f32>(size);
    if (rect.x > rect.z || rect.z < 0.0 || rect.w < 0.0 || rect.x >= s.x || rect.y >= s.y) {
        return vec4<u32>(1u, 1u, 0u, 0u);
    }
    let lo = vec2<u32>(max(rect.xy, vec2<f32>(0.0))) / tile;
    let hi = min(vec2<u32>(min(rect.zw, s - 1.0)) / tile, grid - 1u);
    return vec4<u32>(lo, hi);
}
