// Probe (compute): evaluates the lighting model for explicit inputs, so tests can check degenerate values exactly.
//
// Each case is one light at one surface point; the result is that light's
// contribution (shade_directional or shade_local), with no ambient I_a.
// Defines: HAS_SPOT, PHONG, as for lighting.wgsl.

#include "shared/types.wgsl"
#include "shared/lighting.wgsl"

// Keep in sync with src/probe.rs (GpuProbeCase).
struct ProbeCase {
    p: vec3<f32>,
    ortho: u32,
    n: vec3<f32>,
    _pad0: u32,
    light: Light,
    material: Material,
}

@group(0) @binding(0) var<storage, read> cases: array<ProbeCase>;
@group(0) @binding(1) var<storage, read_write> results: array<vec4<f32>>;

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= arrayLength(&cases)) {
        return;
    }
    let c = cases[i];
    let v = view_vector(c.p, c.ortho != 0u);
    var color: vec3<f32>;
    if (c.light.kind == LIGHT_DIRECTIONAL) {
        color = shade_directional(c.light, c.n, v, c.material);
    } else {
        color = shade_local(c.light, c.p, c.n, v, c.material);
    }
    results[i] = vec4<f32>(color, 1.0);
}
