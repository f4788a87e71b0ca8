// The depth slice of a cluster from the global `batch`'s slice table, read in place: what the lighting pass, the layers' lighting and the host module look up per pixel.
//
// shared/cull.wgsl's slice_of takes its BinParams by value, and llvmpipe then copies the
// whole struct (its slice table included) in every invocation that could make the call,
// taken or not: in the lighting pass, where a frame without clusters never takes it, that
// copy cost 70 → 32 ms with empty lists and 118 → 83 ms at 100,000 lights (sphere scene,
// 1280×720, 2026-12-18). The same comparisons in the same order, so the same slice at
// every edge (src/binning/slices.rs). The including shader declares `batch: BinParams`.

fn batch_slice_of(w: f32) -> u32 {
    var lo = 0u;
    var hi = batch.slices;
    // Six halvings cover the 32 slices a table holds at most.
    for (var i = 0u; i < 6u; i++) {
        if (hi - lo > 1u) {
            let mid = (lo + hi) / 2u;
            if (w >= batch.slice_table[mid >> 2u][mid & 3u]) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    return lo;
}
