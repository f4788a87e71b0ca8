// Handoff (raster): what a host asked to get back of the frame, written into
// its own views at the frame's rectangle (a full-screen triangle, the viewport
// set to the rectangle).
//
// fs_hdr: the linear HDR image (before exposure and tonemapping) into a float
// colour view; alpha is coverage (1 where geometry, 0 where the background
// shows). HDR_F16: the view is Rgba16Float, so values are clamped to f16's
// largest finite 65504 (an f32 beyond it would round to infinity).
// fs_depth: depth in the camera's convention (reversed Z for a look-at camera,
// the host's own for its matrices), from the G-buffer's view-space z through
// the projection's depth and w rows; the far plane's depth where no geometry
// covers (the material slot, as the lighting pass reads it: a Gouraud frame's
// position w is its instance, not coverage). COMPACT: the G-buffer is depth +
// octahedral normal.

#include "shared/types.wgsl"
#include "shared/fullscreen.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
// The HDR image as f32 bits (rgba32uint: see src/passes/lighting.rs).
@group(0) @binding(1) var hdr: texture_2d<u32>;
@group(0) @binding(2) var gb_position: texture_2d<u32>;
// Its material slot says whether geometry covers a pixel, in every layout and shading mode.
@group(0) @binding(3) var gb_normal: texture_2d<u32>;

// The frame's pixel under a fragment of the host's view.
fn frame_pixel(pos: vec4<f32>) -> vec2<i32> {
    return vec2<i32>(pos.xy) - vec2<i32>(frame.origin);
}

@fragment
fn fs_hdr(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let c = bitcast<vec4<f32>>(textureLoad(hdr, frame_pixel(pos), 0));
#if HDR_F16
    return clamp(c, vec4<f32>(-65504.0), vec4<f32>(65504.0));
#else
    return c;
#endif
}

@fragment
fn fs_depth(@builtin(position) pos: vec4<f32>) -> @builtin(frag_depth) f32 {
    let px = frame_pixel(pos);
    let g = textureLoad(gb_position, px, 0);
    let nm = textureLoad(gb_normal, px, 0);
#if COMPACT
    let material = nm.y;
    let z = bitcast<f32>(g.x);
#else
    let material = nm.w;
    let z = bitcast<f32>(g.z);
#endif
    if (material == BACKGROUND) {
        return frame.far_depth;
    }
    // depth = (a·z + b) / (c·z + d): the projection's depth row over its w row (x and y play no part).
    let r = frame.depth_rows;
    return clamp((r.x * z + r.y) / (r.z * z + r.w), 0.0, 1.0);
}
