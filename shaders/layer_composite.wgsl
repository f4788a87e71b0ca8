// Transparent layers' composite (compute): each pixel's layers sorted by depth and blended over the opaque HDR image, farthest first, in f32.
//
// C ← α·L + (1 − α)·C per layer from the farthest to the nearest (glTF's BLEND:
// straight alpha), L = the node's radiance + its emission; the image's alpha
// (coverage) ← α + (1 − α)·A. The order is the depth's at each pixel whatever
// order the fragments were drawn or appended in: the nearest MAX_LAYERS nodes by
// (distance, material, node index) are kept by insertion, the others counted
// (word 1), never blended. Writes every pixel: the image alternates with hdr_prev.

#include "shared/types.wgsl"
#include "shared/layers.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read_write> layers: array<atomic<u32>>;
@group(0) @binding(2) var hdr_prev: texture_2d<u32>;
@group(0) @binding(3) var hdr_out: texture_storage_2d<rgba32uint, write>;

fn load_f32(o: u32) -> f32 {
    return bitcast<f32>(atomicLoad(&layers[o]));
}

fn load_vec3(o: u32) -> vec3<f32> {
    return vec3<f32>(load_f32(o), load_f32(o + 1u), load_f32(o + 2u));
}

// Whether layer (d, m, k) comes before (nearer than) (d2, m2, k2).
fn nearer(d: f32, m: u32, k: u32, d2: f32, m2: u32, k2: u32) -> bool {
    return d < d2 || (d == d2 && (m < m2 || (m == m2 && k < k2)));
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= frame.size.x || gid.y >= frame.size.y) {
        return;
    }
    let px = vec2<i32>(gid.xy);
    var c = bitcast<vec4<f32>>(textureLoad(hdr_prev, px, 0));
    let pixel = gid.y * frame.size.x + gid.x;
    // The nearest layers so far, nearest first: distance (−z), material, node.
    var dist: array<f32, MAX_LAYERS>;
    var mats: array<u32, MAX_LAYERS>;
    var nodes: array<u32, MAX_LAYERS>;
    var kept = 0u;
    var seen = 0u;
    var next = atomicLoad(&layers[LAYER_HEADER + pixel]);
    for (; next != 0u && seen < MAX_WALK; seen++) {
        let k = next - 1u;
        let o = node_base(frame.size, k);
        next = atomicLoad(&layers[o + NODE_NEXT]);
        let d = -load_f32(o + NODE_POSITION + 2u);
        let m = atomicLoad(&layers[o + NODE_MATERIAL]);
        if (kept == MAX_LAYERS && !nearer(d, m, k, dist[MAX_LAYERS - 1u], mats[MAX_LAYERS - 1u], nodes[MAX_LAYERS - 1u])) {
            continue;
        }
        // Insert, shifting the farther ones back (the farthest falls off a full list).
        var i = min(kept, MAX_LAYERS - 1u);
        for (; i > 0u && nearer(d, m, k, dist[i - 1u], mats[i - 1u], nodes[i - 1u]); i--) {
            dist[i] = dist[i - 1u];
            mats[i] = mats[i - 1u];
            nodes[i] = nodes[i - 1u];
        }
        dist[i] = d;
        mats[i] = m;
        nodes[i] = k;
        kept = min(kept + 1u, MAX_LAYERS);
    }
    // A walk cut at MAX_WALK leaves the rest of the list unseen: it counts as one more dropped.
    let total = seen + select(0u, 1u, next != 0u);
    if (total > kept) {
        atomicAdd(&layers[1], total - kept);
    }
    if (seen > 0u) {
        atomicMax(&layers[2], seen);
    }
    for (var j = kept; j > 0u; j--) {
        let o = node_base(frame.size, nodes[j - 1u]);
        let a = load_f32(o + NODE_ALPHA);
        let l = load_vec3(o + NODE_RADIANCE) + load_vec3(o + NODE_EMISSION);
        c = vec4<f32>(a * l + (1.0 - a) * c.rgb, a + (1.0 - a) * c.a);
    }
    textureStore(hdr_out, px, bitcast<vec4<u32>>(c));
}
