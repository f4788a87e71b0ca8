// Heatmap overlay, first step (compute): the longest list of the last frame's cells, the top of
// the overlay's linear scale (as src/heatmap.rs's heatmap: 0 to the frame's longest list).
// One thread a cell (a tile, or a cluster); the lists' offsets are where binning left them
// (fine list buffer, words 0 ..= cells), so nothing is read back.

#include "shared/types.wgsl"
#include "shared/cull.wgsl"

@group(0) @binding(0) var<uniform> params: BinParams;
@group(0) @binding(1) var<storage, read> lists: array<u32>;
@group(0) @binding(2) var<storage, read_write> longest: array<atomic<u32>, 1>;

@compute @workgroup_size(64, 1, 1)
fn longest_list(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let c = linear_workgroup(wid, nwg) * 64u + lid;
    if (c >= params.tiles.x * params.tiles.y * params.slices) {
        return;
    }
    atomicMax(&longest[0], lists[c + 1u] - lists[c]);
}
