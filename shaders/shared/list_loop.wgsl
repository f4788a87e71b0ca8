// The point and spot lights of one light list, in its order: the loop the lighting pass and the layers' lighting share, so both sum alike.
//
// The including shader declares `tile_lists` (bin_fine.wgsl's entries: scene-order light
// indices) and `local_lights` (the batch's window, from light index `base`), and includes
// shared/light_loops.wgsl first: each entry is its `local_term_at`, which reads a light's
// whole record only where its range reaches the pixel. Eight entries an iteration (llvmpipe ends an invocation's loops after
// 65,535 iterations, and a batch's list may hold 448,000), or with SHORT_LISTS one, up to
// SHORT_LIST_LIGHTS entries (a batch with a longer list is shaded again by the caller's
// fallback): the eight-fold loop's code alone cost llvmpipe about half of the lighting
// pass, run or not. Either way each term is added to the running sum in list order: the
// same bits.

fn list_lights(sum: vec3<f32>, first: u32, list_end: u32, base: u32, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
    var color = sum;
    var k = first;
#if SHORT_LISTS
    // A longer list is the overflow fix-up's (its batch is shaded again): stop inside the budget.
    let end = min(list_end, first + SHORT_LIST_LIGHTS);
#else
    let end = list_end;
    for (; k + 8u <= end; k += 8u) {
        color += local_term_at(tile_lists[k] - base, p, n, v, mat);
        color += local_term_at(tile_lists[k + 1u] - base, p, n, v, mat);
        color += local_term_at(tile_lists[k + 2u] - base, p, n, v, mat);
        color += local_term_at(tile_lists[k + 3u] - base, p, n, v, mat);
        color += local_term_at(tile_lists[k + 4u] - base, p, n, v, mat);
        color += local_term_at(tile_lists[k + 5u] - base, p, n, v, mat);
        color += local_term_at(tile_lists[k + 6u] - base, p, n, v, mat);
        color += local_term_at(tile_lists[k + 7u] - base, p, n, v, mat);
    }
#endif
    for (; k < end; k++) {
        color += local_term_at(tile_lists[k] - base, p, n, v, mat);
    }
    return color;
}
