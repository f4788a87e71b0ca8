// Every directional light and every point and spot light at one point, brute
// force: the loops the lighting pass (untiled frames) and the Gouraud pass
// share. Eight lights per iteration: llvmpipe ends an invocation's loops after
// 65,535 iterations in total, so one light an iteration would cap a frame at
// 65,535 lights.
//
// The including shader declares `dir_lights` and `local_lights` (arrays of
// Light) and the terms, `directional_term(light, n, v, mat)` and
// `local_term(light, p, n, v, mat)`, so it picks the precision (lighting.wgsl's
// F16) without this file knowing. Each adds its terms one by one onto `sum`,
// in light order, so the rounding is that of one running sum (the tiled path's,
// which brute force must equal bit for bit).

fn all_directional(sum: vec3<f32>, count: u32, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
    var color = sum;
    var j = 0u;
    for (; j + 8u <= count; j += 8u) {
        color += directional_term(dir_lights[j], n, v, mat);
        color += directional_term(dir_lights[j + 1u], n, v, mat);
        color += directional_term(dir_lights[j + 2u], n, v, mat);
        color += directional_term(dir_lights[j + 3u], n, v, mat);
        color += directional_term(dir_lights[j + 4u], n, v, mat);
        color += directional_term(dir_lights[j + 5u], n, v, mat);
        color += directional_term(dir_lights[j + 6u], n, v, mat);
        color += directional_term(dir_lights[j + 7u], n, v, mat);
    }
    for (; j < count; j++) {
        color += directional_term(dir_lights[j], n, v, mat);
    }
    return color;
}

// Light i of `local_lights` at p, its record read whole only where its range reaches p.
// Where d·(1/R) ≥ 1 the range window is exactly 0, and so is the term (every factor is
// finite and ≥ 0): the early return adds the same +0 and changes no bit. The f16 window
// rounds the same f32 product to f16, which stays ≥ 1 (1 is an f16), so it holds there too.
fn local_term_at(i: u32, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
    let d = length(local_lights[i].position - p);
    if (d * local_lights[i].inv_range >= 1.0) {
        return vec3<f32>(0.0);
    }
    return local_term(local_lights[i], p, n, v, mat);
}

// Lights first .. end of `local_lights`, in order.
fn range_lights(sum: vec3<f32>, first: u32, end: u32, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
    var color = sum;
    var i = first;
    for (; i + 8u <= end; i += 8u) {
        color += local_term_at(i, p, n, v, mat);
        color += local_term_at(i + 1u, p, n, v, mat);
        color += local_term_at(i + 2u, p, n, v, mat);
        color += local_term_at(i + 3u, p, n, v, mat);
        color += local_term_at(i + 4u, p, n, v, mat);
        color += local_term_at(i + 5u, p, n, v, mat);
        color += local_term_at(i + 6u, p, n, v, mat);
        color += local_term_at(i + 7u, p, n, v, mat);
    }
    for (; i < end; i++) {
        color += local_term_at(i, p, n, v, mat);
    }
    return color;
}

fn all_local(sum: vec3<f32>, count: u32, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, mat: Material) -> vec3<f32> {
    return range_lights(sum, 0u, count, p, n, v, mat);
}
