// The world-space light arrays the renderer keeps on the GPU between frames
// (src/light_set/record.rs has the CPU side): written by the light
// transform's scatter (the CPU's changed lights) and by the GPU-written
// lights' validation (shaders/gpu_lights.wgsl), read by the transform.

struct WorldLight {
    ambient: vec3<f32>,
    c0: f32,
    diffuse: vec3<f32>,
    c1: f32,
    specular: vec3<f32>,
    c2: f32,
    cos_inner: f32,
    cos_outer: f32,
    inv_range: f32,
    // LIGHT_POINT, LIGHT_SPOT or LIGHT_NONE (an empty slot).
    kind: u32,
    // The culling cone, widened and rounded outwards on the CPU (camera-independent).
    cull_cos_outer: f32,
    cull_sin_outer: f32,
    source: u32,
    // The slot an update is scattered to (unused in the persistent array).
    slot: u32,
}

const LIGHT_NONE: u32 = 3u;
// f64 and f32 words of one light's precise part (64 bytes either way).
const PRECISE_F64: u32 = 8u;
const PRECISE_F32: u32 = 16u;
