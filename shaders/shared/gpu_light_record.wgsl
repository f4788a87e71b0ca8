// GPU-written lights: the layout a host's own compute shader fills
// (docs/engine.md, "Lights written on the GPU"). Hosts paste this file into
// their shader (`tilelight::GPU_LIGHT_WGSL`) and bind
// `Renderer::gpu_lights_buffer()` as `var<storage, read_write> tl: TilelightLights`.
//
// One record, 96 bytes, world space, in the scene's units:
// - kind: 0 off (an empty place, not counted as skipped), 1 point, 2 spot;
//   anything else is skipped.
// - direction: where a spot's cone points (any non-zero length); unused by points.
// - range: glTF's range R (the light reaches nowhere beyond it); 0 = infinite.
// - cos_inner, cos_outer: cosines of a spot's cone half-angles,
//   0 ≤ cos_outer ≤ cos_inner ≤ 1 (outer ≤ 90°); unused by points.
// - ambient, diffuse, specular: I_a, I_d, I_s per channel, ≥ 0;
//   c0, c1, c2: f(d) = min(1, 1/(c0 + c1·d + c2·d²)), each ≥ 0.
struct TilelightLight {
    position: vec3<f32>,
    kind: u32,
    direction: vec3<f32>,
    range: f32,
    ambient: vec3<f32>,
    c0: f32,
    diffuse: vec3<f32>,
    c1: f32,
    specular: vec3<f32>,
    c2: f32,
    cos_inner: f32,
    cos_outer: f32,
    _pad0: u32,
    _pad1: u32,
}

// The buffer: the count, then `capacity` records. Records at and past
// min(count, capacity) are empty places.
struct TilelightLights {
    count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    lights: array<TilelightLight>,
}
