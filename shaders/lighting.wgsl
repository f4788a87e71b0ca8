// Lighting (compute): attenuated Blinn-Phong per pixel, accumulated in f32 into the HDR target — every light (brute force) or the pixel's tile list (tiled).
//
// Reads the G-buffer (view-space position bits; normal bits + material index),
// adds I_a⊙K_a, then each directional light, then the point/spot lights in
// ascending index order (all of them, or the tile's list, which binning keeps
// ascending), so the same frame is bit-identical every time.
// Defines: HAS_DIRECTIONAL, HAS_LOCAL, HAS_SPOT, PHONG (see src/shader.rs);
// TILED — loop over tile_lists (bin_fine.wgsl's [offsets | entries]) instead
// of every light; ACCUMULATE — a later batch of lights: start from hdr_prev
// (the previous batch's image, ambient and directional lights already in it);
// NO_SPECULAR, NO_LIGHT_AMBIENT — see shared/lighting.wgsl; SHORT_LISTS (tiled) — no
// list passes SHORT_LIST_LIGHTS (src/passes/lighting.rs): one light an iteration, the
// eight-fold loop left out (its code alone cost llvmpipe about half of this pass,
// executed or not: 119 → 62 ms with empty lists, 167 → 111 ms at 100,000 lights of the
// sphere scene, 1280×720, 2026-12-18). A tiled variant has the
// tile side as the pipeline constant TILE_SIZE. The approximation switches
// (settings.rs): INFINITE_VIEWER — V = +Z at every pixel; F16 — each light's
// term through shared/lighting_f16.wgsl; GOURAUD — gouraud.wgsl already lit the
// frame per vertex and left the colour bits in the normal target: only copy them.
// TEXTURED — the pixel's colour c (position.w, packed sRGB) scales K_a, K_d and
// the tinted part of K_s; EMISSIVE — the first batch adds the emission the
// G-buffer's emissive pass wrote, after its lights; COMPACT — the G-buffer is
// depth + octahedral normal (shared/gbuffer_compact.wgsl): P and N are decoded.
// Lights past the storage-binding limit are bound a window at a time (a
// dynamic offset): list entries stay scene-order indices, less batch.light_base.
// OVERFLOW (tiled only): the overflow fix-up, a second dispatch after the
// lighting pass of a tiled batch, launched (indirectly, by bin_fine.wgsl's
// overflow_dispatch) only where the batch's fine lists did not fit the list
// buffer (their total is past batch.fine_capacity; bin_fine.wgsl also pushes it
// there when a coarse list was cut) or one of them is longer than
// SHORT_LIST_LIGHTS (the SHORT_LISTS loop stops there); it shades every pixel again, each tile walking its coarse
// tile's light mask (sized on the CPU from the light count) with bin_fine's
// own test (shared/cull.wgsl, the same calls as its `passes`), reading the
// tile's bounds, the mask and the culling records from the list buffer
// (copied there after binning; the pass has no fifth storage binding). Same
// lights, same ascending order, so
// the same sums: an overflowing frame is bit-identical to one whose lists fit.
#if F16
enable f16;
#endif

#include "shared/types.wgsl"
#include "shared/lighting.wgsl"
#if F16
#include "shared/lighting_f16.wgsl"
#endif
#include "shared/cull.wgsl"
#include "shared/terms.wgsl"
#include "shared/light_loops.wgsl"
#include "shared/list_loop.wgsl"
#if COMPACT
#include "shared/gbuffer_compact.wgsl"
#endif

// llvmpipe (lavapipe, Mesa 22.3) ends a shader invocation's loops after 65,535
// iterations in total, silently dropping every light after that; so each
// iteration of the light loops shades eight lights, in the same order (same
// sums, bit for bit). The renderer keeps a pass's lights within
// MAX_LIGHTS_PER_PASS (src/passes/lighting.rs).

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> materials: array<Material>;
@group(0) @binding(2) var<storage, read> dir_lights: array<Light>;
@group(0) @binding(3) var<storage, read> local_lights: array<Light>;
@group(0) @binding(4) var gb_position: texture_2d<u32>;
@group(0) @binding(5) var gb_normal: texture_2d<u32>;
// The HDR image as f32 bits (rgba32uint: see src/passes/lighting.rs).
@group(0) @binding(6) var hdr_out: texture_storage_2d<rgba32uint, write>;
@group(0) @binding(7) var<storage, read> tile_lists: array<u32>;
@group(0) @binding(8) var hdr_prev: texture_2d<u32>;
// This batch's binning constants: light_base is the first light of the bound window of local_lights.
@group(0) @binding(10) var<uniform> batch: BinParams;
#include "shared/batch_slice.wgsl"
#if EMISSIVE
@group(0) @binding(9) var gb_emissive: texture_2d<u32>;
#endif

#if TEXTURED
@group(0) @binding(11) var<uniform> srgb_table: array<vec4<f32>, 64>;
#include "shared/colored.wgsl"
#endif

#if TILED
override TILE_SIZE: u32 = 16u;

#if OVERFLOW
fn list_vec3(o: u32) -> vec3<f32> {
    return bitcast<vec3<f32>>(vec3<u32>(tile_lists[o], tile_lists[o + 1u], tile_lists[o + 2u]));
}

fn list_f32(o: u32) -> f32 {
    return bitcast<f32>(tile_lists[o]);
}

// Fine tile t's bounds, as the tile-bounds pass wrote them (16 words, TileBounds' layout).
fn list_tile_bounds(t: u32) -> TileBounds {
    let o = batch.bounds_base + 16u * t;
    var b: TileBounds;
    b.lo = list_vec3(o);
    b.covered = tile_lists[o + 3u];
    b.hi = list_vec3(o + 4u);
    b.slab_lo = list_f32(o + 7u);
    b.axis = list_vec3(o + 8u);
    b.slab_hi = list_f32(o + 11u);
    b.depth_mask = tile_lists[o + 12u];
    return b;
}

// The culling record of the batch's k-th light (12 words, CullLight's layout).
fn list_cull_light(k: u32) -> CullLight {
    let o = batch.cull_base + 12u * k;
    var l: CullLight;
    l.center = list_vec3(o);
    l.radius = list_f32(o + 3u);
    l.axis = list_vec3(o + 4u);
    l.ambient_radius = list_f32(o + 7u);
    l.cos_outer = list_f32(o + 8u);
    l.sin_outer = list_f32(o + 9u);
    l.kind = tile_lists[o + 10u];
    return l;
}

// Where the overflow path is in its coarse tile's mask: the next mask word to
// load, the bits of the current word not yet taken, and the light index of its bit 0.
struct MaskWalk {
    word: u32,
    bits: u32,
    first: u32,
}

// Loads the next mask word of [start, end) once the current one is spent.
fn walk_load(w: MaskWalk, start: u32, end: u32) -> MaskWalk {
    var out = w;
    if (w.bits == 0u && w.word < end) {
        out.bits = tile_lists[w.word];
        out.first = batch.light_begin + 32u * (w.word - start);
        out.word = w.word + 1u;
    }
    return out;
}

// Light i's term if it passes bin_fine.wgsl's test for the tile (its `passes`), else zero:
// adding +0 leaves the sum's bits as they are, so the sums are the list path's.
fn overflow_term(i: u32, b: TileBounds, rect: vec4<f32>, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
    let light = list_cull_light(i - batch.light_begin);
    var term = vec3<f32>(0.0);
    if (light_meets_tile(light, b) && sphere_meets_frustum(light.center, light.radius, rect, batch)) {
        term = local_term(local_lights[i - batch.light_base], p, n, v, mat);
    }
    return term;
}

struct WalkStep {
    walk: MaskWalk,
    term: vec3<f32>,
}

// One step of the walk: at most one mask word loaded and one light taken.
fn walk_step(w0: MaskWalk, start: u32, end: u32, b: TileBounds, rect: vec4<f32>, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, mat: Material) -> WalkStep {
    var out: WalkStep;
    out.walk = walk_load(w0, start, end);
    out.term = vec3<f32>(0.0);
    if (out.walk.bits != 0u) {
        let i = out.walk.first + firstTrailingBit(out.walk.bits);
        out.walk.bits &= out.walk.bits - 1u;
        out.term = overflow_term(i, b, rect, p, n, v, mat);
    }
    return out;
}
#endif
#endif


@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= frame.size.x || gid.y >= frame.size.y) {
        return;
    }
    let px = vec2<i32>(gid.xy);
    let nm = textureLoad(gb_normal, px, 0);
#if COMPACT
    let material = nm.y;
#else
    let material = nm.w;
#endif
    if (material == BACKGROUND) {
        // Alpha 0: no geometry (the output pass's KEEP_BACKGROUND and the HDR handed back read it).
        textureStore(hdr_out, px, bitcast<vec4<u32>>(vec4<f32>(frame.background, 0.0)));
        return;
    }
#if GOURAUD
    textureStore(hdr_out, px, vec4<u32>(nm.xyz, bitcast<u32>(1.0)));
#else
    let pos = textureLoad(gb_position, px, 0);
#if COMPACT
    let scale = vec2<f32>(frame.proj[0][0], frame.proj[1][1]);
    // NDC's offset: the w column of an orthographic matrix, minus the z column of a perspective one.
    let offset = select(-frame.proj[2].xy, frame.proj[3].xy, frame.ortho != 0u);
    let p = compact_position(gid.xy, frame.size, scale, offset, frame.ortho != 0u, bitcast<f32>(pos.x));
    let n = oct_decode(nm.x);
    let packed = pos.y;
#else
    let p = bitcast<vec3<f32>>(pos.xyz);
    let n = bitcast<vec3<f32>>(nm.xyz);
    let packed = pos.w;
#endif
#if TEXTURED
    let mat = colored(materials[material], packed);
#else
    let mat = materials[material];
#endif
#if INFINITE_VIEWER
    let v = vec3<f32>(0.0, 0.0, 1.0);
#else
    let v = view_vector(p, frame.ortho != 0u);
#endif

#if ACCUMULATE
    var color = bitcast<vec3<f32>>(textureLoad(hdr_prev, px, 0).xyz);
#else
    var color = frame.ambient * mat.ka;
#if HAS_DIRECTIONAL
    color = all_directional(color, frame.n_dir, n, v, mat);
#endif
#endif
#if HAS_LOCAL
#if TILED
    let tile = gid.xy / TILE_SIZE;
    let n_tiles = frame.tiles_x * frame.tiles_y;
    // The pixel's cell: its tile, or (clusters, a uniform branch) the tile's slice holding its depth.
    var t = tile.y * frame.tiles_x + tile.x;
    if (batch.slices > 1u) {
        t += batch_slice_of(-p.z) * n_tiles;
    }
    let header = n_tiles * batch.slices + 1u;
#if OVERFLOW
    // Every tile of an overflowing batch walks its mask, not just the tiles whose own
    // list ran past the capacity: with the lists kept for tiles whose lists looked whole,
    // 33 pixels of the stress scene lost lights (2026-12-17; not explained: the offsets
    // past a saturated count are suspect).
    // At most (n_chunks + light_count) / 8 + 1 iterations: under llvmpipe's limit for
    // MAX_LIGHTS_PER_PASS lights.
    let ratio = batch.coarse_size / batch.tile_size;
    let c = tile / ratio;
    let start = batch.mask_base + (c.y * batch.coarse.x + c.x) * batch.n_chunks;
    let end = start + batch.n_chunks;
    let bounds = list_tile_bounds(t);
    let o = tile * batch.tile_size;
    let e = min(o + vec2<u32>(batch.tile_size), batch.size) - 1u;
    let rect = vec4<f32>(vec2<f32>(o), vec2<f32>(e) + 1.0);
    var w = MaskWalk(start, 0u, 0u);
    loop {
        if (w.bits == 0u && w.word >= end) {
            break;
        }
        // Eight steps, unrolled: llvmpipe's iteration limit counts inner loops too.
        var st = walk_step(w, start, end, bounds, rect, p, n, v, mat);
        color += st.term;
        st = walk_step(st.walk, start, end, bounds, rect, p, n, v, mat);
        color += st.term;
        st = walk_step(st.walk, start, end, bounds, rect, p, n, v, mat);
        color += st.term;
        st = walk_step(st.walk, start, end, bounds, rect, p, n, v, mat);
        color += st.term;
        st = walk_step(st.walk, start, end, bounds, rect, p, n, v, mat);
        color += st.term;
        st = walk_step(st.walk, start, end, bounds, rect, p, n, v, mat);
        color += st.term;
        st = walk_step(st.walk, start, end, bounds, rect, p, n, v, mat);
        color += st.term;
        st = walk_step(st.walk, start, end, bounds, rect, p, n, v, mat);
        color += st.term;
        w = st.walk;
    }
#else
    // An overflowing batch's lists may be cut or wrong here: the OVERFLOW dispatch after
    // this one shades that batch again.
    let end = min(header + tile_lists[t + 1u], arrayLength(&tile_lists));
    // Entries are scene-order indices, local_lights the batch's window from light_base.
    color = list_lights(color, header + tile_lists[t], end, batch.light_base, p, n, v, mat);
#endif
#else
    color = all_local(color, frame.n_local, p, n, v, mat);
#endif
#endif
#if EMISSIVE
#if !ACCUMULATE
    color += bitcast<vec3<f32>>(textureLoad(gb_emissive, px, 0).xyz);
#endif
#endif
    textureStore(hdr_out, px, bitcast<vec4<u32>>(vec4<f32>(color, 1.0)));
#endif
}
