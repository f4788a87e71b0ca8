// A bare pass (compute, a reference for timings): each pixel loads the G-buffer's two targets and stores the HDR image, nothing else.
//
// The lighting pass's fixed cost is measured against it (the bench's bare_pass_ms):
// the same dispatch, the same loads and the same store, none of the lighting. The
// stored value mixes both loads so that neither is optimized away; it is written
// into the HDR image the last frame did not end in.

@group(0) @binding(0) var gb_position: texture_2d<u32>;
@group(0) @binding(1) var gb_normal: texture_2d<u32>;
@group(0) @binding(2) var hdr_out: texture_storage_2d<rgba32uint, write>;
@group(0) @binding(3) var<uniform> size: vec4<u32>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= size.x || gid.y >= size.y) {
        return;
    }
    let px = vec2<i32>(gid.xy);
    let p = textureLoad(gb_position, px, 0);
    let n = textureLoad(gb_normal, px, 0);
    textureStore(hdr_out, px, p ^ n);
}
