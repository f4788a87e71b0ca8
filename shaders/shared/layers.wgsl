// The transparent layers' buffer: per-pixel lists of BLEND fragments (one storage buffer of u32 words; src/passes/layers.rs sizes it).
//
// Words 0..LAYER_HEADER:
//   [0] fragments appended this frame; those at or past the capacity were dropped (counted here);
//   [1] layers the composite left out at pixels holding more than MAX_LAYERS;
//   [2] the most layers one pixel held;
//   [3] unused.
// Then one head per pixel of the frame (y · width + x): 1 + the index of its newest node, 0 = none.
// Then the nodes, LAYER_WORDS words each (offsets NODE_*), as many as fit the bound buffer.
// The raster pass appends a node per fragment, lit by the scene ambient and the
// directional lights; the layer lighting pass adds each batch's point and spot lights
// to it from its cluster's list; the composite sorts a pixel's nodes by depth and
// blends them over the opaque image.

const LAYER_HEADER: u32 = 4u;
const LAYER_WORDS: u32 = 17u;
// Layers a pixel composites: its nearest MAX_LAYERS, the rest counted in word 1.
const MAX_LAYERS: u32 = 8u;
// Nodes a pixel's walk visits at most (a bound on the composite's loop); a list longer than
// that adds one to word 1 for its unseen rest (a lower bound: counting them would walk them).
const MAX_WALK: u32 = 1024u;

const NODE_NEXT: u32 = 0u;
const NODE_PIXEL: u32 = 1u;
// View-space position (3 words, f32 bits).
const NODE_POSITION: u32 = 2u;
const NODE_ALPHA: u32 = 5u;
// Radiance lit so far (3 words): ambient and directional lights, then each batch's local lights.
const NODE_RADIANCE: u32 = 6u;
// Emission (3 words), added after the lights as the opaque path adds it.
const NODE_EMISSION: u32 = 9u;
// Unit normal (3 words), facing the viewer.
const NODE_NORMAL: u32 = 12u;
const NODE_MATERIAL: u32 = 15u;
// The fragment's colour as the G-buffer packs it (sRGB8, alpha byte 0xFF).
const NODE_COLOR: u32 = 16u;

// The first word of node k in a frame of `size` pixels.
fn node_base(size: vec2<u32>, k: u32) -> u32 {
    return LAYER_HEADER + size.x * size.y + k * LAYER_WORDS;
}

// Nodes that fit a bound buffer of `words` words.
fn layer_capacity(words: u32, size: vec2<u32>) -> u32 {
    let used = LAYER_HEADER + size.x * size.y;
    return select(0u, (words - used) / LAYER_WORDS, words > used);
}
