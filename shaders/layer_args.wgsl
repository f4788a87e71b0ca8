// Transparent layers' dispatch size (compute, one invocation): the per-node lighting pass's workgroups from the frame's node count, for its indirect dispatches.
//
// llvmpipe spends about 10 µs on each workgroup of a dispatch even where every
// invocation returns at once, so a lighting dispatch sized for the layer buffer's
// capacity (1.8 M nodes at 1280×720: 28,800 workgroups) cost more than its work;
// sized from the count it is the nodes' own. Workgroups of 64 nodes, at most
// 32,768 in x (src/passes/mod.rs's grid_1d, which layer_lighting.wgsl reads back).

#include "shared/types.wgsl"
#include "shared/layers.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> layers: array<u32>;
@group(0) @binding(2) var<storage, read_write> args: array<u32>;

@compute @workgroup_size(1, 1, 1)
fn main() {
    let nodes = min(layers[0], layer_capacity(arrayLength(&layers), frame.size));
    let groups = (nodes + 63u) / 64u;
    let x = min(groups, 32768u);
    args[0] = x;
    args[1] = select(0u, (groups + x - 1u) / max(x, 1u), groups > 0u);
    args[2] = 1u;
}
