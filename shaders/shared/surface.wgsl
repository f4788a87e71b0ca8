// A drawn surface's vertex stage and per-fragment attributes, shared by the G-buffer pass and the transparent layers' pass.
//
// The including shader declares `frame`, `instances` and (TEXTURED) `surfaces`,
// `base_texture`/`base_sampler` and `emissive_texture`/`emissive_sampler`, so
// both passes place, texture and orient a surface with the same operations:
// a BLEND layer of alpha 1 gets the bits an opaque surface gets in the G-buffer.
// EMISSIVE marks the clip position @invariant (the G-buffer's emission pass
// tests EQUAL against the first pass's depth).

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
#if TEXTURED
    @location(2) uv0: vec2<f32>,
    @location(3) uv1: vec2<f32>,
    @location(4) color: vec4<f32>,
#endif
}

struct VsOut {
#if EMISSIVE
    @builtin(position) @invariant clip: vec4<f32>,
#else
    @builtin(position) clip: vec4<f32>,
#endif
    @location(0) view_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material: u32,
    @location(3) @interpolate(flat) mirrored: u32,
#if TEXTURED
    // Each texture's coordinates, its set through its transform: an affine map
    // of an interpolated attribute is the interpolation of the mapped one.
    @location(4) base_uv: vec2<f32>,
    @location(5) emissive_uv: vec2<f32>,
    @location(6) color: vec4<f32>,
#endif
}

#if TEXTURED
// A texture's coordinates: the chosen set through its KHR_texture_transform rows.
fn texture_uv(v: VsIn, uv_set: u32, row0: vec4<f32>, row1: vec4<f32>) -> vec2<f32> {
    let uv = vec3<f32>(select(v.uv0, v.uv1, uv_set == 1u), 1.0);
    return vec2<f32>(dot(row0.xyz, uv), dot(row1.xyz, uv));
}
#endif

@vertex
fn vs_main(v: VsIn, @builtin(instance_index) instance_index: u32) -> VsOut {
    let inst = instances[instance_index];
    let view_pos = inst.model_view * vec4<f32>(v.position, 1.0);
    var out: VsOut;
    out.clip = frame.proj * view_pos;
    out.view_pos = view_pos.xyz;
    out.normal = inst.normal_matrix * v.normal;
    out.material = inst.material;
    out.mirrored = inst.mirrored;
#if TEXTURED
    // Read here, not in the fragment shader: helper invocations (the pixels
    // beside a triangle's edge that derivatives need) may not load from
    // storage buffers — llvmpipe returns zeros there, which made every edge
    // sample a coarse mip level.
    let s = surfaces[inst.material];
    out.base_uv = texture_uv(v, s.base_set, s.base_uv0, s.base_uv1);
    out.emissive_uv = texture_uv(v, s.emissive_set, s.emissive_uv0, s.emissive_uv1);
    out.color = v.color;
#endif
    return out;
}

#if TEXTURED
// Base colour texture × vertex colour, linear RGBA (the factor is in the material's K's).
fn base_color(in: VsOut) -> vec4<f32> {
    return textureSample(base_texture, base_sampler, in.base_uv) * in.color;
}

// alphaMode MASK: whether the pixel is cut (never for OPAQUE and BLEND: their cutoff is −1).
fn masked(in: VsOut, base: vec4<f32>) -> bool {
    let s = surfaces[in.material];
    return base.a * s.alpha < s.alpha_cutoff;
}
#endif

// The fragment's unit shading normal, two-sided: a back face gets its normal flipped towards
// the viewer (a mirrored instance reverses its winding on screen, so there front_facing is
// inverted); a zero-length interpolated normal falls back to the face normal from the
// screen-space derivatives `face` (taken by the caller in uniform control flow).
fn surface_normal(in: VsOut, front_facing: bool, face: vec3<f32>) -> vec3<f32> {
    var v = vec3<f32>(0.0, 0.0, 1.0);
    if (frame.ortho == 0u && dot(in.view_pos, in.view_pos) > 0.0) {
        v = normalize(-in.view_pos);
    }
    var n: vec3<f32>;
    let len2 = dot(in.normal, in.normal);
    if (len2 > 1e-20) {
        n = in.normal * inverseSqrt(len2);
        if (front_facing == (in.mirrored != 0u)) {
            n = -n;
        }
    } else if (dot(face, face) > 0.0) {
        n = normalize(face);
        if (dot(n, v) < 0.0) {
            n = -n;
        }
    } else {
        n = v;
    }
    return n;
}
