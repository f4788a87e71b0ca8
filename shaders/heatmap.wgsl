// Heatmap overlay (raster, after the output pass, into the host's view): each covered pixel
// tinted by the length of the list it was shaded with (its tile's, or under clusters its
// cluster's at its depth), on src/heatmap.rs's ramp from 0 to the frame's longest list
// (heatmap_longest.wgsl), blended over the image with alpha HEAT_ALPHA. Uncovered pixels are
// left as they are. It reads the lists where the binning left them: a frame of several
// batches of lights shows its last batch's.
// COMPACT: the G-buffer is depth + octahedral normal (coverage in .y, z in .x).
// SRGB: the view is sRGB, so the ramp's sRGB values are decoded for the hardware to encode.

#include "shared/types.wgsl"
#include "shared/cull.wgsl"
#include "shared/fullscreen.wgsl"

struct HeatParams {
    // The frame's top-left in the view.
    origin: vec2<u32>,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: BinParams;
@group(0) @binding(1) var<storage, read> lists: array<u32>;
@group(0) @binding(2) var<storage, read> longest: array<u32, 1>;
@group(0) @binding(3) var gb_position: texture_2d<u32>;
@group(0) @binding(4) var<uniform> heat: HeatParams;

const HEAT_ALPHA: f32 = 0.6;

// src/heatmap.rs RAMP: dark blue → teal → yellow → red (close to "turbo"), sRGB.
const RAMP = array<vec3<f32>, 6>(
    vec3<f32>(0.19, 0.07, 0.23),
    vec3<f32>(0.16, 0.45, 0.89),
    vec3<f32>(0.10, 0.81, 0.66),
    vec3<f32>(0.64, 0.99, 0.24),
    vec3<f32>(0.98, 0.73, 0.22),
    vec3<f32>(0.80, 0.11, 0.04),
);

fn ramp(t: f32) -> vec3<f32> {
    let x = clamp(t, 0.0, 1.0) * 5.0;
    let i = min(u32(x), 4u);
    let f = x - f32(i);
    // A local copy: indexed at run time.
    var r = RAMP;
    return r[i] * (1.0 - f) + r[i + 1u] * f;
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let px = vec2<u32>(pos.xy) - heat.origin;
    let g = textureLoad(gb_position, vec2<i32>(px), 0);
#if COMPACT
    let covered = g.y != 0u;
    let z = bitcast<f32>(g.x);
#else
    let covered = g.w != 0u;
    let z = bitcast<f32>(g.z);
#endif
    if (!covered) {
        discard;
    }
    var c = (px.y / params.tile_size) * params.tiles.x + px.x / params.tile_size;
    if (params.slices > 1u) {
        c += slice_of(params, -z) * params.tiles.x * params.tiles.y;
    }
    let n = lists[c + 1u] - lists[c];
    var rgb = ramp(f32(n) / f32(max(longest[0], 1u)));
#if SRGB
    rgb = srgb_to_linear(rgb);
#endif
    return vec4<f32>(rgb, HEAT_ALPHA);
}
