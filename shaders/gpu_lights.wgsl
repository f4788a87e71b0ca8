// GPU-written lights (compute): the records a host's compute shader wrote
// (shaders/shared/gpu_light_record.wgsl) → validated world-space records in
// the arrays the light transform reads, at places base + i, after the CPU
// light set's places. One thread per record of the capacity; the count is
// read here, on the GPU, and records at and past it become empty places, so
// nothing on the CPU ever needs it.
//
// A record that breaks a rule becomes an empty place (adds +0, never binned)
// and is counted under the first rule it breaks, in this order
// (src/light_set/gpu.rs has the CPU twin, `classify`):
//   non-finite (NaN or ±Inf in any field), kind (not 0, 1 or 2), negative
//   (an intensity channel or c0/c1/c2 below 0, −0 being 0), range (< 0, or
//   below f32's smallest normal), direction (a spot's largest component
//   outside [2⁻⁶⁰, 2⁶⁰]), cone (a spot's: not 0 ≤ cos_outer ≤ cos_inner ≤ 1),
//   far (more than 1e18 from the camera, computed in f32: the shaders square
//   view-space distances). All but `far` are decided on the bits.
// Intensities are capped per channel at `params.cap` (the CPU's share of the
// pixel-sum budget, f32::MAX/4, left over by the CPU lights, divided among
// the capacity) and counted, so no sum of a frame's lights overflows f32.
//
// The derived fields are those `light_set::record::record` makes on the CPU:
// - F64: the influence radii and the culling cone in the CPU's f64
//   arithmetic and order (no fused multiply-adds on lavapipe: bit for bit);
// - otherwise in f32, rounded outwards: every step's result grown by 2⁻²⁰
//   (16 ulp, against WGSL's 2.5 ulp division and ~4.5 ulp sqrt), the cone
//   widened by twice the CPU's margin and its sine grown by 2⁻²⁰, so the GPU radius and cone are never
//   smaller than the CPU's and binning still never drops a pixel of the f64
//   exact set.

#include "shared/types.wgsl"
#include "shared/world_light.wgsl"
#include "shared/gpu_light_record.wgsl"

struct GpuLightParams {
    // The eye in world space as f32 hi + lo (the distance rule).
    eye_hi: vec3<f32>,
    capacity: u32,
    eye_lo: vec3<f32>,
    // The first place of the GPU-written lights (the CPU set's place count).
    base: u32,
    // The cutoff rounded down to f32 (the f32 path).
    cutoff: f32,
    // The largest intensity channel let through.
    cap: f32,
    // The `source` of record 0 (the CPU set's light count).
    source_base: u32,
    _pad1: u32,
#if F64
    cutoff64: f64,
    _pad0: f64,
#else
    cutoff64: vec2<u32>,
    _pad0: vec2<u32>,
#endif
}

// The report's words (src/light_set/gpu.rs, GpuLightReport).
const R_COUNT: u32 = 0u;
const R_LIT: u32 = 1u;
const R_OFF: u32 = 2u;
const R_NONFINITE: u32 = 3u;
const R_KIND: u32 = 4u;
const R_NEGATIVE: u32 = 5u;
const R_RANGE: u32 = 6u;
const R_DIRECTION: u32 = 7u;
const R_CONE: u32 = 8u;
const R_FAR: u32 = 9u;
const R_CAPPED: u32 = 10u;
// The cap's bits.
const R_CAP: u32 = 11u;

const F32_MIN_NORMAL: f32 = 1.17549435e-38;
const F32_MAX: f32 = 3.40282347e38;
const MAX_LIGHT_DISTANCE: f32 = 1e18;

@group(0) @binding(0) var<uniform> params: GpuLightParams;
@group(0) @binding(1) var<storage, read> host: TilelightLights;
@group(0) @binding(2) var<storage, read_write> world: array<WorldLight>;
#if F64
@group(0) @binding(3) var<storage, read_write> exact: array<f64>;
#else
@group(0) @binding(3) var<storage, read_write> exact: array<f32>;
#endif
@group(0) @binding(4) var<storage, read_write> report: array<atomic<u32>, 16>;

// NaN or ±Inf, by its bits (a compiler may assume x == x).
fn bad(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) == 0x7f800000u;
}

fn bad3(v: vec3<f32>) -> bool {
    return bad(v.x) || bad(v.y) || bad(v.z);
}

// Below 0 by the sign bit (−0 is 0), so a device that flushes subnormals still sees −1e-40 as negative.
fn negative(x: f32) -> bool {
    let b = bitcast<u32>(x);
    return (b >> 31u) != 0u && (b & 0x7fffffffu) != 0u;
}

fn negative3(v: vec3<f32>) -> bool {
    return negative(v.x) || negative(v.y) || negative(v.z);
}

fn magnitude(x: f32) -> u32 {
    return bitcast<u32>(x) & 0x7fffffffu;
}

// The first rule record `r` breaks (0: none). Every rule but `far` reads bits only (the
// order of finite non-negative f32 values is their bits' order), so every device agrees.
fn classify(r: TilelightLight) -> u32 {
    if (bad3(r.position) || bad3(r.direction) || bad(r.range) || bad3(r.ambient) || bad3(r.diffuse)
        || bad3(r.specular) || bad(r.c0) || bad(r.c1) || bad(r.c2) || bad(r.cos_inner) || bad(r.cos_outer)) {
        return R_NONFINITE;
    }
    if (r.kind != LIGHT_POINT && r.kind != LIGHT_SPOT) {
        return R_KIND;
    }
    if (negative3(r.ambient) || negative3(r.diffuse) || negative3(r.specular) || negative(r.c0) || negative(r.c1)
        || negative(r.c2)) {
        return R_NEGATIVE;
    }
    let range = magnitude(r.range);
    if (negative(r.range) || (range != 0u && range < 0x00800000u)) {
        return R_RANGE;
    }
    if (r.kind == LIGHT_SPOT) {
        // The largest component within [2⁻⁶⁰, 2⁶⁰]: |d|² is then a normal f32, never 0 or Inf.
        let m = max(magnitude(r.direction.x), max(magnitude(r.direction.y), magnitude(r.direction.z)));
        if (m < 0x21800000u || m > 0x5d800000u) {
            return R_DIRECTION;
        }
        // 0 ≤ cos_outer ≤ cos_inner ≤ 1 (1.0 is 0x3f800000).
        if (negative(r.cos_outer) || magnitude(r.cos_inner) < magnitude(r.cos_outer) || negative(r.cos_inner)
            || magnitude(r.cos_inner) > 0x3f800000u) {
            return R_CONE;
        }
    }
    // Within a few ulp of 10¹⁸ the verdict may differ between devices (the square root's accuracy).
    let rel = (r.position - params.eye_hi) - params.eye_lo;
    let a = abs(rel);
    if (max(a.x, max(a.y, a.z)) > MAX_LIGHT_DISTANCE || length(rel) > MAX_LIGHT_DISTANCE) {
        return R_FAR;
    }
    return 0u;
}

// The next f32 above / below (as Rust's f32::next_up / next_down on finite values).
fn next_up(f: f32) -> f32 {
    let b = bitcast<u32>(f);
    if ((b & 0x7fffffffu) == 0u) {
        return bitcast<f32>(1u);
    }
    return bitcast<f32>(select(b - 1u, b + 1u, (b >> 31u) == 0u));
}

fn next_down(f: f32) -> f32 {
    return -next_up(-f);
}

fn max3(v: vec3<f32>) -> f32 {
    return max(v.x, max(v.y, v.z));
}

#if F64
fn max64(a: f64, b: f64) -> f64 {
    return select(b, a, a > b);
}

fn clamp64(x: f64, lo: f64, hi: f64) -> f64 {
    return select(select(x, hi, x > hi), lo, x < lo);
}

// binning/radius.rs's `reach`, in its order; 1e300 stands for infinity (the transform maps ≥ 1e30 to 3e38).
fn reach(intensity: f64, c0: f64, c1: f64, c2: f64) -> f64 {
    let cutoff = params.cutoff64;
    if (cutoff <= 0.0lf) {
        return select(-1.0lf, 1e300lf, intensity > 0.0lf);
    }
    if (intensity <= cutoff) {
        return -1.0lf;
    }
    let k = intensity / cutoff;
    if (c0 >= k) {
        return -1.0lf;
    }
    let q = k - c0;
    if (!(q <= 1.7976931348623157e308lf)) {
        // I/ε overflowed (a tiny cutoff): the light reaches everywhere.
        return 1e300lf;
    }
    if (c2 > 0.0lf) {
        return 2.0lf * q / (c1 + sqrt(c1 * c1 + 4.0lf * c2 * q));
    } else if (c1 > 0.0lf) {
        return q / c1;
    }
    return 1e300lf;
}

// binning/radius.rs's `cull_cone` of a spot light, in its order.
fn cull_cone(cos_outer: f32) -> vec2<f32> {
    let c = clamp64(f64(cos_outer), -1.0lf, 1.0lf);
    let s = sqrt((1.0lf - c) * (1.0lf + c));
    let m = clamp64(0.000000476837158203125lf / max64(s, 1e-12lf), 1e-5lf, 1e-3lf);
    let m2 = m * m;
    let cos_m = 1.0lf - m2 * (0.5lf - m2 / 24.0lf);
    let sin_m = m * (1.0lf - m2 * (1.0lf / 6.0lf - m2 / 120.0lf));
    let wc = c * cos_m - s * sin_m;
    if (wc <= 0.0lf) {
        return vec2<f32>(0.0, 1.0);
    }
    let ws = s * cos_m + c * sin_m;
    return vec2<f32>(max(next_down(f32(wc)), -1.0), min(next_up(f32(ws)), 1.0));
}
#else
// x grown by 2⁻²⁰ (16 ulp): above every rounding of the steps it follows.
fn up(x: f32) -> f32 {
    return x * 1.00000095367431640625;
}

fn down(x: f32) -> f32 {
    return x * 0.99999904632568359375;
}

// An upper bound of binning/radius.rs's `reach` (≥ 1e30: infinite).
fn reach(intensity: f32, c0: f32, c1: f32, c2: f32) -> f32 {
    let cutoff = params.cutoff;
    if (cutoff <= 0.0) {
        return select(-1.0, 3.0e38, intensity > 0.0);
    }
    if (intensity <= cutoff) {
        return -1.0;
    }
    let k = up(intensity / cutoff);
    if (c0 >= k) {
        return -1.0;
    }
    let q = up(k - c0);
    if (!(q <= F32_MAX)) {
        return 3.0e38;
    }
    if (c2 > 0.0) {
        let t = c1 * c1 + 4.0 * c2 * q;
        if (t <= F32_MAX) {
            return up(up(2.0 * q) / down(c1 + sqrt(t)));
        }
        // c1² + 4·c2·q overflowed: the root is below both q/c1 and √(q/c2).
        return up(min(q / c1, sqrt(q / c2)));
    } else if (c1 > 0.0) {
        return up(q / c1);
    }
    return 3.0e38;
}

// The f32 path's radius part (binning/radius.rs's gpu_radius_part, from above).
fn radius_part(r: f32) -> f32 {
    if (r < 0.0) {
        return -1.0;
    }
    if (!(r < 1e30)) {
        return 3.0e38;
    }
    return next_up(max(r * 1.0000019073486328125, F32_MIN_NORMAL));
}

// A spot light's culling cone, widened by twice the CPU's margin (which covers this f32 arithmetic's
// error of a few 2⁻²⁴ in cos) and rounded outwards.
fn cull_cone(cos_outer: f32) -> vec2<f32> {
    let c = clamp(cos_outer, -1.0, 1.0);
    let s = sqrt((1.0 - c) * (1.0 + c));
    let m = clamp(0.00000095367431640625 / max(s, 1e-12), 2e-5, 2e-3);
    let m2 = m * m;
    let cos_m = 1.0 - m2 * (0.5 - m2 / 24.0);
    let sin_m = m * (1.0 - m2 * (1.0 / 6.0 - m2 / 120.0));
    let wc = c * cos_m - s * sin_m;
    if (wc <= 0.0) {
        return vec2<f32>(0.0, 1.0);
    }
    let ws = s * cos_m + c * sin_m;
    // The sine grown by 2⁻²⁰ outright: near cos_outer ≈ 0 the doubled margin adds under an ulp to it.
    return vec2<f32>(next_down(next_down(wc)), min(ws + 0.00000095367431640625, 1.0));
}
#endif

fn empty_place(place: u32) {
    var w: WorldLight;
    w.ambient = vec3<f32>(0.0);
    w.c0 = 0.0;
    w.diffuse = vec3<f32>(0.0);
    w.c1 = 0.0;
    w.specular = vec3<f32>(0.0);
    w.c2 = 0.0;
    w.cos_inner = 0.0;
    w.cos_outer = 0.0;
    w.inv_range = 0.0;
    w.kind = LIGHT_NONE;
    w.cull_cos_outer = 0.0;
    w.cull_sin_outer = 0.0;
    w.source = 0xffffffffu;
    w.slot = place;
    world[place] = w;
}

@compute @workgroup_size(64, 1, 1)
fn validate(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = (wid.x + wid.y * nwg.x) * 64u + lid;
    if (i >= params.capacity) {
        return;
    }
    let count = host.count;
    if (i == 0u) {
        atomicStore(&report[R_COUNT], count);
        atomicStore(&report[R_CAP], bitcast<u32>(params.cap));
    }
    let place = params.base + i;
    if (i >= min(count, params.capacity)) {
        empty_place(place);
        return;
    }
    let r = host.lights[i];
    if (r.kind == 0u) {
        empty_place(place);
        atomicAdd(&report[R_OFF], 1u);
        return;
    }
    let rule = classify(r);
    if (rule != 0u) {
        empty_place(place);
        atomicAdd(&report[rule], 1u);
        return;
    }
    let cap = vec3<f32>(params.cap);
    let ambient = min(r.ambient, cap);
    let diffuse = min(r.diffuse, cap);
    let specular = min(r.specular, cap);
    if (any(r.ambient > cap) || any(r.diffuse > cap) || any(r.specular > cap)) {
        atomicAdd(&report[R_CAPPED], 1u);
    }
    atomicAdd(&report[R_LIT], 1u);
    let spot = r.kind == LIGHT_SPOT;
    var w: WorldLight;
    w.ambient = ambient;
    w.c0 = r.c0;
    w.diffuse = diffuse;
    w.c1 = r.c1;
    w.specular = specular;
    w.c2 = r.c2;
    w.cos_inner = select(0.0, r.cos_inner, spot);
    w.cos_outer = select(0.0, r.cos_outer, spot);
    w.kind = r.kind;
    w.source = params.source_base + i;
    w.slot = place;
    var cone = vec2<f32>(next_down(0.0), next_up(0.0));
    if (spot) {
        cone = cull_cone(r.cos_outer);
    }
    w.cull_cos_outer = cone.x;
    w.cull_sin_outer = cone.y;
    let peak = max(max3(ambient), max(max3(diffuse), max3(specular)));
#if F64
    // The camera's 16 values come first.
    let b = 16u + place * PRECISE_F64;
    w.inv_range = select(f32(1.0lf / f64(r.range)), 0.0, r.range == 0.0);
    var radius = reach(f64(peak), f64(r.c0), f64(r.c1), f64(r.c2));
    var ambient_radius = reach(f64(max3(ambient)), f64(r.c0), f64(r.c1), f64(r.c2));
    if (r.range != 0.0) {
        radius = select(radius, f64(r.range), f64(r.range) < radius);
        ambient_radius = select(ambient_radius, f64(r.range), f64(r.range) < ambient_radius);
    }
    exact[b] = f64(r.position.x);
    exact[b + 1u] = f64(r.position.y);
    exact[b + 2u] = f64(r.position.z);
    if (spot) {
        exact[b + 3u] = -f64(r.direction.x);
        exact[b + 4u] = -f64(r.direction.y);
        exact[b + 5u] = -f64(r.direction.z);
        exact[b + 7u] = ambient_radius;
    } else {
        exact[b + 3u] = 0.0lf;
        exact[b + 4u] = 0.0lf;
        exact[b + 5u] = 0.0lf;
        exact[b + 7u] = 0.0lf;
    }
    exact[b + 6u] = radius;
#else
    let b = place * PRECISE_F32;
    w.inv_range = select(1.0 / r.range, 0.0, r.range == 0.0);
    var radius = reach(peak, r.c0, r.c1, r.c2);
    var ambient_radius = reach(max3(ambient), r.c0, r.c1, r.c2);
    if (r.range != 0.0) {
        radius = min(radius, r.range);
        ambient_radius = min(ambient_radius, r.range);
    }
    var d = vec3<f32>(0.0);
    if (spot) {
        d = normalize(-r.direction);
    }
    exact[b] = r.position.x;
    exact[b + 1u] = r.position.y;
    exact[b + 2u] = r.position.z;
    exact[b + 3u] = radius_part(radius);
    exact[b + 4u] = 0.0;
    exact[b + 5u] = 0.0;
    exact[b + 6u] = 0.0;
    exact[b + 7u] = select(0.0, radius_part(ambient_radius), spot);
    exact[b + 8u] = d.x;
    exact[b + 9u] = d.y;
    exact[b + 10u] = d.z;
    for (var k = 11u; k < 16u; k++) {
        exact[b + k] = 0.0;
    }
#endif
    world[place] = w;
}
