// The compact G-buffer's encoding (COMPACT): view-space depth and an octahedral normal instead of f32 position and normal.
//
// Target 0 (rg32uint): x = view-space z as f32 bits, y = the pixel's colour
//                      (as the full layout's position.w: packed sRGB with the
//                      alpha byte 0xFF, so y ≠ 0 exactly where covered).
// Target 1 (rg32uint): x = the unit normal, octahedral (Cigolle et al. 2014)
//                      in two 16-bit snorms, y = material index (BACKGROUND where nothing was drawn).
// 16 bytes a pixel instead of 32. The position comes back as the point at
// depth z on the ray through the pixel's centre (where the rasterizer
// evaluated it): the tile bounds and the lighting pass both call
// compact_position with the same inputs, so the lists bound the very points
// that are lit. src/renderer.rs (GBufferImage) decodes the same bits in f64 for the reference.

fn oct_wrap(v: vec2<f32>) -> vec2<f32> {
    return (1.0 - abs(v.yx)) * select(vec2<f32>(-1.0), vec2<f32>(1.0), v >= vec2<f32>(0.0));
}

fn oct_encode(n: vec3<f32>) -> u32 {
    var p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    if (n.z < 0.0) {
        p = oct_wrap(p);
    }
    return pack2x16snorm(p);
}

fn oct_decode(bits: u32) -> vec3<f32> {
    let e = unpack2x16snorm(bits);
    var n = vec3<f32>(e, 1.0 - abs(e.x) - abs(e.y));
    let t = max(-n.z, 0.0);
    n.x += select(t, -t, n.x >= 0.0);
    n.y += select(t, -t, n.y >= 0.0);
    return normalize(n);
}

// The view-space point at depth z seen through pixel px's centre; scale and
// offset are the projection's (NDC = scale·u + offset, u = x/−z or x).
fn compact_position(px: vec2<u32>, size: vec2<u32>, scale: vec2<f32>, offset: vec2<f32>, ortho: bool, z: f32) -> vec3<f32> {
    let ndc = (vec2<f32>(px) + 0.5) / vec2<f32>(size) * vec2<f32>(2.0, -2.0) + vec2<f32>(-1.0, 1.0);
    let u = (ndc - offset) / scale;
    let xy = select(u * -z, u, ortho);
    return vec3<f32>(xy, z);
}
