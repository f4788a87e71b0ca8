// GPU structs shared by every pass. Keep in sync with src/gpu/types.rs (a test compares the layouts).

// Per-frame constants.
struct Frame {
    // View → clip, reversed Z (depth 1 at near, 0 at far).
    proj: mat4x4<f32>,
    // Scene ambient I_a.
    ambient: vec3<f32>,
    // 1 when the camera is orthographic (V is then +Z for every pixel).
    ortho: u32,
    // Linear colour of pixels no geometry covers.
    background: vec3<f32>,
    n_dir: u32,
    // Render size in pixels.
    size: vec2<u32>,
    n_local: u32,
    // Linear exposure multiplier 2^EV, applied by the output pass.
    exposure: f32,
    // 0 = clamp, 1 = Reinhard, 2 = ACES (fitted).
    tonemap: u32,
    // Fine tile side in pixels and the tile grid (tiled lighting; 0 otherwise).
    tile_size: u32,
    tiles_x: u32,
    tiles_y: u32,
    // Top-left of the frame's rectangle in the host's views (a viewport).
    origin: vec2<u32>,
    // The depth handed back where no geometry covers (the far plane's: 0 reversed, 1 standard).
    far_depth: f32,
    _pad0: u32,
    // The camera's depth and w rows at z (a, b, c, d): depth = (a·z + b)/(c·z + d), in its own convention.
    depth_rows: vec4<f32>,
}

// A Blinn-Phong material (K_a already defaulted to K_d on the CPU when absent).
struct Material {
    ka: vec3<f32>,
    shininess: f32,
    kd: vec3<f32>,
    // Base colour alpha factor (BLEND layers: shaders/layers.wgsl).
    alpha: f32,
    ks: vec3<f32>,
    _pad1: f32,
    // The part of K_s that the pixel's colour scales: K_s(c) = K_s + ks_tint·(c − 1) (TEXTURED only).
    ks_tint: vec3<f32>,
    _pad2: f32,
}

// What the G-buffer pass's texture path needs of a material. UV transforms
// are the rows of a 2×3 matrix: uv' = (dot(row0.xyz, (u, v, 1)), dot(row1.xyz, (u, v, 1))).
struct Surface {
    base_uv0: vec4<f32>,
    base_uv1: vec4<f32>,
    emissive_uv0: vec4<f32>,
    emissive_uv1: vec4<f32>,
    // Emitted linear radiance (× the emissive texture).
    emissive: vec3<f32>,
    // Base colour alpha factor.
    alpha: f32,
    // alphaMode MASK: alpha below this is cut; −1 otherwise (nothing is).
    alpha_cutoff: f32,
    // Texture coordinate set (0 or 1) of each texture.
    base_set: u32,
    emissive_set: u32,
    _pad0: u32,
}

// One light in view space. Directional lights live in their own array.
struct Light {
    position: vec3<f32>,
    // LIGHT_POINT or LIGHT_SPOT (directional lights: LIGHT_DIRECTIONAL).
    kind: u32,
    // Unit vector towards the light: −direction for a directional light,
    // −(cone direction) for a spot light; unused for a point light.
    to_light: vec3<f32>,
    // 1/R for a light with range R, 0 for infinite range.
    inv_range: f32,
    ambient: vec3<f32>,
    c0: f32,
    diffuse: vec3<f32>,
    c1: f32,
    specular: vec3<f32>,
    c2: f32,
    cos_inner: f32,
    cos_outer: f32,
    // Index of the light in the scene's light list (for debugging and dumps).
    source: u32,
    _pad0: u32,
}

// What binning knows of a point or spot light (the shading record is `Light`).
struct CullLight {
    // View-space centre.
    center: vec3<f32>,
    // Influence radius, inflated for f32 rounding; < 0: reaches nothing.
    radius: f32,
    // Unit cone axis (the direction the spot shines), spot lights only.
    axis: vec3<f32>,
    // Radius within which the spot's ambient can exceed ε (< 0: nowhere); inside it the cone does not cull.
    ambient_radius: f32,
    cos_outer: f32,
    sin_outer: f32,
    kind: u32,
    _pad0: u32,
}

// One placed mesh.
struct Instance {
    // Model → view, built in f64 on the CPU and rounded once.
    model_view: mat4x4<f32>,
    // Inverse transpose of model_view's upper 3×3.
    normal_matrix: mat3x3<f32>,
    material: u32,
    // 1 when model_view mirrors (negative determinant): front and back faces swap.
    mirrored: u32,
    _pad1: u32,
    _pad2: u32,
}

const LIGHT_DIRECTIONAL: u32 = 0u;
const LIGHT_POINT: u32 = 1u;
const LIGHT_SPOT: u32 = 2u;

// Material index stored in the G-buffer where no geometry was drawn.
const BACKGROUND: u32 = 0xffffffffu;

// The longest list the SHORT_LISTS loops walk at one entry an iteration (inside
// llvmpipe's 65,535 with the directional loop's 4,096): a batch with a longer list is
// shaded again by the overflow fix-up, as one whose lists did not fit (bin_fine.wgsl).
const SHORT_LIST_LIGHTS: u32 = 60000u;

// The most lights a batch may have for fine binning's flat walk, one coarse list entry
// an iteration (inside llvmpipe's 65,535): larger batches take the eight-fold walk
// (bin_fine.wgsl).
const FLAT_WALK: u32 = 60000u;

// Mask words a thread of coarse binning's block_sums and fill walks (bin_coarse.wgsl).
const COARSE_BLOCK: u32 = 1024u;
