// Light transform (compute): the world-space light records the renderer keeps
// on the GPU between frames → this frame's view-space shading records (`Light`)
// and culling records (`CullLight`), one thread per record. A camera move costs
// the CPU nothing per light: only the camera's matrix is uploaded.
//
// Two entry points:
// 1. `scatter`: the records the CPU changed this frame (`updates`, each naming
//    the slot it belongs to) into the persistent arrays — the upload is in
//    proportion to what changed, wherever in the arrays it lands.
// 2. `transform`: every slot, world → view. A slot of kind LIGHT_NONE (a
//    removed or switched-off light of a light set) becomes a record that adds
//    exactly +0 to any pixel (zero intensities, finite everything) and a
//    culling record of radius −1, which binning never lists.
//
// Precision (src/light_set/record.rs has the CPU twin and the argument):
// - F64 (adapters with SHADER_F64): the arithmetic of the f64 CPU path, in its
//   order — x·M.x + y·M.y + z·M.z + M.w for positions, R·(−d) normalized as
//   v·(1/√(v·v)) for directions, the radius inflation of binning/radius.rs —
//   then one rounding to f32. Where the device does not fuse a multiply and
//   an add, the records equal the CPU's bit for bit (tests/light_set.rs).
// - otherwise: positions as two f32 (hi + lo, hi = f32(p)) with the camera's
//   eye in the same form, subtracted in that form before the f32 rotation
//   ("relative to eye"), so a light 10⁷ units from the origin but near the
//   camera keeps f32 precision in view space; the distance part of the radius
//   inflation is doubled to cover this path's extra rounding.

#include "shared/types.wgsl"
#include "shared/world_light.wgsl"

struct TransformParams {
    // Rows of the view matrix's rotation, rounded to f32 (the f32 path).
    rot_x: vec4<f32>,
    rot_y: vec4<f32>,
    rot_z: vec4<f32>,
    // The eye in world space as hi + lo (the f32 path).
    eye_hi: vec3<f32>,
    // Slots to transform.
    count: u32,
    eye_lo: vec3<f32>,
    // Nonzero: write culling records too (tiled frames).
    write_cull: u32,
    // Records in `updates`.
    updates: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}


@group(0) @binding(0) var<uniform> params: TransformParams;
@group(0) @binding(1) var<storage, read_write> world: array<WorldLight>;
#if F64
// [the view matrix's 16 entries, column by column | per light: position xyz, −direction xyz, radius, ambient radius].
@group(0) @binding(2) var<storage, read_write> exact: array<f64>;
@group(0) @binding(6) var<storage, read> update_precise: array<f64>;
#else
// Per light: position hi xyz, radius part, position lo xyz, ambient radius part, unit −direction xyz, 5 unused.
@group(0) @binding(2) var<storage, read_write> exact: array<f32>;
@group(0) @binding(6) var<storage, read> update_precise: array<f32>;
#endif
@group(0) @binding(3) var<storage, read_write> lights: array<Light>;
@group(0) @binding(4) var<storage, read_write> cull: array<CullLight>;
@group(0) @binding(5) var<storage, read> updates: array<WorldLight>;

fn thread_index(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wid.x + wid.y * nwg.x) * 64u + lid;
}

@compute @workgroup_size(64, 1, 1)
fn scatter(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= params.updates) {
        return;
    }
    let u = updates[i];
    world[u.slot] = u;
#if F64
    let words = PRECISE_F64;
    // The camera's 16 values come first.
    let dst = 16u + u.slot * words;
#else
    let words = PRECISE_F32;
    let dst = u.slot * words;
#endif
    for (var k = 0u; k < words; k++) {
        exact[dst + k] = update_precise[i * words + k];
    }
}

// The record of an empty slot: adds +0 to every pixel, never binned.
fn empty_records(i: u32) {
    var l: Light;
    l.position = vec3<f32>(0.0);
    l.kind = LIGHT_POINT;
    l.to_light = vec3<f32>(0.0);
    l.inv_range = 0.0;
    l.ambient = vec3<f32>(0.0);
    l.c0 = 1.0;
    l.diffuse = vec3<f32>(0.0);
    l.c1 = 0.0;
    l.specular = vec3<f32>(0.0);
    l.c2 = 0.0;
    l.cos_inner = 0.0;
    l.cos_outer = 0.0;
    l.source = 0xffffffffu;
    l._pad0 = 0u;
    lights[i] = l;
    if (params.write_cull != 0u) {
        var c: CullLight;
        c.center = vec3<f32>(0.0);
        c.radius = -1.0;
        c.axis = vec3<f32>(0.0);
        c.ambient_radius = -1.0;
        c.cos_outer = 0.0;
        c.sin_outer = 0.0;
        c.kind = LIGHT_POINT;
        c._pad0 = 0u;
        cull[i] = c;
    }
}

// Rounds a positive f32 up by one ulp (the next float above).
fn next_up(f: f32) -> f32 {
    return bitcast<f32>(bitcast<u32>(f) + 1u);
}

#if F64
// binning/radius.rs's gpu_radius, in f64: r(1 + ε) + (|c| + r)ε + 2⁻¹⁰²², rounded up to f32.
fn inflate(r: f64, len: f64) -> f32 {
    if (r < 0.0lf) {
        return -1.0;
    }
    let eps = 0.00000095367431640625lf; // 2⁻²⁰
    let inflated = r * (1.0lf + eps) + (len + r) * eps + 2.2250738585072014e-308lf;
    if (inflated >= 1e30lf) {
        return 3.0e38;
    }
    var f = f32(inflated);
    if (f64(f) < inflated) {
        f = next_up(f);
    }
    return f;
}
#else
// The f32 path's radius: the CPU's r(1 + 2ε) rounded up, plus 2ε·|c| (twice the f64 path's distance
// term: |c| here carries the hi/lo subtraction's and the f32 rotation's rounding, a few ulp of |c|, which
// the doubled term covers with room), the sum rounded up.
fn inflate(r_part: f32, len: f32) -> f32 {
    if (r_part < 0.0) {
        return -1.0;
    }
    let grown = r_part + len * 0.0000019073486328125; // 2⁻¹⁹
    if (grown >= 1e30) {
        return 3.0e38;
    }
    return next_up(grown);
}
#endif

@compute @workgroup_size(64, 1, 1)
fn transform(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= params.count) {
        return;
    }
    let w = world[i];
    if (w.kind == LIGHT_NONE) {
        empty_records(i);
        return;
    }
    let spot = w.kind == LIGHT_SPOT;
#if F64
    let b = 16u + i * PRECISE_F64;
    // DMat4::transform_point3: ((M.x·px + M.y·py) + M.z·pz) + M.w, each product rounded.
    let px = exact[b];
    let py = exact[b + 1u];
    let pz = exact[b + 2u];
    let mx = vec3<f64>(exact[0], exact[1], exact[2]);
    let my = vec3<f64>(exact[4], exact[5], exact[6]);
    let mz = vec3<f64>(exact[8], exact[9], exact[10]);
    let mw = vec3<f64>(exact[12], exact[13], exact[14]);
    let pv = mw + (mz * pz + (my * py + mx * px));
    let len = sqrt(pv.x * pv.x + pv.y * pv.y + pv.z * pv.z);
    // DMat3 · (−d), then DVec3::normalize: v · (1/|v|).
    let d = vec3<f64>(exact[b + 3u], exact[b + 4u], exact[b + 5u]);
    var to_light = vec3<f64>(0.0lf);
    if (spot) {
        let v = mx * d.x + my * d.y + mz * d.z;
        to_light = v * (1.0lf / sqrt(v.x * v.x + v.y * v.y + v.z * v.z));
    }
    let position = vec3<f32>(pv);
    let to_light32 = vec3<f32>(to_light);
    let axis = vec3<f32>(-to_light);
    let radius = inflate(exact[b + 6u], len);
    let ambient_radius = inflate(exact[b + 7u], len);
#else
    let b = i * PRECISE_F32;
    let hi = vec3<f32>(exact[b], exact[b + 1u], exact[b + 2u]);
    let lo = vec3<f32>(exact[b + 4u], exact[b + 5u], exact[b + 6u]);
    // Relative to eye: hi − eye_hi is exact where they are close (Sterbenz), the lo parts carry the rest.
    let rel = (hi - params.eye_hi) + (lo - params.eye_lo);
    let position = vec3<f32>(dot(params.rot_x.xyz, rel), dot(params.rot_y.xyz, rel), dot(params.rot_z.xyz, rel));
    let len = length(position);
    var to_light32 = vec3<f32>(0.0);
    if (spot) {
        let d = vec3<f32>(exact[b + 8u], exact[b + 9u], exact[b + 10u]);
        to_light32 = normalize(vec3<f32>(dot(params.rot_x.xyz, d), dot(params.rot_y.xyz, d), dot(params.rot_z.xyz, d)));
    }
    let axis = -to_light32;
    let radius = inflate(exact[b + 3u], len);
    let ambient_radius = inflate(exact[b + 7u], len);
#endif
    var l: Light;
    l.position = position;
    l.kind = w.kind;
    l.to_light = to_light32;
    l.inv_range = w.inv_range;
    l.ambient = w.ambient;
    l.c0 = w.c0;
    l.diffuse = w.diffuse;
    l.c1 = w.c1;
    l.specular = w.specular;
    l.c2 = w.c2;
    l.cos_inner = w.cos_inner;
    l.cos_outer = w.cos_outer;
    l.source = w.source;
    l._pad0 = 0u;
    lights[i] = l;
    if (params.write_cull != 0u) {
        var c: CullLight;
        c.center = position;
        c.radius = radius;
        // A point light's axis is −0 (the negated zero to_light) and its cone the CPU's rounded (0, 0).
        c.axis = axis;
        c.ambient_radius = select(0.0, ambient_radius, spot);
        c.cos_outer = w.cull_cos_outer;
        c.sin_outer = w.cull_sin_outer;
        c.kind = w.kind;
        c._pad0 = 0u;
        cull[i] = c;
    }
}
